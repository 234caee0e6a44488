"""The types both sides of an evaluation share: its outcome (:class:`Evaluation`), the
callback an agent's ``learn`` calls after each one (:class:`EvaluationCallback`), and what
:class:`pamdp.evaluation.PeriodicEvaluation` needs of an agent (:class:`EvaluatedAgent`).

They live here so that :mod:`pamdp.base` (the agents) and :mod:`pamdp.evaluation` (the
evaluation loop and its log) both import them, and neither imports the other's dependents.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class Evaluation:
    """The outcome of evaluating a policy for a number of episodes.

    ``success_rate`` is the fraction of episodes whose last ``info`` had a true
    ``"is_success"`` (the SB3 convention), or NaN if the environment never reports it.
    """

    returns: np.ndarray
    lengths: np.ndarray
    successes: np.ndarray

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std_return(self) -> float:
        return float(np.std(self.returns))

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.successes)) if self.successes.size else float("nan")

    @property
    def mean_length(self) -> float:
        return float(np.mean(self.lengths))


class EvaluationCallback(Protocol):
    """``callback(agent, timesteps, evaluation)`` after each evaluation; ``False`` stops."""

    def __call__(self, agent: Any, timesteps: int, evaluation: Evaluation) -> bool | None: ...


class EvaluatedAgent(Protocol):
    """What periodic evaluation reads and writes of an agent (every
    :class:`pamdp.base.PamdpAgent` is one)."""

    eval_history: list[tuple[int, Evaluation]]
    seed: int | None

    @property
    def num_timesteps(self) -> int: ...

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]: ...

    def save(self, path: str | Path) -> None: ...
