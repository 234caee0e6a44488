"""``PamdpToMdpView``: the two ordinary MDPs in which a discrete and a continuous agent learn.

Both views share one set of live PAMDP environments (:class:`LivePamdp`). In the *discrete
view* an agent chooses ``k`` and the continuous partner fills in the parameters; in the
*parameter view* the discrete partner has already chosen ``k`` and the agent supplies the
parameters. Each view is a Stable-Baselines3 ``VecEnv`` with a plain ``Discrete`` or ``Box``
action space, so any SB3 algorithm can learn in it unmodified.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from pamdp.hybrid.targets import TARGET_OBSERVATION
from pamdp.spaces import ParameterLayout, check_pamdp_action_space
from pamdp.wrappers.adapters import OneOfParameters, one_of_action
from pamdp.wrappers.decomposed import check_box_observation_space

#: A partner policy: a batch of view observations in, a batch of view actions out.
Partner = Callable[[np.ndarray], np.ndarray]


def with_action(states: np.ndarray, ks: np.ndarray, n_actions: int) -> np.ndarray:
    """The enhanced states ``(s, one-hot k)``: each state with its chosen action appended."""
    onehot = np.zeros((len(ks), n_actions), np.float32)
    onehot[np.arange(len(ks)), ks] = 1.0
    return np.concatenate([np.asarray(states, np.float32), onehot], axis=1)


@dataclass(frozen=True)
class PamdpTransition:
    """One step of every live environment: ``(s, k, θ) → r, s'``, with ``θ`` flat in ``[-1, 1]``
    and ``r`` after the reward scale. Where an episode ended, ``next_states`` holds the next
    episode's first state (the ``VecEnv`` reset it) and ``infos`` its ``terminal_observation``.
    """

    states: np.ndarray
    ks: np.ndarray
    params: np.ndarray
    next_states: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    infos: list[dict]

    def final_states(self) -> np.ndarray:
        """``next_states`` with each ended episode's terminal state in place of the reset."""
        final = self.next_states.copy()
        for i, done in enumerate(self.dones):
            if done and "terminal_observation" in self.infos[i]:
                final[i] = self.infos[i]["terminal_observation"]
        return final


class LivePamdp:
    """The live PAMDP environments that both views step, and their current state.

    :param venv: a ``VecEnv`` of PAMDP environments (each usually wrapped in SB3's ``Monitor``,
        so that PAMDP episode statistics are recorded once, at this level). Environments with
        a Gymnasium ``OneOf`` action space are accepted: their actions are converted with
        :class:`pamdp.OneOfParameters`' rule.
    :param reward_scale: factor applied to the rewards the views pass on (the learners'
        rewards); what ``venv``'s own wrappers record is unscaled.
    """

    def __init__(self, venv: VecEnv, reward_scale: float = 1.0) -> None:
        self.venv = venv
        self.reward_scale = reward_scale
        space = venv.action_space
        self._one_of = space if isinstance(space, spaces.OneOf) else None
        if self._one_of is not None:
            space = OneOfParameters.pamdp_space(self._one_of)
        self.layout: ParameterLayout = check_pamdp_action_space(space)
        self.state_space = check_box_observation_space(venv.observation_space, "PamdpToMdpView")
        self.num_envs = venv.num_envs
        self.state: np.ndarray | None = None
        self.episode_starts = np.ones(self.num_envs, dtype=bool)
        #: Increases with every reset and step; views use it to know their cache is stale.
        self.version = 0
        #: Called with every step's :class:`PamdpTransition`, whichever view took it.
        self.listeners: list[Callable[[PamdpTransition], None]] = []

    def reset(self) -> np.ndarray:
        self.state = np.asarray(self.venv.reset())
        self.episode_starts = np.ones(self.num_envs, dtype=bool)
        self.version += 1
        return self.state

    def step(
        self, ks: np.ndarray, normalized_params: np.ndarray, source: str
    ) -> VecEnvStepReturn:
        """Submit ``(k_i, θ_i)`` to every environment; ``θ`` is flat and in ``[-1, 1]``.

        :param source: who produced ``θ``, named in the error if it is not finite.
        """
        if self.state is None:
            raise RuntimeError("The PAMDP environments have not been reset yet.")
        layout = self.layout
        for k, theta in zip(ks, normalized_params):
            layout.check_finite(int(k), theta, source)
        actions = [
            layout.action(int(k), theta) for k, theta in zip(ks, layout.to_env(normalized_params))
        ]
        if self._one_of is not None:
            actions = [one_of_action(self._one_of, action) for action in actions]
        states = self.state
        obs, rewards, dones, infos = self.venv.step(actions)
        if self.reward_scale != 1.0:
            rewards = rewards * self.reward_scale
        self.state = np.asarray(obs)
        self.episode_starts = np.asarray(dones, dtype=bool)
        self.version += 1
        if self.listeners:
            transition = PamdpTransition(
                states, np.asarray(ks), np.asarray(normalized_params), self.state,
                np.asarray(rewards), self.episode_starts, infos,
            )
            for listener in self.listeners:
                listener(transition)
        return self.state, rewards, dones, infos


class PamdpToMdpView(VecEnv):
    """Base class of the two views of a :class:`LivePamdp`.

    Subclasses define the view's spaces and how a view action becomes a PAMDP action. The
    other agent's policy, the *partner*, is a callable from a batch of its own observations
    to a batch of its actions (set :attr:`partner`; :class:`pamdp.HybridPolicy` does).

    Use :func:`make_views` to build both views over the same environments.
    """

    def __init__(
        self,
        live: LivePamdp,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        partner: Partner | None = None,
    ) -> None:
        self.live = live
        self.partner = partner
        super().__init__(live.num_envs, observation_space, action_space)
        self._actions: np.ndarray | None = None

    # What an agent that takes over control must resume from (its ``_last_obs``).
    def current_obs(self) -> np.ndarray:
        """The view observation of the live environments' current state (no reset)."""
        if self.live.state is None:
            self.live.reset()
        return self._observe(self.live.state)

    def _observe(self, state: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def experience(self, step: PamdpTransition) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(obs, actions, next_obs)`` of a PAMDP step as this view's agent would have seen it,
        had it taken the step itself; ``next_obs`` is terminal where an episode ended."""
        raise NotImplementedError

    def _ask_partner(self, obs: np.ndarray) -> np.ndarray:
        if self.partner is None:
            raise RuntimeError(
                f"{type(self).__name__} has no partner policy to fill in the other half of the "
                "action: set view.partner (HybridPolicy does this)."
            )
        return np.asarray(self.partner(obs))

    # --- VecEnv API -----------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        return self._observe(self.live.reset())

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        return self.live.venv.seed(seed)

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        self.live.venv.set_options(options)

    def close(self) -> None:
        self.live.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self.live.venv.get_attr(attr_name, indices)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self.live.venv.set_attr(attr_name, value, indices)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return self.live.venv.env_method(
            method_name, *method_args, indices=indices, **method_kwargs
        )

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return self.live.venv.env_is_wrapped(wrapper_class, indices)

    def get_images(self) -> Sequence[np.ndarray | None]:
        return self.live.venv.get_images()


class DiscreteView(PamdpToMdpView):
    """The discrete agent's MDP: observe the state ``s``, choose ``k ∈ Discrete(K)``.

    On each step the continuous partner is asked, in one batched call, for the parameters of
    the chosen actions; its observations are the parameter view's ``(s, one-hot k)``.
    """

    def __init__(self, live: LivePamdp, parameter_view: ParameterView) -> None:
        super().__init__(live, live.state_space, spaces.Discrete(live.layout.n_actions))
        self._parameter_view = parameter_view

    def _observe(self, state: np.ndarray) -> np.ndarray:
        return state

    def experience(self, step: PamdpTransition) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return step.states, step.ks, step.final_states()

    def step_wait(self) -> VecEnvStepReturn:
        ks = np.asarray(self._actions).reshape(self.num_envs).astype(np.int64)
        partner_obs = self._parameter_view.observe_with(self.live.state, ks)
        params = self._ask_partner(partner_obs)
        return self.live.step(ks, params, source="The continuous partner")


class ParameterView(PamdpToMdpView):
    """The continuous agent's MDP: observe ``(s, one-hot k)`` with ``k`` already chosen by
    the discrete partner, act with all parameters as one flat vector in ``[-1, 1]^P``.

    Only the chosen action's slice of the vector reaches the environment. The next
    observation's ``k`` is the partner's choice in the next state, also for the
    ``terminal_observation`` of an episode that ended, so that bootstrapping from a truncated
    episode uses the value of the state the agent would really act in.

    If :attr:`target_partner` is set (``HybridPolicy(greedy_targets=True)``), each step's
    ``infos`` also hold, under :data:`pamdp.hybrid.targets.TARGET_OBSERVATION`, the next (or
    terminal) observation with *its* choice of ``k``: the observation an agent's targets
    bootstrap from, when it learns through a
    :class:`pamdp.hybrid.targets.TargetObservationReplayBuffer`.

    :param include_action: append the one-hot of ``k`` to the state (the paper's enhanced
        state ``(s, a_d)``). ``False`` reproduces the paper's reference implementation, in which
        the parameter agent never sees which action it parameterises.
    """

    def __init__(self, live: LivePamdp, include_action: bool = True) -> None:
        self.include_action = include_action
        state_space = live.state_space
        n_actions = live.layout.n_actions
        if include_action:
            observation_space = spaces.Box(
                np.concatenate([state_space.low, np.zeros(n_actions)]).astype(np.float32),
                np.concatenate([state_space.high, np.ones(n_actions)]).astype(np.float32),
                dtype=np.float32,
            )
        else:
            observation_space = state_space
        super().__init__(live, observation_space, live.layout.normalized_space())
        self._pending: tuple[int, np.ndarray] | None = None  # (live version, chosen ks)
        #: The discrete policy whose ``k`` the targets' next observations carry (``None``:
        #: the partner's, the ``k`` the view acts on).
        self.target_partner: Partner | None = None

    def observe_with(self, state: np.ndarray, ks: np.ndarray) -> np.ndarray:
        """The view observation of ``state`` with discrete actions ``ks`` already chosen."""
        if not self.include_action:
            return state
        return with_action(state, ks, self.live.layout.n_actions)

    def _choose(self, state: np.ndarray, partner: Partner | None = None) -> np.ndarray:
        """The ``k`` of each state, chosen by ``partner`` (default: :attr:`partner`)."""
        ks = self._ask_partner(state) if partner is None else partner(state)
        return np.asarray(ks).reshape(len(state)).astype(np.int64)

    def _pending_actions(self) -> np.ndarray:
        if self._pending is None or self._pending[0] != self.live.version:
            self._pending = (self.live.version, self._choose(self.live.state))
        return self._pending[1]

    def _observe(self, state: np.ndarray) -> np.ndarray:
        return self.observe_with(state, self._pending_actions())

    def experience(self, step: PamdpTransition) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`PamdpToMdpView.experience`; the next observation's ``k`` is the discrete
        partner's choice in the next (or terminal) state, as in :meth:`step_wait`, or
        :attr:`target_partner`'s if it is set."""
        final = step.final_states()
        return (self.observe_with(step.states, step.ks), step.params,
                self.observe_with(final, self._choose(final, self.target_partner)))

    def step_wait(self) -> VecEnvStepReturn:
        ks = self._pending_actions()
        params = np.asarray(self._actions, np.float64).reshape(self.num_envs, -1)
        state, rewards, dones, infos = self.live.step(ks, params, source="The continuous agent")
        obs = self._observe(state)
        ended = [i for i, done in enumerate(dones) if done and "terminal_observation" in infos[i]]
        if ended:
            terminal_states = np.stack([infos[i]["terminal_observation"] for i in ended])
            terminal_obs = self.observe_with(terminal_states, self._choose(terminal_states))
            for i, o in zip(ended, terminal_obs):
                infos[i]["terminal_observation"] = o
        if self.target_partner is not None:
            final = np.array(state, copy=True)
            if ended:
                final[ended] = terminal_states
            targets = self.observe_with(final, self._choose(final, self.target_partner))
            for info, target in zip(infos, targets):
                info[TARGET_OBSERVATION] = target
        return obs, rewards, dones, infos


def make_views(
    venv: VecEnv, include_action: bool = True, reward_scale: float = 1.0
) -> tuple[DiscreteView, ParameterView]:
    """Build the discrete and the parameter view over the same live PAMDP environments.

    :param venv: a ``VecEnv`` of PAMDP environments (nested or Gymnasium ``OneOf`` action
        spaces).
    :param include_action: whether the parameter view's observation carries the one-hot of the
        chosen discrete action (see :class:`ParameterView`).
    :param reward_scale: factor on the rewards both views return (see :class:`LivePamdp`).
    :return: ``(discrete_view, parameter_view)``; set each one's ``partner`` before stepping.

    Example::

        >>> import gymnasium as gym, numpy as np, pamdp
        >>> from stable_baselines3.common.env_util import make_vec_env
        >>> discrete_view, parameter_view = pamdp.make_views(make_vec_env("Platform-v0", 2))
        >>> discrete_view.partner = lambda obs: np.zeros((len(obs), 3))   # mid-range params
        >>> obs = discrete_view.reset()
        >>> obs, rewards, dones, infos = discrete_view.step(np.array([0, 1]))
    """
    live = LivePamdp(venv, reward_scale)
    parameter_view = ParameterView(live, include_action=include_action)
    return DiscreteView(live, parameter_view), parameter_view
