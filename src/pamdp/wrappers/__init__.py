"""Wrappers: the decomposed MDP, the two agent views, and space adapters.

The views need Stable-Baselines3 (and so torch); they are imported on first use, so that
``import pamdp`` stays light for users who only want the environments.
"""

from __future__ import annotations

import importlib
from typing import Any

from pamdp.wrappers.adapters import OneOfParameters, SharedParameters, as_pamdp_env
from pamdp.wrappers.decomposed import PamdpToMdp
from pamdp.wrappers.goal_features import GoalObservationWrapper

_LAZY = {
    name: "pamdp.wrappers.views"
    for name in ("DiscreteView", "LivePamdp", "PamdpToMdpView", "ParameterView", "make_views")
}

__all__ = [
    "GoalObservationWrapper",
    "OneOfParameters",
    "PamdpToMdp",
    "SharedParameters",
    "as_pamdp_env",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
