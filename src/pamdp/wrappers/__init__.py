"""Gymnasium wrappers for PAMDPs: the decomposed MDP (:class:`PamdpToMdp`), space adapters,
parameters centred on a prior, Goal's keeper features and Moving's and Sliding's agent frame.

The two agent views that used to live here are SB3 ``VecEnv``\\ s and belong to the hybrid
agent: :mod:`pamdp.hybrid.views`. Their old names here still work and load that module.
"""

from __future__ import annotations

import importlib
from typing import Any

from pamdp.wrappers.adapters import OneOfParameters, SharedParameters, as_pamdp_env
from pamdp.wrappers.decomposed import PamdpToMdp
from pamdp.wrappers.goal_features import GoalObservationWrapper
from pamdp.wrappers.parameter_prior import ParameterPrior
from pamdp.wrappers.target_frame import TargetFrameObservation

__all__ = [
    "GoalObservationWrapper",
    "OneOfParameters",
    "PamdpToMdp",
    "ParameterPrior",
    "SharedParameters",
    "TargetFrameObservation",
    "as_pamdp_env",
]

_MOVED = ("DiscreteView", "LivePamdp", "PamdpToMdpView", "ParameterView", "make_views")


def __getattr__(name: str) -> Any:
    if name in _MOVED:  # the views' old import path
        return getattr(importlib.import_module("pamdp.hybrid.views"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
