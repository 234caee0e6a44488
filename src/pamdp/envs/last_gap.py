"""A corridor whose last gap only a run-up clears: the smallest PAMDP with Platform's failure."""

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

ACTION_NAMES = ("walk", "jump")
_SHAPES = ((1,), (1,))
EXPECTED_ACTION = (
    "(k, (p_walk, p_jump)) with k an int in {0: walk, 1: jump} and each parameter of shape (1,) "
    "(or a scalar)"
)
#: The platforms, ``(start, end)``, along a corridor of length :data:`LENGTH`.
PLATFORMS = ((0.0, 0.6), (0.8, 1.4), (1.6, 2.2), (2.9, 3.2))
LENGTH = 3.2


class LastGapEnv(gym.Env):
    """Walk and jump along four platforms; the last gap is wider than a jump from where the
    previous one lands.

    Platforms span ``[0, 0.6]``, ``[0.8, 1.4]``, ``[1.6, 2.2]`` and ``[2.9, 3.2]``; the agent
    starts at ``x`` drawn uniformly from ``[0, 0.3]``. The actions are

    - ``0`` *walk* ``(d ∈ [0, 0.6])``: move ``d`` forward; walking past a platform's end falls;
    - ``1`` *jump* ``(d ∈ [0, 0.8])``: land ``d`` further on; landing in a gap falls.

    The reward is the distance covered divided by the corridor's length (3.2); landing on the
    last platform reaches the end (``x = 3.2``, ``is_success``), so a successful episode returns
    ``1 - x_0 / 3.2 ≥ 0.9``. Falling ends an episode where the agent fell; 20 steps truncate it.

    The first two gaps (0.2 wide) can be jumped from wherever the agent starts or lands. The
    last one (0.7 wide) only from the last 0.1 of the third platform: an agent that jumps where
    it lands after the second gap falls into the last gap, with a return of about 0.7, the
    near-miss a pair stops at when it stops exploring (Platform's last gap,
    docs/platform-last-gap.md). The goal takes two choices in a row that this policy does not
    make: *walk* to the edge, then *jump* far.

    The observation is ``(x / 3.2, distance to the current platform's end, width of the next
    gap)`` (the last two 0 after a fall); values outside the parameter bounds are clipped, a
    non-finite chosen parameter raises :class:`ValueError`.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> env = gym.make("LastGap-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step((0, ([0.6], [0.0])))
        >>> terminated, info
        (True, {'is_success': False, 'fell': True})
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    max_steps = 20
    max_walk = 0.6
    max_jump = 0.8

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise TypeError(
                f"LastGap-v0 does not render: render_mode must be None, got {render_mode!r}."
            )
        self.render_mode = None
        self.observation_space = spaces.Box(0.0, 1.0, (3,), np.float32)
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(2),
                spaces.Tuple(
                    (
                        spaces.Box(0.0, self.max_walk, (1,), np.float32),
                        spaces.Box(0.0, self.max_jump, (1,), np.float32),
                    )
                ),
            )
        )
        self._x = 0.0
        self._t = 0
        self._status = NOT_STARTED

    @staticmethod
    def _platform(x: float) -> int | None:
        """The platform ``x`` stands on, or ``None`` over a gap."""
        for i, (start, end) in enumerate(PLATFORMS):
            if start <= x <= end:
                return i
        return None

    def _observation(self) -> np.ndarray:
        i = self._platform(self._x)
        if i is None:  # fallen into a gap: no edge ahead
            return np.array([self._x / LENGTH, 0.0, 0.0], np.float32)
        edge = PLATFORMS[i][1] - self._x
        gap = PLATFORMS[i + 1][0] - PLATFORMS[i][1] if i + 1 < len(PLATFORMS) else 0.0
        return np.array([self._x / LENGTH, edge, gap], np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._x = float(self.np_random.uniform(0.0, 0.3))
        self._t = 0
        self._status = RUNNING
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("LastGap-v0", self._status)
        k, params = split_action(action, ACTION_NAMES, EXPECTED_ACTION, "LastGap-v0")
        check_parameter_shapes(params, _SHAPES, ACTION_NAMES, EXPECTED_ACTION)
        value = scalar_parameter(params[k], k, ACTION_NAMES, EXPECTED_ACTION)
        before, platform = self._x, self._platform(self._x)
        if k == 0:
            self._x = min(before + float(np.clip(value, 0.0, self.max_walk)), LENGTH)
            fell = self._x > PLATFORMS[platform][1]  # walked off the end
        else:
            self._x = min(before + float(np.clip(value, 0.0, self.max_jump)), LENGTH)
            fell = self._platform(self._x) is None
        success = not fell and self._platform(self._x) == len(PLATFORMS) - 1
        if success:
            self._x = LENGTH
        self._t += 1
        terminated = fell or success
        truncated = not terminated and self._t >= self.max_steps
        if terminated or truncated:
            self._status = ENDED
        reward = (self._x - before) / LENGTH
        return self._observation(), reward, terminated, truncated, {
            "is_success": success, "fell": fell
        }
