"""``ParameterPrior``: centre a PAMDP's parameters on a state-dependent prior, so that a
continuous agent's untrained, zero-centred output already acts as a hand-written rule does."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from pamdp.spaces import PamdpAction, check_pamdp_action_space

#: How close to ±1 a normalised parameter may come before ``atanh``: the bounds stay reachable to
#: within this, and ``atanh`` stays finite.
_EDGE = 1e-6


class ParameterPrior(gym.Wrapper):
    """Act in a PAMDP with parameters measured from a prior ``prior(observation)``.

    Published P-DQN and MP-DQN agents add a frozen linear map of the state to their parameter
    output (Bester, James & Konidaris, 2019, "Multi-Pass Q-Networks for Deep Reinforcement
    Learning with Parameterised Action Spaces"), so that an untrained agent kicks towards the
    ball and shoots near a post. This wrapper gives the same head start to any agent, without
    touching its network: in each parameter's ``[-1, 1]`` normalised units, the agent's
    parameter ``u`` is executed as

        ``tanh(atanh(u) + atanh(c))``, with ``c = prior(observation)``.

    ``u = 0``, the centre of the box (where an untrained SAC or TD3 acts), executes the prior;
    for every state the map is a bijection of the open box, so every parameter stays reachable
    and the agent can learn away from the prior wherever it is wrong. The action space is the
    wrapped environment's; the observation is passed on unchanged.

    :param env: a PAMDP, ``Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))``.
    :param prior: maps the observation the agent sees (this wrapper's, i.e. the wrapped
        environment's) to the flat parameters of all actions in ``[-1, 1]``, laid out as
        :class:`pamdp.ParameterLayout` says (P values). Values are clipped into the open box.
    :raises TypeError: if ``env``'s action space is not a PAMDP action space.

    Example::

        >>> import gymnasium as gym, numpy as np, pamdp
        >>> from pamdp.wrappers.parameter_prior import ParameterPrior
        >>> env = ParameterPrior(gym.make("PamdpBandit-v0"), lambda obs: np.full(2, 0.5))
        >>> obs, info = env.reset(seed=0)
        >>> k, params = env.action((0, (np.array([5.0]), np.array([0.0]), np.zeros(0))))
        >>> params[0]  # the centre of [0, 10] executes the prior, 0.5 in [-1, 1]
        array([7.5], dtype=float32)
    """

    def __init__(self, env: gym.Env, prior: Callable[[Any], Any]) -> None:
        super().__init__(env)
        self.layout = check_pamdp_action_space(env.action_space)
        self.prior = prior
        self._observation: Any = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._observation = observation
        return observation, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(self.action(action))
        self._observation = observation
        return observation, reward, terminated, truncated, info

    def action(self, action: Any) -> PamdpAction:
        """The action executed for the agent's ``action`` in the current state.

        :raises RuntimeError: before the first ``reset``.
        :raises ValueError: if the chosen action's parameters, or the prior's, are not finite,
            or the prior has the wrong number of values.
        """
        if self._observation is None:
            raise RuntimeError("ParameterPrior: call reset() before step().")
        k, params = action
        k = int(k)
        agent = self.layout.to_normalized(self.layout.join(params))
        self.layout.check_finite(k, agent, "ParameterPrior's agent")
        centre = np.asarray(self.prior(self._observation), np.float64).reshape(-1)
        if centre.shape != (self.layout.dim,):
            raise ValueError(
                f"ParameterPrior: the prior returned {centre.size} values; the environment has "
                f"{self.layout.dim} parameters ({self.layout.describe()})."
            )
        self.layout.check_finite(k, centre, "ParameterPrior's prior")
        limit = 1.0 - _EDGE
        shifted = np.tanh(
            np.arctanh(np.clip(agent, -limit, limit)) + np.arctanh(np.clip(centre, -limit, limit))
        )
        return self.layout.action(k, self.layout.to_env(shifted))
