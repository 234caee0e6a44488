"""The 17-feature observation of Robot Soccer Goal used by the published P-DQN / MP-DQN agents."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import RescaleObservation

from pamdp.envs.goal import GOAL_WIDTH, HALF_GOAL_WIDTH, HIGH, LOW, PITCH_LENGTH
from pamdp.wrappers.parameter_prior import ParameterPrior

_GOAL_LOW = LOW.astype(np.float32)
_GOAL_HIGH = HIGH.astype(np.float32)


def _goal_parameter_weights() -> tuple[tuple[float, ...], ...]:
    w = np.zeros((4, 17))
    w[0, 10], w[0, 14] = 0.5, 0.0625  # kick-to x <- ball x, keeper->ball dx
    w[1, 11], w[1, 15] = 5.0 / 6.0, 1.0 / 9.0  # kick-to y <- ball y, dy (no effect, see Goal-v0)
    return tuple(tuple(float(v) for v in row) for row in w)


_SHOOT = (GOAL_WIDTH / 2 - 1.0) / (GOAL_WIDTH / 2)  # ±6.01 of ±7.01: 0.857346647646...

#: The published Goal agents' frozen parameter prior ``W·s + b`` (cycraig/MP-DQN's
#: ``initialise-params``), from the 17 scaled features ``s`` of :func:`scaled_goal_features` to
#: the 4 parameters (kick-to x, y; shoot-left y; shoot-right y) in ``[-1, 1]``: Masson's
#: hand-written rule "kick the ball 2.5 ahead of itself, shoot 1 inside a post" in scaled units.
GOAL_PARAMETER_WEIGHTS = _goal_parameter_weights()
GOAL_PARAMETER_BIAS = (-0.375, 0.0, _SHOOT, -_SHOOT)
# The same as arrays, built once: goal_parameter_prior runs on every step.
_PRIOR_WEIGHTS = np.asarray(GOAL_PARAMETER_WEIGHTS)
_PRIOR_BIAS = np.asarray(GOAL_PARAMETER_BIAS)


class GoalObservationWrapper(gym.ObservationWrapper):
    """Append three keeper features to the 14-dimensional ``Goal-v0`` observation.

    With the ball at ``b = (s[10], s[11])`` and the goalie at ``q = (s[5], s[6])`` of the
    unscaled observation ``s``, the features are

    - ``s[14], s[15]``: the unit vector ``(b - q) / ||b - q||`` from the goalie to the ball (NaN
      if they coincide);
    - ``s[16]``: where the line through the goalie and the ball crosses the goal line
      ``x = 20``, clipped to ``[-7.01, 14.02]``. If the line is vertical it is ``-7.01`` when the
      goalie is below the ball and ``+7.01`` otherwise.

    The upper clip bound is the full goal width, 14.02, as in the MP-DQN code (a "fixed" variant
    elsewhere uses 7.01). The observation space is ``Box([LOW, -1, -1, -7.01], [HIGH, 1, 1,
    14.02])`` in float32, where ``LOW`` and ``HIGH`` are the bounds of ``Goal-v0``; it is sized
    statically. The features are computed in float64 from the wrapped environment's float32
    observation, which is not clipped, so like it they can leave the declared bounds.

    Example::

        >>> import gymnasium as gym
        >>> import pamdp
        >>> from pamdp.wrappers.goal_features import GoalObservationWrapper
        >>> env = GoalObservationWrapper(gym.make("Goal-v0"))
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, obs.dtype
        ((17,), dtype('float32'))

    :param env: an environment with the 14-dimensional ``Goal-v0`` observation space.
    :raises TypeError: if ``env`` has a different observation space.
    """

    def __init__(self, env: gym.Env) -> None:
        space = env.observation_space
        if not (
            isinstance(space, spaces.Box)
            and space.shape == (14,)
            and np.array_equal(space.low, _GOAL_LOW)
            and np.array_equal(space.high, _GOAL_HIGH)
        ):
            raise TypeError(
                "GoalObservationWrapper needs the 14-dimensional Goal-v0 observation space "
                f"Box(LOW, HIGH, (14,), float32) (unscaled); got {space}"
            )
        super().__init__(env)
        self.observation_space = spaces.Box(
            np.concatenate([LOW, [-1.0, -1.0, -HALF_GOAL_WIDTH]]).astype(np.float32),
            np.concatenate([HIGH, [1.0, 1.0, GOAL_WIDTH]]).astype(np.float32),
            dtype=np.float32,
        )

    def observation(self, observation: Any) -> np.ndarray:
        """The 17 features of a 14-dimensional observation.

        :param observation: a ``Goal-v0`` observation.
        :return: the observation followed by the three keeper features, as float32.
        """
        state = np.asarray(observation, dtype=np.float64)
        qx, qy, bx, by = state[[5, 6, 10, 11]].tolist()
        dx, dy = bx - qx, by - qy
        norm = math.sqrt(dx * dx + dy * dy)
        if norm == 0.0:
            direction_x = direction_y = math.nan
        else:
            direction_x, direction_y = dx / norm, dy / norm
        if qx == bx:
            projection = -HALF_GOAL_WIDTH if qy < by else HALF_GOAL_WIDTH
        else:
            g = (qy - by) / (qx - bx)
            c = by - g * bx
            projection = min(max(g * PITCH_LENGTH / 2 + c, -HALF_GOAL_WIDTH), GOAL_WIDTH)
        features = np.empty(17, dtype=np.float32)
        features[:14] = state
        features[14:] = (direction_x, direction_y, projection)
        return features


def scaled_goal_features(env: gym.Env) -> gym.Env:
    """The observation the published Goal agents learn from: the 17 features of
    :class:`GoalObservationWrapper`, mapped from their declared bounds to ``[-1, 1]`` (as
    MP-DQN's and Hybrid-SAC's ``ScaledStateWrapper`` do; values outside the bounds stay
    outside). Use it as a preset's ``env_wrapper``.

    Example::

        >>> import gymnasium as gym
        >>> import pamdp
        >>> from pamdp.wrappers.goal_features import scaled_goal_features
        >>> env = scaled_goal_features(gym.make("Goal-v0"))
        >>> env.observation_space
        Box(-1.0, 1.0, (17,), float32)
    """
    return RescaleObservation(GoalObservationWrapper(env), np.float32(-1), np.float32(1))


def goal_parameter_prior(observation: Any) -> np.ndarray:
    """The published Goal agents' parameter prior (:data:`GOAL_PARAMETER_WEIGHTS`,
    :data:`GOAL_PARAMETER_BIAS`) of one observation of :func:`scaled_goal_features`, as the 4
    parameters in ``[-1, 1]``."""
    features = np.asarray(observation, np.float64).reshape(-1)
    return _PRIOR_WEIGHTS @ features + _PRIOR_BIAS


def scaled_goal_features_with_prior(env: gym.Env) -> gym.Env:
    """:func:`scaled_goal_features` with parameters centred on the published agents' prior
    (:class:`pamdp.wrappers.parameter_prior.ParameterPrior` with
    :func:`goal_parameter_prior`): what P-DQN and MP-DQN start from on Goal, given to agents
    whose networks have no pass-through layer. Use it as a preset's ``env_wrapper``.

    Example::

        >>> import gymnasium as gym, numpy as np
        >>> import pamdp
        >>> from pamdp.wrappers.goal_features import scaled_goal_features_with_prior
        >>> env = scaled_goal_features_with_prior(gym.make("Goal-v0"))
        >>> obs, info = env.reset(seed=0)
        >>> centre = (np.array([20.0, 0.0]), np.array([0.0]), np.array([0.0]))
        >>> env.action((1, centre))[1][1]  # shoot-left at the centre: 1 inside the post
        array([6.01], dtype=float32)
    """
    return ParameterPrior(scaled_goal_features(env), goal_parameter_prior)
