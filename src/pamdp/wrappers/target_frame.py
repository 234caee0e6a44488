"""The target and the motion seen from the agent: Moving's and Sliding's observation in the
agent's own frame."""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

_OBSERVATION_SIZE = 10  # gym-hybrid: x, y, s, cos θ, sin θ, x_T, y_T, d, inside, t / max_step
_N_FEATURES = 5


class TargetFrameObservation(gym.Wrapper):
    """Append where the target lies and where the agent moves, *relative to its heading*, to
    the 10-dimensional ``Moving-v0`` / ``Sliding-v0`` observation.

    gym-hybrid observes the agent's position and heading and the target's position in the field's
    frame, so the turn that faces the target, ``atan2(y_T - y, x_T - x) - θ``, is a product of
    angles a small network has to discover; and Sliding does not observe the direction the agent
    moves in at all (only its heading, the direction of thrust). This wrapper hands both over.
    With ``(Δx, Δy)`` the offset from the agent to the target, the five features are

    - ``forward = Δx cos θ + Δy sin θ`` and ``left = -Δx sin θ + Δy cos θ``: the offset in the
      heading's frame;
    - ``bearing = atan2(left, forward) / π`` in ``[-1, 1]``: the turn that faces the target, as a
      fraction of a half turn (``TURN``'s parameter is the turn over ``max_turn = π / 2``, so a
      parameter of ``2 · bearing`` faces it when ``|bearing| ≤ 1/2``);
    - ``v_forward``, ``v_left``: the velocity in the heading's frame, the last step's change of
      position over the time step ``delta_t`` (zero after ``reset``, where the agent is at rest).
      The positions update with the new velocity (semi-implicitly), so this is the velocity now.
      In Moving it is ``(s, 0)``; in Sliding it is the momentum the heading does not show.

    The task is unchanged: everything is computed from the observations the agent has seen, as a
    frame stack would be.

    Example::

        >>> import gymnasium as gym, numpy as np, pamdp
        >>> from pamdp.wrappers.target_frame import TargetFrameObservation
        >>> env = TargetFrameObservation(gym.make("Sliding-v0"))
        >>> obs = env.reset(seed=1)[0]
        >>> obs.shape, round(float(obs[12]), 3)  # 15 values; the bearing is within ±1/2
        ((15,), -0.144)
        >>> turn = np.array([2 * obs[12]])  # so one turn faces the target
        >>> obs = env.step((1, (np.zeros(1), turn, np.zeros(0))))[0]
        >>> abs(float(obs[12])) < 1e-4
        True

    :param env: an environment with gym-hybrid's 10-dimensional observation (``Moving-v0``,
        ``Sliding-v0``); its ``delta_t`` is read from the unwrapped environment (default 0.005).
    :raises TypeError: if ``env`` has a different observation space.
    """

    def __init__(self, env: gym.Env) -> None:
        space = env.observation_space
        if not (isinstance(space, spaces.Box) and space.shape == (_OBSERVATION_SIZE,)):
            raise TypeError(
                "TargetFrameObservation needs gym-hybrid's 10-dimensional observation "
                f"(Moving-v0, Sliding-v0): a Box of shape (10,); got {space}"
            )
        super().__init__(env)
        self._delta_t = float(getattr(env.unwrapped, "delta_t", 0.005))
        reach = float(space.high[7])  # the largest distance to the target
        speed = float(space.high[2])
        self.observation_space = spaces.Box(
            np.concatenate([space.low, [-reach, -reach, -1.0, -speed, -speed]]).astype(np.float32),
            np.concatenate([space.high, [reach, reach, 1.0, speed, speed]]).astype(np.float32),
            dtype=np.float32,
        )
        self._position = (0.0, 0.0)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        state = np.asarray(obs, dtype=np.float64)
        self._position = (float(state[0]), float(state[1]))
        return self._features(state, 0.0, 0.0), info

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        state = np.asarray(obs, dtype=np.float64)
        x, y = float(state[0]), float(state[1])
        velocity_x = (x - self._position[0]) / self._delta_t
        velocity_y = (y - self._position[1]) / self._delta_t
        self._position = (x, y)
        return self._features(state, velocity_x, velocity_y), reward, terminated, truncated, info

    @staticmethod
    def _features(state: np.ndarray, velocity_x: float, velocity_y: float) -> np.ndarray:
        x, y, _, cos_heading, sin_heading, target_x, target_y = state[:7].tolist()
        dx, dy = target_x - x, target_y - y
        forward = dx * cos_heading + dy * sin_heading
        left = -dx * sin_heading + dy * cos_heading
        features = np.empty(_OBSERVATION_SIZE + _N_FEATURES, dtype=np.float32)
        features[:_OBSERVATION_SIZE] = state
        features[_OBSERVATION_SIZE:] = (
            forward,
            left,
            math.atan2(left, forward) / math.pi,
            velocity_x * cos_heading + velocity_y * sin_heading,
            -velocity_x * sin_heading + velocity_y * cos_heading,
        )
        return features
