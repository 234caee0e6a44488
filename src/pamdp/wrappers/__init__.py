"""Wrappers: the decomposed MDP, the two agent views, and space adapters."""

from pamdp.wrappers.decomposed import PamdpToMdp
from pamdp.wrappers.views import DiscreteView, LivePamdp, PamdpToMdpView, ParameterView, make_views

__all__ = [
    "DiscreteView",
    "LivePamdp",
    "PamdpToMdp",
    "PamdpToMdpView",
    "ParameterView",
    "make_views",
]
