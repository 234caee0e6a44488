"""``PamdpToMdp``: the decomposed MDP of a PAMDP, as one Gymnasium environment."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pamdp.spaces import check_pamdp_action_space
from pamdp.wrappers.adapters import as_pamdp_env

DISCRETE_PHASE = -1


def check_box_observation_space(space: spaces.Space, what: str) -> spaces.Box:
    """Return ``space`` if it is a flat ``Box``, else raise a ``TypeError`` naming ``what``."""
    if not (isinstance(space, spaces.Box) and len(space.shape) == 1):
        raise TypeError(
            f"{what} needs a flat Box observation space, got {space!r}. Wrap the environment "
            "in gymnasium.wrappers.FlattenObservation first."
        )
    return space


class PamdpToMdp(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Turn a PAMDP into the equivalent MDP that alternates discrete and parameter decisions.

    Each PAMDP step ``(k, θ)`` becomes two steps of this environment:

    1. in the *discrete phase* (phase ``-1``) the action is the discrete action ``k`` (an
       ``int``); nothing happens in the wrapped environment, the reward is 0 and the next
       observation is the same state in phase ``k``;
    2. in the *parameter phase* (phase ``k``) the action is the parameter array of action
       ``k`` (an element of ``action_space[1][k]``); ``(k, θ)`` is submitted to the wrapped
       PAMDP, whose reward, next state and end flags are returned, back in phase ``-1``.

    :attr:`action_space` is the PAMDP's ``Tuple(Discrete(K), Tuple(Box_0..Box_{K-1}))`` (a
    ``OneOf`` environment's too, after :func:`~pamdp.wrappers.as_pamdp_env`), and both phases
    accept any of its elements ``(k, (θ_0, ..., θ_{K-1}))``, reading only the half they need:
    the discrete phase reads ``k`` and the parameter phase of ``k`` reads ``θ_k``. So
    ``env.step(env.action_space.sample())`` is a valid step in either phase, and Gymnasium's
    ``check_env`` passes. The short forms above (``k`` alone, ``θ`` alone) are what agents send.

    Observations are ``[phase, *state]`` (float32). With ``gamma`` given, the parameter step's
    reward is scaled by ``γ^{-1/2}`` and :attr:`discount` is ``γ^{1/2}``: then the decomposed
    MDP has the PAMDP's value function at every state (Proposition 1), so an optimal policy of
    one is optimal for the other. Without ``gamma`` rewards pass through unchanged and
    :attr:`discount` is ``None``.

    :param env: a PAMDP environment (action space ``Tuple(Discrete(K), Tuple(Box_0..Box_{K-1}))``
        or an equivalent Gymnasium ``OneOf``, flat ``Box`` observations).
    :param gamma: the PAMDP's discount factor in ``(0, 1]``, or ``None``.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> env = pamdp.PamdpToMdp(gym.make("Platform-v0"), gamma=0.99)
        >>> obs, info = env.reset(seed=0)
        >>> obs[0]                      # -1: a discrete action is expected
        np.float32(-1.0)
        >>> obs, r, *_ = env.step(1)    # choose "hop" ...
        >>> obs[0], r
        (np.float32(1.0), 0.0)
        >>> obs, r, terminated, truncated, info = env.step([300.0])   # ... and hop 300
        >>> obs[0]
        np.float32(-1.0)
        >>> obs, *_ = env.step(env.action_space.sample())   # a sampled action is valid too
        >>> int(obs[0]) in (0, 1, 2)
        True

    Reference: the decomposition of a parameterised action into a discrete and a parameter
    decision follows Masson, Ranchod & Konidaris (2016), AAAI.
    """

    def __init__(self, env: gym.Env, gamma: float | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, gamma=gamma)
        env = as_pamdp_env(env)  # a OneOf environment gets its adapter inside this wrapper
        super().__init__(env)
        self.layout = check_pamdp_action_space(env.action_space)
        state_space = check_box_observation_space(env.observation_space, "PamdpToMdp")
        if gamma is not None and not 0.0 < gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {gamma}.")
        self.gamma = gamma
        self.discount = None if gamma is None else gamma**0.5
        self._reward_scale = 1.0 if gamma is None else gamma**-0.5
        low = np.concatenate([[DISCRETE_PHASE], state_space.low]).astype(np.float32)
        high = np.concatenate([[self.layout.n_actions - 1], state_space.high]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = env.action_space
        self.phase = DISCRETE_PHASE
        self._state: np.ndarray | None = None
        # The PAMDP reads only the chosen action's parameters; the others get their box centre.
        self._fillers = tuple(
            ((box.low + box.high) / 2).astype(box.dtype) for box in env.action_space[1]
        )

    def _observation(self) -> np.ndarray:
        assert self._state is not None
        return np.concatenate([[self.phase], self._state]).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        state, info = self.env.reset(seed=seed, options=options)
        self._state = np.asarray(state)
        self.phase = DISCRETE_PHASE
        return self._observation(), {**info, "phase": self.phase}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._state is None:
            raise RuntimeError("Call reset() before step().")
        pair = self._as_pair(action)
        if self.phase == DISCRETE_PHASE:
            k = self._discrete_action(action if pair is None else pair[0])
            self.phase = k
            return self._observation(), 0.0, False, False, {"phase": k}
        k = self.phase
        theta = self._parameters(k, action if pair is None else pair[1][k])
        params = tuple(theta if j == k else filler for j, filler in enumerate(self._fillers))
        state, reward, terminated, truncated, info = self.env.step((k, params))
        self._state = np.asarray(state)
        self.phase = DISCRETE_PHASE
        reward = float(reward) * self._reward_scale
        return self._observation(), reward, terminated, truncated, {**info, "phase": self.phase}

    def _as_pair(self, action: Any) -> tuple[Any, tuple[Any, ...]] | None:
        """``action`` if it is an element ``(k, (θ_0, ..., θ_{K-1}))`` of the action space's
        shape (``k`` an integer), else ``None`` (a short form, or a wrong action)."""
        if (
            isinstance(action, tuple)
            and len(action) == 2
            and isinstance(action[0], (int, np.integer))
            and not isinstance(action[0], (bool, np.bool_))
            and isinstance(action[1], tuple)
            and len(action[1]) == self.layout.n_actions
        ):
            return action
        return None

    def _discrete_action(self, action: Any) -> int:
        expected = f"one integer in [0, {self.layout.n_actions}) or an action-space element"
        try:
            k = np.asarray(action)
        except ValueError:  # a ragged sequence
            k = np.asarray(None)
        if k.size != 1 or not np.issubdtype(k.dtype, np.integer):
            got = " ".join(repr(action).split())  # NumPy prints long arrays on several lines
            raise ValueError(f"In the discrete phase the action must be {expected}, got {got}.")
        k = int(k.reshape(()))
        if not 0 <= k < self.layout.n_actions:
            raise ValueError(
                f"In the discrete phase, action {k} is out of range: expected {expected}."
            )
        return k

    def _parameters(self, k: int, action: Any) -> np.ndarray:
        box = self.action_space[1][k]
        expected = (
            f"its parameters, an array of shape {box.shape} (an element of {box!r}), or an "
            "action-space element"
        )
        try:
            theta = np.asarray(action, dtype=box.dtype)
        except (TypeError, ValueError):  # a ragged sequence, a string, None
            theta = None
        if theta is None or theta.shape != box.shape:
            got = "a value that is not a numeric array" if theta is None else f"shape {theta.shape}"
            raise ValueError(
                f"In the parameter phase of action {k} the action must be {expected}; got {got}."
            )
        return theta
