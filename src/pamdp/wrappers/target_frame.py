"""The target seen from the agent: Moving's and Sliding's observation in the agent's own frame."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

_OBSERVATION_SIZE = 10  # gym-hybrid: x, y, s, cos θ, sin θ, x_T, y_T, d, inside, t / max_step


class TargetFrameObservation(gym.ObservationWrapper):
    """Append where the target lies *relative to the agent's heading* to the 10-dimensional
    ``Moving-v0`` / ``Sliding-v0`` observation.

    gym-hybrid observes the agent's position and heading and the target's position in the field's
    frame, so the turn that faces the target, ``atan2(y_T - y, x_T - x) - θ``, is a product of
    angles a small network has to discover. This wrapper hands it over. With ``(Δx, Δy)`` the
    offset from the agent to the target, the three features are

    - ``forward = Δx cos θ + Δy sin θ`` and ``left = -Δx sin θ + Δy cos θ``: the offset in the
      heading's frame;
    - ``bearing = atan2(left, forward) / π`` in ``[-1, 1]``: the turn that faces the target, as a
      fraction of a half turn (``TURN``'s parameter is the turn over ``max_turn = π / 2``, so a
      parameter of ``2 · bearing`` faces it when ``|bearing| ≤ 1/2``).

    The task is unchanged: it is the same information, in coordinates that make the control
    simple. The wrapper does not observe Sliding's direction of motion either.

    Example::

        >>> import gymnasium as gym
        >>> import pamdp
        >>> from pamdp.wrappers.target_frame import TargetFrameObservation
        >>> env = TargetFrameObservation(gym.make("Moving-v0"))
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, obs.dtype
        ((13,), dtype('float32'))

    :param env: an environment with gym-hybrid's 10-dimensional observation (``Moving-v0``,
        ``Sliding-v0``).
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
        reach = float(space.high[7])  # the largest distance to the target
        self.observation_space = spaces.Box(
            np.concatenate([space.low, [-reach, -reach, -1.0]]).astype(np.float32),
            np.concatenate([space.high, [reach, reach, 1.0]]).astype(np.float32),
            dtype=np.float32,
        )

    def observation(self, observation: Any) -> np.ndarray:
        """The observation followed by ``forward``, ``left`` and ``bearing``.

        :param observation: a gym-hybrid observation.
        :return: 13 values, as float32.
        """
        state = np.asarray(observation, dtype=np.float64)
        x, y, _, cos_heading, sin_heading, target_x, target_y = state[:7].tolist()
        dx, dy = target_x - x, target_y - y
        forward = dx * cos_heading + dy * sin_heading
        left = -dx * sin_heading + dy * cos_heading
        features = np.empty(_OBSERVATION_SIZE + 3, dtype=np.float32)
        features[:_OBSERVATION_SIZE] = state
        features[_OBSERVATION_SIZE:] = (forward, left, math.atan2(left, forward) / math.pi)
        return features
