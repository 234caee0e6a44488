"""pamdp: parameterised-action MDPs solved with ordinary Stable-Baselines3 agents.

Importing the package registers the benchmark environments ``Platform-v0``, ``Goal-v0`` and
the small test problem ``PamdpBandit-v0`` with Gymnasium.
"""

from pamdp.envs import register_envs
from pamdp.hybrid import HybridPolicy
from pamdp.spaces import ParameterLayout, check_pamdp_action_space
from pamdp.wrappers import (
    DiscreteView,
    LivePamdp,
    PamdpToMdp,
    PamdpToMdpView,
    ParameterView,
    make_views,
)

__version__ = "0.1.0"

__all__ = [
    "DiscreteView",
    "HybridPolicy",
    "LivePamdp",
    "PamdpToMdp",
    "PamdpToMdpView",
    "ParameterLayout",
    "ParameterView",
    "__version__",
    "check_pamdp_action_space",
    "make_views",
]

register_envs()
