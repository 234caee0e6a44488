"""A navigation PAMDP of our own that no preset knows: move with a direction and a speed, act
when close to the target."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.envs.contract import (
    ENDED,
    NOT_STARTED,
    RUNNING,
    check_parameter_shapes,
    split_action,
    step_refused,
)

ACTION_NAMES = ("move", "act")
_SHAPES = ((2,), (0,))
EXPECTED_ACTION = (
    "(k, (p_move, p_act)) with k an int in {0: move, 1: act}, p_move = (direction, speed) of "
    "shape (2,) and p_act of shape (0,)"
)


class NavigationEnv(gym.Env):
    """Reach a target in the plane and act there.

    The agent and the target start at uniform random points of the square ``[-1, 1]^2``, at
    least :attr:`min_start_distance` apart. The actions are

    - ``0`` *move* ``(direction ∈ [-1, 1], speed ∈ [0, 1])``: a step of length
      ``max_step · speed`` towards the angle ``π · direction``, stopped at the square's edge;
      the reward is the decrease in distance to the target;
    - ``1`` *act* (no parameters): within :attr:`radius` of the target, reward ``1`` and the
      episode ends with ``is_success``; elsewhere a penalty of ``act_penalty``.

    The episode is truncated after ``max_steps`` steps (``time_limit`` in the info). The
    observation is the agent's position, the target's, the vector between them and the
    distance. An episode that walks straight to the target and acts returns about
    ``1 + d_0`` for a start distance ``d_0``; one that never acts returns at most ``d_0``.

    The domain exists to check :mod:`pamdp`'s defaults on a task that no preset was tuned
    for; it is not a published benchmark. Values outside the parameter bounds are clipped; a
    non-finite chosen parameter raises :class:`ValueError`.

    :param max_steps: the steps after which an episode is truncated.
    :param render_mode: ``None`` only.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> env = gym.make("Navigation-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step((1, ([0.0, 0.0], [])))
        >>> reward, terminated, info["is_success"]
        (-0.1, False, False)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    max_step = 0.2
    radius = 0.15
    act_penalty = -0.1
    min_start_distance = 0.5

    def __init__(self, max_steps: int = 100, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise TypeError(
                f"Navigation-v0 does not render: render_mode must be None, got {render_mode!r}."
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}.")
        self.render_mode = None
        self.max_steps = max_steps
        self.observation_space = spaces.Box(-3.0, 3.0, (7,), np.float32)
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(2),
                spaces.Tuple(
                    (
                        spaces.Box(np.array([-1.0, 0.0], np.float32), np.ones(2, np.float32)),
                        spaces.Box(0.0, 0.0, (0,), np.float32),
                    )
                ),
            )
        )
        self._agent = np.zeros(2)
        self._target = np.zeros(2)
        self._t = 0
        self._status = NOT_STARTED

    def _distance(self) -> float:
        return float(np.linalg.norm(self._target - self._agent))

    def _observation(self) -> np.ndarray:
        offset = self._target - self._agent
        return np.array([*self._agent, *self._target, *offset, self._distance()], np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._agent = self.np_random.uniform(-1.0, 1.0, size=2)
        self._target = self.np_random.uniform(-1.0, 1.0, size=2)
        while self._distance() < self.min_start_distance:
            self._target = self.np_random.uniform(-1.0, 1.0, size=2)
        self._t = 0
        self._status = RUNNING
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("Navigation-v0", self._status)
        k, move = self._parse_action(action)
        success = False
        if k == 0:
            before = self._distance()
            direction, speed = move
            angle = math.pi * float(np.clip(direction, -1.0, 1.0))
            length = self.max_step * float(np.clip(speed, 0.0, 1.0))
            step = length * np.array([math.cos(angle), math.sin(angle)])
            self._agent = np.clip(self._agent + step, -1.0, 1.0)
            reward = before - self._distance()
        elif self._distance() <= self.radius:
            reward, success = 1.0, True
        else:
            reward = self.act_penalty
        self._t += 1
        truncated = not success and self._t >= self.max_steps
        if success or truncated:
            self._status = ENDED
        info = {"is_success": success, "time_limit": truncated}
        return self._observation(), float(reward), success, truncated, info

    @staticmethod
    def _parse_action(action: Any) -> tuple[int, np.ndarray]:
        """The action index and the move's (direction, speed), unclipped."""
        k, params = split_action(action, ACTION_NAMES, EXPECTED_ACTION, "Navigation-v0")
        check_parameter_shapes(params, _SHAPES, ACTION_NAMES, EXPECTED_ACTION)
        if k == 1:
            return k, np.zeros(2)
        try:
            move = np.asarray(params[0], dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(
                f"The parameter of action 0 (move) must be two real numbers; got {params[0]!r}. "
                f"Expected {EXPECTED_ACTION}."
            ) from None
        if not np.all(np.isfinite(move)):
            raise ValueError(f"The parameter of action 0 (move) must be finite; got {move}.")
        return k, move
