"""The hybrid agent: :class:`HybridPolicy` pairs a discrete and a continuous Stable-Baselines3
agent, each learning in its own view of the same live PAMDP environments.

- :mod:`~pamdp.hybrid.policy`: :class:`HybridPolicy` (turns, hand-over, schedules, save/load);
- :mod:`~pamdp.hybrid.views`: the two SB3 ``VecEnv`` views (:func:`make_views`);
- :mod:`~pamdp.hybrid.algorithms`: an agent given by name or class, resolved and checked
  against its role (the names: :data:`pamdp.algos.ALGOS`).
"""

from pamdp.hybrid.algorithms import algorithm_names, resolve_algorithm
from pamdp.hybrid.policy import HybridPolicy
from pamdp.hybrid.views import DiscreteView, LivePamdp, PamdpToMdpView, ParameterView, make_views

__all__ = [
    "DiscreteView",
    "HybridPolicy",
    "LivePamdp",
    "PamdpToMdpView",
    "ParameterView",
    "algorithm_names",
    "make_views",
    "resolve_algorithm",
]
