"""A small contextual-bandit PAMDP for smoke tests and learning checks."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class ContextualBanditEnv(gym.Env):
    """A three-step parameterised contextual bandit whose best action *and* best parameters
    depend on the state.

    Each step shows a context ``c = (c_0, c_1)`` drawn uniformly from ``[-1, 1]^2`` (plus the
    step number, scaled to ``[0, 1)``). The actions are

    - ``0`` *aim-right* ``(θ ∈ [0, 10])``: reward ``(1 + c_0)/2 · max(0, 1 - |u - c_1|)``
      with ``u = (θ - 5)/5``;
    - ``1`` *aim-left* ``(θ ∈ [-1, 1])``: reward ``(1 - c_0)/2 · max(0, 1 - |θ + c_1|)``;
    - ``2`` *pass* (no parameters): a safe reward, ``safe_reward`` (default ``0.25``).

    So the sign of ``c_0`` picks the action and ``c_1`` the parameter, and a policy that ignores
    either loses most of the reward. The optimal expected return is
    ``3 · E[(1 + |c_0|)/2] = 2.25`` (:attr:`optimal_return`); the uniform random policy gets
    about 0.67. The episode terminates after three steps. Randomness only comes from
    ``self.np_random``.

    A larger ``safe_reward`` makes the problem a coordination test: mid-range parameters earn
    about 0.25 a step with either aiming action, so with ``safe_reward=0.4`` *pass* looks best
    until the parameters have been learned, and a pair that only trains the parameters of the
    action it currently prefers locks itself into passing (``0.4 · 3 / 2.25 ≈ 0.53`` of the
    optimum).

    :param safe_reward: the reward of *pass*, in ``[0, 1]``.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> env = gym.make("PamdpBandit-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step((2, ([5.0], [0.0], [])))
        >>> reward
        0.25
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    horizon = 3
    optimal_return = 2.25

    def __init__(self, safe_reward: float = 0.25) -> None:
        if not 0.0 <= safe_reward <= 1.0:
            raise ValueError(f"safe_reward must be in [0, 1], got {safe_reward}.")
        self.safe_reward = float(safe_reward)
        self.observation_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(3),
                spaces.Tuple(
                    (
                        spaces.Box(0.0, 10.0, (1,), np.float32),
                        spaces.Box(-1.0, 1.0, (1,), np.float32),
                        spaces.Box(0.0, 0.0, (0,), np.float32),
                    )
                ),
            )
        )
        self._context = np.zeros(2)
        self._t = 0

    def _observation(self) -> np.ndarray:
        return np.array([*self._context, self._t / self.horizon], np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._t = 0
        self._context = self.np_random.uniform(-1.0, 1.0, size=2)
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        k, params = action
        k = int(k)
        c0, c1 = self._context
        if k == 0:
            u = (float(np.asarray(params[0]).reshape(-1)[0]) - 5.0) / 5.0
            reward = (1.0 + c0) / 2.0 * max(0.0, 1.0 - abs(u - c1))
        elif k == 1:
            theta = float(np.asarray(params[1]).reshape(-1)[0])
            reward = (1.0 - c0) / 2.0 * max(0.0, 1.0 - abs(theta + c1))
        elif k == 2:
            reward = self.safe_reward
        else:
            raise ValueError(f"Action index must be 0, 1 or 2, got {k}.")
        self._t += 1
        terminated = self._t >= self.horizon
        if not terminated:
            self._context = self.np_random.uniform(-1.0, 1.0, size=2)
        return self._observation(), float(reward), terminated, False, {}
