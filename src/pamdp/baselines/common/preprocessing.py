"""What a baseline sees: the observation pipeline inside the agent.

**What the agent sees.** A baseline is always given the *plain* PAMDP environment (e.g.
``gym.make("Goal-v0")``), the same one :meth:`BaselineAgent.predict` and
:meth:`BaselineAgent.evaluate` act in. The published wrapper stack of the reference
experiments (cycraig/MP-DQN) is applied inside the agent, explicitly and in this order:

1. *domain features* (``domain_features=True``, Goal only): the 14 → 17 features of
   :class:`pamdp.wrappers.goal_features.GoalObservationWrapper`;
2. *state scaling* (``scale_state=True``): every observation dimension with finite bounds is
   mapped affinely from its declared bounds to ``[-1, 1]``, ``s' = 2(s - low)/(high - low) - 1``
   (no clipping);
3. *parameter scaling* (deep agents always, Q-PAMDP with ``scale_parameters=True``): the agent
   emits the flat parameter vector in ``[-1, 1]`` and the chosen action's slice is mapped to the
   environment's bounds by :meth:`pamdp.ParameterLayout.to_env` (which clips to the bounds; the
   benchmark environments clip too, so this equals the reference's unclipped mapping);
4. *reward scaling* (``reward_scale``): the agent learns from ``reward_scale · r``; every logged
   or evaluated return is unscaled;
5. *episode cap* (``max_episode_steps``): a training episode is cut after this many decisions
   and its last transition is stored as non-terminal (truncation).

:meth:`BaselineAgent.preprocess` is step 1–2 and :attr:`BaselineAgent.agent_observation_space`
its output space; ``agent.describe_inputs()`` prints the whole stack.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


@dataclass(frozen=True)
class StackConfig:
    """The fields of every baseline configuration that define what the agent sees; each
    baseline's configuration extends it."""

    #: scale the state to ``[-1, 1]`` from the observation space's bounds
    scale_state: bool = True
    #: add Goal's keeper features (:func:`goal_features`), as the published Goal agents do
    domain_features: bool = False
    #: factor on the rewards the agent learns from (evaluations stay unscaled)
    reward_scale: float = 1.0
    #: training episodes are cut after this many steps; ``None``: never
    max_episode_steps: int | None = 250


def goal_features(env: gym.Env) -> gym.ObservationWrapper:
    """The Goal 14 → 17 feature wrapper around ``env`` (used for its ``observation`` method
    and ``observation_space``).

    :raises ValueError: if ``env`` does not have the 14-dimensional Goal-v0 observations.
    """
    from pamdp.wrappers.goal_features import GoalObservationWrapper

    try:
        return GoalObservationWrapper(env)
    except TypeError as e:
        raise ValueError(
            "domain_features=True adds the Goal-v0 keeper features and needs an environment "
            f"with the plain 14-dimensional Goal-v0 observations ({e}). Use "
            "domain_features=False for other environments."
        ) from e


class ObservationPipeline:
    """Steps 1–2 of the stack: optional domain features, then optional ``[-1, 1]`` scaling.

    :param raw_space: the environment's observation space (a flat, 1-D ``Box``).
    :param features: a feature wrapper (its ``observation(obs)`` and ``observation_space``
        are used) or ``None``.
    :param scale: map every dimension with finite, non-degenerate bounds to ``[-1, 1]``.
    """

    def __init__(
        self, raw_space: spaces.Box, features: gym.ObservationWrapper | None, scale: bool
    ) -> None:
        self.raw_space = raw_space
        self.features = features
        self.scale = scale
        space = features.observation_space if features is not None else raw_space
        low = np.asarray(space.low, np.float64)
        high = np.asarray(space.high, np.float64)
        self.feature_space = space
        self._scaled = np.isfinite(low) & np.isfinite(high) & (high > low)
        self._low = np.where(self._scaled, low, 0.0)
        self._width = np.where(self._scaled, high - low, 1.0)
        if scale:
            out_low = np.where(self._scaled, -1.0, low).astype(np.float32)
            out_high = np.where(self._scaled, 1.0, high).astype(np.float32)
            self.space = spaces.Box(out_low, out_high, dtype=np.float32)
        else:
            self.space = spaces.Box(low.astype(np.float32), high.astype(np.float32))

    @property
    def dim(self) -> int:
        return int(self.space.shape[0])

    def __call__(self, observation: Any) -> np.ndarray:
        """The agent's view of one observation ``(d,)`` or a batch ``(n, d)``, as float32."""
        obs = np.asarray(observation, np.float64)
        if obs.ndim == 2:
            return np.stack([self(row) for row in obs]) if len(obs) else obs.astype(np.float32)
        if self.features is not None:
            obs = np.asarray(self.features.observation(obs), np.float64)
        if self.scale:
            obs = np.where(self._scaled, 2.0 * (obs - self._low) / self._width - 1.0, obs)
        return obs.astype(np.float32)

    def describe(self) -> str:
        parts = [f"raw observation {self.raw_space.shape}"]
        if self.features is not None:
            parts.append(f"{type(self.features).__name__} -> {self.feature_space.shape}")
        if self.scale:
            parts.append(f"scaled to [-1, 1] ({int(self._scaled.sum())} dims)")
        return " -> ".join(parts)


class SpacesOnlyEnv(gym.Env):
    """Stands in for the environment of an agent loaded for prediction only."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        raise RuntimeError("This agent was loaded without an environment; pass env= to load().")

    def step(self, action: Any) -> Any:
        raise RuntimeError("This agent was loaded without an environment; pass env= to load().")
