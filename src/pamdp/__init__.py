"""pamdp: parameterised-action MDPs solved with ordinary Stable-Baselines3 agents.

Importing the package registers the benchmark environments ``Platform-v0``, ``Goal-v0``,
``Moving-v0``, ``Sliding-v0`` and the small test problem ``PamdpBandit-v0`` with Gymnasium.
The agents (``HybridPolicy``, the views) load Stable-Baselines3 and torch on first use, so
environment-only users never pay for them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from pamdp.algos import ALGOS, Pair
from pamdp.envs import register_envs
from pamdp.presets import Preset, load_preset
from pamdp.spaces import ParameterLayout, check_pamdp_action_space
from pamdp.wrappers import (
    GoalObservationWrapper,
    OneOfParameters,
    PamdpToMdp,
    SharedParameters,
    as_pamdp_env,
)

if TYPE_CHECKING:
    from pamdp.hybrid import (
        DiscreteView,
        HybridPolicy,
        LivePamdp,
        PamdpToMdpView,
        ParameterView,
        make_views,
    )

__version__ = "0.1.0"

#: Loaded on first use: they need Stable-Baselines3 and torch.
_LAZY = (
    "DiscreteView", "HybridPolicy", "LivePamdp", "PamdpToMdpView", "ParameterView", "make_views"
)

__all__ = [
    "ALGOS",
    "DiscreteView",
    "GoalObservationWrapper",
    "HybridPolicy",
    "LivePamdp",
    "OneOfParameters",
    "Pair",
    "PamdpToMdp",
    "PamdpToMdpView",
    "ParameterLayout",
    "ParameterView",
    "Preset",
    "SharedParameters",
    "__version__",
    "as_pamdp_env",
    "check_pamdp_action_space",
    "load_preset",
    "make_views",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module("pamdp.hybrid"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    # so that tab completion and help() show the lazily loaded names too (PEP 562)
    return sorted(set(globals()) | set(_LAZY))


register_envs()
