"""Gymnasium ``OneOf`` versions of pamdp's environments, for the tests of
:class:`pamdp.OneOfParameters`.

Importing this module registers ``OneOfPlatform-v0``, ``OneOfMoving-v0`` and
``OneOfBandit-v0``; ``gym.make("one_of_envs:OneOfBandit-v0")`` (and ``pamdp train
env.id=one_of_envs:OneOfBandit-v0``, with this folder on ``PYTHONPATH``) imports it first.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.bandit import ContextualBanditEnv
from pamdp.envs.moving import MovingEnv
from pamdp.envs.platform import PlatformEnv


class OneOfVersion(gym.ActionWrapper):
    """A nested PAMDP environment with Gymnasium's ``OneOf`` action space instead.

    The action ``(k, x)`` reaches the environment as ``(k, (p_0, ..., p_{K-1}))`` with
    ``p_k = x`` and every other ``p_j`` at its box centre (the environments read only ``p_k``),
    so the transitions are the environment's own.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        boxes = env.action_space[1].spaces
        self.action_space = spaces.OneOf(boxes)
        self._centres = tuple(((box.low + box.high) / 2).astype(box.dtype) for box in boxes)

    def action(self, action: Any) -> tuple[int, tuple[np.ndarray, ...]]:
        k, value = action
        if isinstance(k, (bool, np.bool_)):
            raise TypeError(f"k must be an integer, got {k!r}")
        k = int(k)
        return k, tuple(value if j == k else c for j, c in enumerate(self._centres))


def _one_of(cls: type[gym.Env]) -> Any:
    def make(**kwargs: Any) -> gym.Env:
        return OneOfVersion(cls(**kwargs))

    return make


#: The registered ``OneOf`` id of each environment.
ONE_OF_IDS = {
    "Platform-v0": "OneOfPlatform-v0",
    "Moving-v0": "OneOfMoving-v0",
    "PamdpBandit-v0": "OneOfBandit-v0",
}
if "OneOfPlatform-v0" not in gym.envs.registry:
    gym.register("OneOfPlatform-v0", entry_point=_one_of(PlatformEnv), max_episode_steps=200)
    gym.register("OneOfMoving-v0", entry_point=_one_of(MovingEnv))
    gym.register("OneOfBandit-v0", entry_point=_one_of(ContextualBanditEnv))
