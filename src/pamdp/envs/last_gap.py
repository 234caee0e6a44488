"""A last gap that only a jump from its edge clears: Platform's last-gap failure in two steps."""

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
#: The shortest jump that clears the gap from its edge.
CLEARING_JUMP = 0.8
#: What walking to the edge pays; landing after it pays the rest of 1.
WALK_REWARD = 0.2


class LastGapEnv(gym.Env):
    """Stand a little way back from a gap: jump now and fall short, or walk to the edge first.

    Two decisions, as at Platform's last gap (docs/platform-last-gap.md), with the actions

    - ``0`` *walk* ``(speed ∈ [0, 1])``: from the start, reach the edge whatever the speed
      (reward 0.2); from the edge, walk off it and fall (0);
    - ``1`` *jump* ``(d ∈ [0, 1])``: from the start, fall into the gap, covering more of it the
      further the jump (reward ``0.6 + 0.3·d``, at most 0.9: the near miss); from the edge, land
      on the far side if ``d ≥ 0.8`` (reward 0.8, ``is_success``), else fall (0).

    So the goal returns 1.0, the near miss up to 0.9, and the longest jump is the best one in
    both states: what the parameter agent learns from the near miss lands from the edge too,
    and only the discrete choice at the start is missing. The two states are close in the
    observation, and a discrete agent that acts alike in both walks off the edge as often as
    it walks to it, which makes the near miss its best choice (docs/platform-last-gap.md).

    The observation is the distance to the edge, drawn uniformly from ``[0.05, 0.3]`` at reset
    and 0 from the edge on. Parameters outside their bounds are clipped; a non-finite chosen
    parameter raises :class:`ValueError`. Every episode ends (terminates) by its second step.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> env = gym.make("LastGap-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step((1, ([0.0], [1.0])))
        >>> round(reward, 6), terminated, info  # jumping at once: the near miss
        (0.9, True, {'is_success': False, 'fell': True})
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise TypeError(
                f"LastGap-v0 does not render: render_mode must be None, got {render_mode!r}."
            )
        self.render_mode = None
        self.observation_space = spaces.Box(0.0, 1.0, (1,), np.float32)
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(2),
                spaces.Tuple(
                    (
                        spaces.Box(0.0, 1.0, (1,), np.float32),
                        spaces.Box(0.0, 1.0, (1,), np.float32),
                    )
                ),
            )
        )
        self._distance = 0.0
        self._status = NOT_STARTED

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._distance = float(self.np_random.uniform(0.05, 0.3))
        self._status = RUNNING
        return np.array([self._distance], np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._status != RUNNING:
            raise step_refused("LastGap-v0", self._status)
        k, params = split_action(action, ACTION_NAMES, EXPECTED_ACTION, "LastGap-v0")
        check_parameter_shapes(params, _SHAPES, ACTION_NAMES, EXPECTED_ACTION)
        value = float(np.clip(scalar_parameter(params[k], k, ACTION_NAMES, EXPECTED_ACTION), 0, 1))
        at_edge = self._distance == 0.0
        self._distance = 0.0
        if not at_edge and k == 0:
            return np.zeros(1, np.float32), WALK_REWARD, False, False, {
                "is_success": False, "fell": False
            }
        self._status = ENDED
        if not at_edge:  # jumped at once
            reward, success = 0.6 + 0.3 * value, False
        else:
            success = k == 1 and value >= CLEARING_JUMP
            reward = 1.0 - WALK_REWARD if success else 0.0
        return np.zeros(1, np.float32), reward, True, False, {
            "is_success": success, "fell": not success
        }
