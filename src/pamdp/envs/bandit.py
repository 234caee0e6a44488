"""A small contextual-bandit PAMDP for smoke tests and learning checks."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.contract import (
    ENDED,
    NOT_STARTED,
    RUNNING,
    check_parameter_shapes,
    scalar_parameter,
    split_action,
    step_refused,
)

ACTION_NAMES = ("aim-right", "aim-left", "pass")
_SHAPES = ((1,), (1,), (0,))
EXPECTED_ACTION = (
    "(k, (p_right, p_left, p_pass)) with k an int in {0: aim-right, 1: aim-left, 2: pass}, "
    "p_right and p_left of shape (1,) (or scalars) and p_pass of shape (0,)"
)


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
    ``self.np_random``. The info is empty: the bandit has no goal to succeed at and no time
    limit beyond its fixed length. ``step`` before the first ``reset`` or after the third step
    raises :class:`gymnasium.error.ResetNeeded`; a malformed action raises :class:`TypeError`
    or :class:`ValueError`.

    A larger ``safe_reward`` makes the problem a coordination test: mid-range parameters earn
    about 0.25 a step with either aiming action, so with ``safe_reward=0.4`` *pass* looks best
    until the parameters have been learned, and a pair that only trains the parameters of the
    action it currently prefers locks itself into passing (``0.4 · 3 / 2.25 ≈ 0.53`` of the
    optimum).

    :param safe_reward: the reward of *pass*, in ``[0, 1]``.
    :param render_mode: ``None`` only (the bandit does not render); accepted so that
        ``gym.make("PamdpBandit-v0", render_mode=None)`` works like for the other environments.
    :raises TypeError: for any other ``render_mode`` (a ``TypeError``, as for an argument the
        environment does not take, so that SB3's ``make_vec_env``, which first tries
        ``render_mode="rgb_array"``, falls back to making it without one).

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

    def __init__(self, safe_reward: float = 0.25, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise TypeError(
                f"PamdpBandit-v0 does not render: render_mode must be None, got {render_mode!r}."
            )
        self.render_mode = None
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
        self._status = NOT_STARTED

    def _observation(self) -> np.ndarray:
        return np.array([*self._context, self._t / self.horizon], np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._t = 0
        self._status = RUNNING
        self._context = self.np_random.uniform(-1.0, 1.0, size=2)
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("PamdpBandit-v0", self._status)
        k, value = self._parse_action(action)
        c0, c1 = self._context
        if k == 0:
            u = (value - 5.0) / 5.0
            reward = (1.0 + c0) / 2.0 * max(0.0, 1.0 - abs(u - c1))
        elif k == 1:
            reward = (1.0 - c0) / 2.0 * max(0.0, 1.0 - abs(value + c1))
        else:
            reward = self.safe_reward
        self._t += 1
        terminated = self._t >= self.horizon
        if terminated:
            self._status = ENDED
        else:
            self._context = self.np_random.uniform(-1.0, 1.0, size=2)
        return self._observation(), float(reward), terminated, False, {}

    @staticmethod
    def _parse_action(action: Any) -> tuple[int, float]:
        """The action index and the chosen parameter (0.0 for *pass*), unclipped."""
        k, params = split_action(action, ACTION_NAMES, EXPECTED_ACTION, "PamdpBandit-v0")
        check_parameter_shapes(params, _SHAPES, ACTION_NAMES, EXPECTED_ACTION)
        if k == 2:
            return k, 0.0
        value = scalar_parameter(params[k], k, ACTION_NAMES, EXPECTED_ACTION)
        return k, value
