"""Greedy targets: the continuous agent bootstraps from the ``k`` its partner would choose.

In the parameter view the next observation is ``(s', k')``, with ``k'`` chosen by the discrete
partner *as it explores* (its ε-greedy choice, and ``partner_epsilon``'s random ones). An
off-policy critic that bootstraps from that observation learns the value of the exploring
pair: a parameter that leads to a state where one more good decision scores is undervalued
whenever random ``k'`` often spoil that decision (``SetUpShot`` in
``tests/test_coordination.py``, where the exploring pair's value plays safe).

With ``HybridPolicy(greedy_targets=True)`` the view still acts on the explored ``k'`` but
stores, as each step's next observation, ``(s', k'_greedy)`` with the discrete partner's
greedy choice, so that the critic learns the value of the pair it will be evaluated as (the
discrete counterpart of Q-learning's max). :class:`ParameterView` puts that observation in the
step's ``infos`` under :data:`TARGET_OBSERVATION`, and :class:`TargetObservationReplayBuffer`
stores it in place of SB3's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer

#: Key of a step's ``infos`` that holds the next observation the agent's targets bootstrap from.
TARGET_OBSERVATION = "target_observation"


class TargetObservationReplayBuffer(ReplayBuffer):
    """SB3's ``ReplayBuffer`` that stores, as the next observation of each environment's
    transition, ``infos[i][TARGET_OBSERVATION]`` where the view put one (else SB3's).

    Like SB3 under ``VecNormalize``, the view's value is unnormalised, as the rest of the
    buffer is.
    """

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        if any(TARGET_OBSERVATION in info for info in infos):
            next_obs = np.array(next_obs, copy=True)
            for i, info in enumerate(infos):
                if TARGET_OBSERVATION in info:
                    next_obs[i] = info[TARGET_OBSERVATION]
        super().add(obs, next_obs, action, reward, done, infos)
