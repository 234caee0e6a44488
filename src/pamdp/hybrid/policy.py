"""``HybridPolicy``: a discrete and a continuous Stable-Baselines3 agent that solve a PAMDP
together, each learning in its own view of the environment."""

from __future__ import annotations

import importlib
import io
import math
import os
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import stable_baselines3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import HumanOutputFormat, Logger, make_output_format
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFrequencyUnit
from stable_baselines3.common.utils import get_latest_run_id
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from pamdp.base import (
    EnvSpec,
    EvaluationCallback,
    PamdpAgent,
    make_env,
    make_progress_bar,
)
from pamdp.checks import positive_int
from pamdp.evaluation import Evaluation, PeriodicEvaluation
from pamdp.hybrid.algorithms import (
    AlgorithmSpec,
    Role,
    algorithm_name,
    is_on_policy,
    resolve_algorithm,
)
from pamdp.hybrid.normalization import (
    Normalization,
    ViewNormalize,
    ViewStatistics,
    normalization_from_meta,
    normalize_observation,
)
from pamdp.hybrid.targets import TargetObservationReplayBuffer
from pamdp.hybrid.views import (
    DiscreteView,
    PamdpTransition,
    ParameterView,
    make_views,
    with_action,
)
from pamdp.presets import action_noise
from pamdp.save_util import (
    LAYOUT_SCHEMA,
    CheckpointFormat,
    check_same_problem,
    import_class,
    layout_from_meta,
    layout_to_meta,
    load_from_zip_file,
    save_to_zip_file,
)
from pamdp.spaces import PamdpAction, ParameterLayout, check_pamdp_action_space

#: PAMDP steps per (discrete, continuous) turn when not given: about this many, rounded up to
#: whole rollouts. The continuous agent gets two thirds of the budget: learning parameters for
#: every action the discrete agent tries is the slower half of the problem.
DEFAULT_TURN_STEPS = (1000, 2000)
_ROLES: tuple[Role, Role] = ("discrete", "continuous")
#: Which partner explores while the other agent learns (see :class:`HybridPolicy`).
PartnerExploration = Literal["discrete", "both", "none"]
_PARTNER_EXPLORATION = ("discrete", "both", "none")
#: What ``hybrid.json`` of a checkpoint holds (:func:`pamdp.save_util.check_meta`).
_META_SCHEMA = {
    "format": int,
    "include_action": bool,
    "partner_exploration": str,
    "partner_epsilon": (float, str),
    "turn_steps": [int],
    "layout": LAYOUT_SCHEMA,
    "observation_shape": [int],
    "discrete": {"name": str, "class": str},
    "continuous": {"name": str, "class": str},
}
#: A checkpoint: ``hybrid.json`` and each agent's own SB3 archive.
CHECKPOINT = CheckpointFormat(
    "HybridPolicy", "hybrid.json", tuple(f"{role}.zip" for role in _ROLES), 2, _META_SCHEMA,
    renamed={"cycle_steps": "turn_steps"},  # before pamdp 0.2
)


class HybridPolicy(PamdpAgent):
    """Solve a PAMDP with two ordinary Stable-Baselines3 agents.

    A parameterised action ``(k, θ)`` is split into two decisions: a *discrete* agent
    (DQN, PPO, A2C, QR-DQN, …) chooses ``k`` from the state, and a *continuous* agent (SAC,
    TD3, DDPG, PPO, A2C, TQC, …) chooses the parameters from the state and ``k``. Each agent
    learns in its own view of the same live environments (:func:`pamdp.make_views`), where the
    other agent's current policy fills in the missing half of the action, and :meth:`learn`
    alternates between them in cycles. By Proposition 1 of the decomposition
    (:class:`pamdp.PamdpToMdp`), the optimal policies of the decomposed problem are optimal for
    the PAMDP.

    :param env: the PAMDP: a registered id, a Gymnasium environment or a function returning
        one. Its action space must be ``Tuple(Discrete(K), Tuple(Box_0..Box_{K-1}))`` (or an
        equivalent Gymnasium ``OneOf``, adapted by :class:`pamdp.OneOfParameters`) and its
        observations a flat ``Box``.
    :param discrete: the discrete agent: an SB3 class, a name (``"dqn"``, ``"ppo"``, ``"a2c"``,
        ``"qrdqn"``) or ``(class or name, kwargs)``. SB3's defaults apply to what is not given.
    :param continuous: the continuous agent, likewise (``"sac"``, ``"td3"``, ``"ddpg"``,
        ``"ppo"``, ``"a2c"``, ``"tqc"``, ``"crossq"``).
    :param n_envs: number of environment copies stepped in parallel.
    :param vec_env_cls: ``DummyVecEnv`` (default) or ``SubprocVecEnv``.
    :param turn_steps: PAMDP steps each agent takes per turn: one number for both or
        ``(discrete, continuous)``; their ratio is the split of the budget. Turns are rounded
        up to whole rollouts (``n_steps · n_envs`` on-policy, ``train_freq · n_envs``
        off-policy), so that no turn overshoots. Default: about (1000, 2000).
    :param include_action: whether the continuous agent observes the one-hot of ``k``.
    :param partner_exploration: which partner explores (acts with
        ``predict(deterministic=False)``) while the other agent learns:

        - ``"discrete"`` (default): the continuous agent trains on the ``k`` the discrete agent
          would choose while learning (ε-greedy for DQN, sampled for PPO/A2C), so it learns
          parameters for every action the discrete agent still tries; the discrete agent
          judges each ``k`` by the continuous agent's greedy parameters.
        - ``"both"``: both partners explore (the protocol of the paper's reference code, whose
          partners act with SB3's default ``predict(obs)``).
        - ``"none"``: both partners act greedily. The pair can lock itself in: the continuous
          agent only trains on the action the discrete agent prefers, and the discrete agent
          judges every other action by parameters nobody trained. Measured on a safe-action
          bandit (``tests/test_coordination.py``), greedy partners with equal turns lock in;
          the default turns, which give the continuous agent the larger share, mostly undo it.
    :param partner_epsilon: probability that the discrete partner picks ``k`` uniformly at
        random while the continuous agent learns, on top of its own exploration: a floor that
        keeps every action's parameters in training when the discrete agent's own exploration
        has decayed. A number, or ``"lin_<p>"`` for a linear decay from ``p`` to 0 over the
        continuous agent's share of the :meth:`learn` call (rl-zoo3's notation): random
        choices also enter the continuous agent's bootstrapped values (it learns the value of
        the exploring pair), so it pays to let them fade.
    :param reward_scale: factor on the rewards both agents learn from. Evaluations, the
        ``Monitor`` logs and SB3's ``ep_rew_mean`` stay in the environment's units. The
        published Goal agents learn from ``reward / 50`` (a goal pays 50), which keeps the
        values of order 1 that SB3's default learning rates and entropy settings assume.
    :param normalize: normalise what each agent learns from, as SB3's ``VecNormalize`` does for
        one agent, with running statistics per view (:mod:`pamdp.hybrid.normalization`):
        ``True`` (observations and rewards), ``"obs"``, ``"reward"``, ``False`` (default), or a
        mapping of ``norm_obs``, ``norm_reward``, ``clip_obs``, ``clip_reward`` and ``epsilon``
        (SB3's defaults: ``True``, ``True``, 10, 10, 1e-8). Each view's statistics are updated
        only while its agent learns; partner queries, :meth:`predict` and evaluations use them
        without updating them. Only the state is normalised, not the parameter view's one-hot
        of ``k``. Rewards are divided by the standard deviation of the view's discounted return
        (with that agent's ``gamma``), after ``reward_scale``, which then matters only through
        ``clip_reward`` and ``epsilon``. The statistics are saved in the checkpoint.
    :param share_experience: whether each off-policy agent (DQN, SAC, TD3, …) also stores the
        PAMDP steps of its partner's turns in its replay buffer, as its own view would have
        shown them, so that it learns from every step of the run rather than from its share.
        Its number of updates is unchanged. The parameter view's next ``k`` is drawn from the
        discrete partner, as in the agent's own steps; the discrete agent's stored steps carry
        the parameters the continuous agent explored with.
    :param greedy_targets: whether the continuous agent's targets bootstrap from the discrete
        partner's greedy ``k`` in the next state instead of the ``k`` it explored with
        (:mod:`pamdp.hybrid.targets`): its critic then learns the value of the greedy pair it
        is evaluated as, while the discrete agent's exploration and ``partner_epsilon`` only
        spread its training data. Needs an off-policy continuous agent (SAC, TD3, DDPG, TQC,
        CrossQ) with SB3's replay buffer, and ``include_action``.
    :param seed: seed of the agents and the environments; the same seed gives the same run.
    :param device: torch device of both agents.
    :param tensorboard_log: directory for TensorBoard logs, one run per agent, named
        ``discrete_<ALGO>`` and ``continuous_<ALGO>``.
    :param monitor_dir: directory for SB3 ``Monitor`` CSVs of the PAMDP training episodes.
    :param verbose: SB3 verbosity of both agents.
    :param cycle_steps: deprecated name of ``turn_steps``.

    Example::

        >>> import gymnasium as gym, pamdp
        >>> agent = pamdp.HybridPolicy("Platform-v0", discrete="dqn", continuous="sac", seed=0)
        >>> agent.learn(total_timesteps=2_000)                                  # doctest: +SKIP
        >>> obs, _ = gym.make("Platform-v0").reset(seed=0)
        >>> k, params = agent.predict(obs)[0]       # -> (k, (p_0, p_1, p_2))

    Reference: Masson, Ranchod & Konidaris (2016), "Reinforcement Learning with Parameterized
    Actions", AAAI (the PAMDP formulation and the Platform and Goal domains).
    """

    def __init__(
        self,
        env: EnvSpec,
        discrete: AlgorithmSpec = "dqn",
        continuous: AlgorithmSpec = "sac",
        *,
        n_envs: int = 1,
        vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv] | None = None,
        turn_steps: int | tuple[int, int] | None = None,
        include_action: bool = True,
        partner_exploration: PartnerExploration = "discrete",
        partner_epsilon: float | str = 0.0,
        reward_scale: float = 1.0,
        normalize: bool | str | Mapping[str, Any] | None = False,
        share_experience: bool = False,
        greedy_targets: bool = False,
        seed: int | None = None,
        device: str = "auto",
        tensorboard_log: str | None = None,
        monitor_dir: str | None = None,
        verbose: int = 0,
        cycle_steps: int | tuple[int, int] | None = None,
    ) -> None:
        turn_steps = _renamed_turn_steps(turn_steps, cycle_steps)
        classes = {
            "discrete": resolve_algorithm(discrete, "discrete"),
            "continuous": resolve_algorithm(continuous, "continuous"),
        }
        self.include_action = include_action
        self.partner_exploration = _check_partner_exploration(partner_exploration)
        self.partner_epsilon = partner_epsilon
        self._partner_epsilon = _epsilon_schedule(partner_epsilon)
        self.reward_scale = _check_reward_scale(reward_scale)
        self.normalize = Normalization.parse(normalize)
        if not isinstance(share_experience, bool):
            raise TypeError(f"share_experience must be True or False, got {share_experience!r}.")
        self.share_experience = share_experience
        self.greedy_targets = _check_greedy_targets(greedy_targets, include_action)
        if greedy_targets:
            classes["continuous"] = _with_target_buffer(*classes["continuous"])
        self.seed = seed
        self.verbose = verbose
        self.tensorboard_log = tensorboard_log
        self._connect_envs(_make_venv(env, n_envs, vec_env_cls, seed, monitor_dir))
        n_features = int(np.prod(self.observation_space.shape))
        self.statistics = {role: ViewStatistics.new(n_features) for role in _ROLES}
        self.models: dict[Role, BaseAlgorithm] = {}
        self.algorithm_kwargs: dict[Role, dict[str, Any]] = {}
        for role in _ROLES:
            cls, kwargs = classes[role]
            self.algorithm_kwargs[role] = kwargs
            self.models[role] = _build_model(cls, kwargs, self._learning_env(role), role, seed,
                                             device)
        self.turn_steps = self._turn_lengths(turn_steps)
        #: ``(timesteps, Evaluation)`` of the periodic evaluations of the last ``learn`` call.
        self.eval_history: list[tuple[int, Evaluation]] = []
        self._connect_models()

    @property
    def cycle_steps(self) -> dict[Role, int]:
        """Deprecated name of :attr:`turn_steps`."""
        warnings.warn("HybridPolicy.cycle_steps is now turn_steps.", DeprecationWarning,
                      stacklevel=2)
        return self.turn_steps

    # --- construction helpers -------------------------------------------------------------
    def _connect_envs(self, venv: VecEnv) -> None:
        self.layout: ParameterLayout = check_pamdp_action_space(venv.action_space)
        self.observation_space = venv.observation_space
        self.action_space = venv.action_space
        discrete_view, parameter_view = make_views(
            venv, include_action=self.include_action, reward_scale=self.reward_scale
        )
        self.views: dict[Role, DiscreteView | ParameterView] = {
            "discrete": discrete_view,
            "continuous": parameter_view,
        }
        self.live = discrete_view.live
        self.n_envs = venv.num_envs

    def _learning_env(self, role: Role) -> VecEnv:
        """What ``role``'s agent learns in: its view, through a :class:`ViewNormalize` if
        :attr:`normalize` is set."""
        if self.normalize is None:
            return self.views[role]
        return ViewNormalize(self.views[role], self.normalize, self.statistics[role])

    def _observation_for(self, role: Role, obs: np.ndarray) -> np.ndarray:
        """``obs`` as ``role``'s agent sees it: normalised by its view's statistics (which this
        never updates) if observations are normalised."""
        if self.normalize is None or not self.normalize.norm_obs:
            return obs
        return normalize_observation(obs, self.statistics[role].obs, self.normalize)

    def _parameter_observation(self, batch: np.ndarray, ks: np.ndarray) -> np.ndarray:
        """What the continuous agent sees of states ``batch`` once ``ks`` are chosen: each state
        with its choice appended (if ``include_action``), as :meth:`_observation_for` gives it."""
        seen = with_action(batch, ks, self.layout.n_actions) if self.include_action else batch
        return self._observation_for("continuous", seen)

    def _connect_models(self) -> None:
        discrete, continuous = self.models["discrete"], self.models["continuous"]
        greedy_discrete = self.partner_exploration == "none"
        greedy_continuous = self.partner_exploration != "both"
        n_actions, schedule = self.layout.n_actions, self._partner_epsilon
        rng = np.random.default_rng(self.seed)

        def choose_k(obs: np.ndarray) -> np.ndarray:
            seen = self._observation_for("discrete", obs)
            ks = np.asarray(discrete.predict(seen, deterministic=greedy_discrete)[0])
            epsilon = schedule(continuous._current_progress_remaining)
            if epsilon > 0:
                ks = ks.reshape(len(obs)).astype(np.int64)
                random = rng.random(len(ks)) < epsilon
                ks = np.where(random, rng.integers(n_actions, size=len(ks)), ks)
            return ks

        self.views["discrete"].partner = lambda obs: continuous.predict(
            self._observation_for("continuous", obs), deterministic=greedy_continuous
        )[0]
        self.views["continuous"].partner = choose_k
        if self.greedy_targets:
            self.views["continuous"].target_partner = lambda obs: discrete.predict(
                self._observation_for("discrete", obs), deterministic=True
            )[0]
        self._turn: Role | None = None
        if self.share_experience:
            if not any(_replay_buffer(m) is not None for m in self.models.values()):
                raise ValueError(
                    "share_experience=True needs an off-policy agent with a replay buffer "
                    f"(DQN, SAC, TD3, ...); {type(discrete).__name__} and "
                    f"{type(continuous).__name__} have none."
                )
            self.live.listeners.append(self._share)
        for role in _ROLES:
            model = self.models[role]
            name = f"{role}_{type(model).__name__}"
            model.set_logger(_make_logger(self.verbose, self.tensorboard_log, name))
            normalizer = model.get_vec_normalize_env()
            if normalizer is not None:
                normalizer.gamma = model.gamma  # the view's return is discounted as its agent's

    def _share(self, step: PamdpTransition) -> None:
        """Store a step of one agent's turn in the other's replay buffer (``share_experience``).
        Like SB3 under ``VecNormalize``, the buffer keeps the view's unnormalised values."""
        if self._turn is None:  # a view stepped outside learn(): nobody's turn
            return
        for role, model in self.models.items():
            buffer = _replay_buffer(model)
            if role == self._turn or buffer is None:
                continue
            obs, actions, next_obs = self.views[role].experience(step)
            buffer.add(obs, next_obs, actions, step.rewards, step.dones, step.infos)

    def _turn_lengths(self, turn_steps: int | tuple[int, int] | None) -> dict[Role, int]:
        wanted = DEFAULT_TURN_STEPS
        if turn_steps is not None:
            sequence = isinstance(turn_steps, Sequence | np.ndarray) and not isinstance(
                turn_steps, str
            )
            pair = list(turn_steps) if sequence else [turn_steps, turn_steps]
            try:
                if len(pair) != 2:
                    raise ValueError
                wanted = tuple(positive_int("turn_steps", steps) for steps in pair)
            except ValueError:
                raise ValueError(
                    "turn_steps must be a positive integer or a pair (discrete, continuous) of "
                    f"positive integers, got {turn_steps!r}."
                ) from None
        turns = {}
        for role, steps in zip(_ROLES, wanted):
            rollout = self._rollout_size(role)
            turns[role] = int(math.ceil(steps / rollout) * rollout)
        return turns

    def _rollout_size(self, role: Role) -> int:
        """The PAMDP steps one ``collect_rollouts`` call of ``role``'s model takes."""
        model = self.models[role]
        if is_on_policy(type(model)):
            return model.n_steps * self.n_envs
        train_freq = model.train_freq
        if train_freq.unit == TrainFrequencyUnit.STEP:
            return train_freq.frequency * self.n_envs
        return self.n_envs  # episode-based training: turns end at the first episode boundary

    # --- training -------------------------------------------------------------------------
    @property
    def num_timesteps(self) -> int:
        """PAMDP steps taken in training so far, by both agents together."""
        return sum(model.num_timesteps for model in self.models.values())

    def learn(
        self,
        total_timesteps: int,
        *,
        eval_env: EnvSpec | None = None,
        eval_freq: int = 10_000,
        n_eval_episodes: int = 10,
        eval_log_path: str | None = None,
        callback: EvaluationCallback | None = None,
        progress_bar: bool = False,
    ) -> HybridPolicy:
        """Train both agents for ``total_timesteps`` PAMDP steps, alternating turns.

        The discrete agent goes first (an untrained DQN would otherwise act greedily as the
        partner). Every turn resumes from the live environments' current state: nothing is
        reset by a hand-over, only at episode ends. Schedules (DQN's ε, learning rates, PPO's
        clip range) progress over each agent's share of the whole call, not per turn.

        :param total_timesteps: PAMDP steps of this call, both agents together.
        :param eval_env: an environment for periodic evaluation (deterministic policy), or
            ``None`` for none.
        :param eval_freq: evaluate every this many PAMDP steps (and at the start and the end).
        :param n_eval_episodes: episodes per evaluation.
        :param eval_log_path: directory for ``eval.csv`` and ``best_model.zip`` (the best
            evaluation so far); ``None`` keeps results in :attr:`eval_history` only.
        :param callback: called as ``callback(policy, timesteps, evaluation)`` after every
            evaluation (e.g. to write a checkpoint); returning ``False`` stops training.
        :param progress_bar: show one progress bar over the whole call (needs tqdm).
        :return: ``self``.
        """
        total_timesteps = positive_int("total_timesteps", total_timesteps)
        start = self.num_timesteps
        end = start + total_timesteps
        per_cycle = sum(self.turn_steps.values())
        for role, model in self.models.items():
            share = total_timesteps * self.turn_steps[role] / per_cycle
            _use_whole_run_progress(model, model.num_timesteps + share)
        evaluator = None
        if eval_env is not None:
            evaluator = PeriodicEvaluation(
                self,
                make_env(eval_env),
                eval_freq,
                n_eval_episodes,
                eval_log_path,
                callback,
                record=self._log_evaluation,
            )
        bar = make_progress_bar(total_timesteps) if progress_bar else None
        callbacks = {role: _TurnCallback(self, evaluator, bar) for role in _ROLES}
        try:
            if evaluator is not None:
                evaluator.maybe_evaluate(force=True)
            while self.num_timesteps < end and not (evaluator and evaluator.stopped):
                for role in _ROLES:
                    remaining = end - self.num_timesteps
                    if remaining <= 0 or (evaluator and evaluator.stopped):
                        break
                    self._hand_over(role)
                    self._turn = role
                    self.models[role].learn(
                        min(self.turn_steps[role], remaining),
                        callback=callbacks[role],
                        reset_num_timesteps=False,
                        tb_log_name=f"{role}_{type(self.models[role]).__name__}",
                    )
            if evaluator is not None and not evaluator.stopped:
                evaluator.maybe_evaluate(force=True)
        finally:
            self._turn = None
            if bar is not None:
                bar.close()
        return self

    def _log_evaluation(self, timesteps: int, result: Evaluation) -> None:
        for model in self.models.values():
            model.logger.record("eval/mean_reward", result.mean_return)
            model.logger.record("eval/success_rate", result.success_rate)
            model.logger.record("eval/pamdp_timesteps", timesteps)

    def _hand_over(self, role: Role) -> None:
        """Make ``role``'s model resume from the live environments' current state."""
        model, view = self.models[role], self.views[role]
        obs = view.current_obs()
        model._last_obs = self._observation_for(role, obs.copy())
        model._last_original_obs = obs.copy()
        model._last_episode_starts = self.live.episode_starts.copy()
        normalizer = model.get_vec_normalize_env()
        if normalizer is not None:
            normalizer.hand_over()

    # --- acting ---------------------------------------------------------------------------
    def predict(
        self, observation: np.ndarray, deterministic: bool = True
    ) -> tuple[PamdpAction | list[PamdpAction], None]:
        """The PAMDP action(s) for one observation or a batch.

        :param observation: a state ``(obs_dim,)`` or a batch ``(n, obs_dim)``.
        :param deterministic: act greedily (no exploration) with both agents.
        :return: ``((k, (p_0, ..., p_{K-1})), None)`` for one observation, or a list of such
            actions for a batch (the ``None`` mirrors SB3's recurrent state).
        :raises ValueError: for an observation of the wrong shape, an empty batch, a NaN or
            infinite observation, or non-finite parameters from the continuous agent.
        """
        batch, single = self._observation_batch(observation)
        discrete_obs = self._observation_for("discrete", batch)
        discrete = self.models["discrete"].predict(discrete_obs, deterministic=deterministic)
        ks = np.asarray(discrete[0])
        ks = ks.reshape(len(batch)).astype(np.int64)
        parameter_obs = self._parameter_observation(batch, ks)
        normalized = self.models["continuous"].predict(parameter_obs, deterministic=deterministic)
        env_params = self.layout.to_env(np.asarray(normalized[0]).reshape(len(batch), -1))
        for k, p in zip(ks, env_params):
            self.layout.check_finite(k, p, "the continuous agent")
        actions = [self.layout.action(k, p) for k, p in zip(ks, env_params)]
        return (actions[0] if single else actions), None

    # --- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Save both agents and the pairing to one zip file (written atomically)."""
        meta = {
            "sb3_version": stable_baselines3.__version__,
            "include_action": self.include_action,
            "partner_exploration": self.partner_exploration,
            "partner_epsilon": self.partner_epsilon,
            "reward_scale": self.reward_scale,
            "share_experience": self.share_experience,
            "greedy_targets": self.greedy_targets,
            "normalization": None if self.normalize is None else {
                "settings": self.normalize.to_meta(),
                **{role: self.statistics[role].to_meta() for role in _ROLES},
            },
            "turn_steps": [self.turn_steps[r] for r in _ROLES],
            "layout": layout_to_meta(self.layout),
            "observation_shape": list(self.observation_space.shape),
        }
        blobs = {}
        for role in _ROLES:
            cls = type(self.models[role])
            meta[role] = {"name": algorithm_name(cls), "class": f"{cls.__module__}:{cls.__name__}"}
            buffer = io.BytesIO()
            self.models[role].save(buffer, exclude=["_update_current_progress_remaining"])
            blobs[f"{role}.zip"] = buffer.getvalue()
        save_to_zip_file(path, CHECKPOINT, meta, blobs)

    @classmethod
    def load(
        cls,
        path: str | Path,
        env: EnvSpec | None = None,
        *,
        n_envs: int = 1,
        vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv] | None = None,
        seed: int | None = None,
        device: str = "auto",
        tensorboard_log: str | None = None,
        monitor_dir: str | None = None,
        verbose: int = 0,
    ) -> HybridPolicy:
        """Load a policy saved by :meth:`save`.

        :param path: the checkpoint.
        :param env: the PAMDP to continue training in; ``None`` loads for :meth:`predict` only.
        :param monitor_dir: where to append the ``Monitor`` CSVs of further training episodes.
        :raises ValueError: if the file is not a pamdp checkpoint, is corrupted, or was trained
            on an environment whose spaces differ from ``env``'s.
        """
        meta, blobs = load_from_zip_file(path, CHECKPOINT)
        source = f"{path} (hybrid.json)"
        self = cls.__new__(cls)
        self.eval_history = []
        self.include_action = meta["include_action"]
        try:
            self.partner_exploration = _check_partner_exploration(meta["partner_exploration"])
            self.partner_epsilon = meta["partner_epsilon"]
            self._partner_epsilon = _epsilon_schedule(self.partner_epsilon)
            self.reward_scale = _check_reward_scale(meta.get("reward_scale", 1.0))
            self.share_experience = meta.get("share_experience", False)
            if not isinstance(self.share_experience, bool):
                raise ValueError(f"share_experience must be true or false, got "
                                 f"{self.share_experience!r}.")
            self.greedy_targets = meta.get("greedy_targets", False)
            if not isinstance(self.greedy_targets, bool):
                raise ValueError(f"greedy_targets must be true or false, got "
                                 f"{self.greedy_targets!r}.")
            self.normalize, self.statistics = normalization_from_meta(
                meta.get("normalization"), int(np.prod(meta["observation_shape"]))
            )
            if len(meta["turn_steps"]) != 2 or min(meta["turn_steps"]) < 1:
                raise ValueError(f"turn_steps must be two positive integers, got "
                                 f"{meta['turn_steps']}.")
        except ValueError as e:
            raise ValueError(f"{source} is not valid pamdp checkpoint metadata: {e}") from e
        self.seed, self.verbose, self.tensorboard_log = seed, verbose, tensorboard_log
        saved_layout = layout_from_meta(meta["layout"], source)
        classes = {
            role: import_class(meta[role]["class"], path, BaseAlgorithm, "an SB3 algorithm class")
            for role in _ROLES
        }
        if env is not None:
            self._connect_envs(
                _make_venv(env, n_envs, vec_env_cls, seed, monitor_dir, append=True)
            )
            check_same_problem(
                path,
                saved_layout,
                self.layout,
                meta["observation_shape"],
                self.observation_space.shape,
            )
        else:
            self.layout = saved_layout
            self.views = {}
            self.n_envs = n_envs
        self.models = {}
        self.algorithm_kwargs = {role: {} for role in _ROLES}
        for role in _ROLES:
            algo_cls = classes[role]
            try:
                self.models[role] = algo_cls.load(
                    io.BytesIO(blobs[f"{role}.zip"]),
                    env=self._learning_env(role) if self.views else None,
                    device=device,
                )
            except Exception as e:  # a damaged archive fails in many ways inside SB3
                raise ValueError(
                    f"Cannot load the {role} agent ({algo_cls.__name__}) from {path}: "
                    f"{type(e).__name__}: {e}"
                ) from e
        _check_roles(path, meta, saved_layout, self.models)
        if env is not None:
            self.turn_steps = self._turn_lengths(tuple(meta["turn_steps"]))
            self._connect_models()
        else:
            self.turn_steps = dict(zip(_ROLES, meta["turn_steps"]))
            self.observation_space = self.models["discrete"].observation_space
        return self

    def close(self) -> None:
        """Close the training environments."""
        if self.views:
            self.views["discrete"].close()

    @property
    def discrete_model(self) -> BaseAlgorithm:
        """The SB3 model that chooses the discrete action."""
        return self.models["discrete"]

    @property
    def continuous_model(self) -> BaseAlgorithm:
        """The SB3 model that chooses the parameters."""
        return self.models["continuous"]

    def __repr__(self) -> str:
        names = ", ".join(f"{r}={type(m).__name__}" for r, m in self.models.items())
        return f"HybridPolicy({names}, {self.layout.describe()})"


# --- training machinery ---------------------------------------------------------------------
class _TurnCallback(BaseCallback):
    """One per agent for a whole :meth:`HybridPolicy.learn` call (never re-wrapped)."""

    def __init__(
        self, hybrid: HybridPolicy, evaluator: PeriodicEvaluation | None, bar: Any
    ) -> None:
        super().__init__()
        self.hybrid, self.evaluator, self.bar = hybrid, evaluator, bar

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        if self.evaluator is not None:
            self.evaluator.maybe_evaluate()
            return not self.evaluator.stopped
        return True


def _replay_buffer(model: BaseAlgorithm) -> Any:
    """``model``'s replay buffer, or ``None`` for an on-policy algorithm."""
    return getattr(model, "replay_buffer", None)


def _renamed_turn_steps(turn_steps: Any, cycle_steps: Any) -> Any:
    if cycle_steps is None:
        return turn_steps
    if turn_steps is not None:
        raise TypeError("Give turn_steps only; cycle_steps is its deprecated name.")
    warnings.warn("HybridPolicy(cycle_steps=...) is now turn_steps=...", DeprecationWarning,
                  stacklevel=3)
    return cycle_steps


def _check_partner_exploration(value: Any) -> PartnerExploration:
    if value not in _PARTNER_EXPLORATION:
        raise ValueError(
            f"partner_exploration must be one of {list(_PARTNER_EXPLORATION)}, got {value!r}."
        )
    return value


def _check_greedy_targets(value: Any, include_action: bool) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"greedy_targets must be True or False, got {value!r}.")
    if value and not include_action:
        raise ValueError(
            "greedy_targets=True needs include_action=True: without the one-hot of k in its "
            "observation the continuous agent's targets do not depend on the next k."
        )
    return value


def _with_target_buffer(
    cls: type[BaseAlgorithm], kwargs: dict[str, Any]
) -> tuple[type[BaseAlgorithm], dict[str, Any]]:
    """The continuous agent's class and kwargs, with the replay buffer of ``greedy_targets``."""
    if not issubclass(cls, OffPolicyAlgorithm):
        raise ValueError(
            f"greedy_targets=True needs an off-policy continuous agent with a replay buffer "
            f"(SAC, TD3, DDPG, TQC, CrossQ); {cls.__name__} has none."
        )
    given = kwargs.get("replay_buffer_class")
    if given is not None and not issubclass(given, TargetObservationReplayBuffer):
        raise ValueError(
            "greedy_targets=True stores its targets with TargetObservationReplayBuffer; the "
            f"continuous agent was given replay_buffer_class={given.__name__}."
        )
    return cls, {**kwargs, "replay_buffer_class": TargetObservationReplayBuffer}


def _check_reward_scale(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
        math.isfinite(value) and value > 0
    ):
        raise ValueError(f"reward_scale must be a positive finite number, got {value!r}.")
    return float(value)


def _epsilon_schedule(value: Any) -> Callable[[float], float]:
    """``partner_epsilon`` as a function of the progress remaining (1 at the start, 0 at the
    end): a constant, or ``"lin_<p>"`` decaying linearly from ``p`` to 0."""
    start, linear = value, False
    if isinstance(value, str) and value.startswith("lin_"):
        linear = True
        try:
            start = float(value[4:])
        except ValueError:
            start = None
    if isinstance(start, bool) or not isinstance(start, int | float) or not 0 <= start <= 1:
        raise ValueError(
            "partner_epsilon must be a probability in [0, 1] or 'lin_<probability>' (a linear "
            f"decay to 0), got {value!r}."
        )
    start = float(start)
    if linear:
        return lambda progress_remaining: start * max(0.0, progress_remaining)
    return lambda progress_remaining: start


#: The attribute of an on-policy agent that holds its ``ent_coef`` schedule.
ENT_COEF_SCHEDULE = "ent_coef_schedule"


def _use_whole_run_progress(model: BaseAlgorithm, total: float) -> None:
    """Make ``model``'s schedules run over ``total`` of its own steps instead of per ``learn``
    call (SB3 measures progress per call, so alternating turns would, e.g., use up DQN's ε
    decay in the first turn). An on-policy agent's ``ent_coef`` schedule (SB3 takes only a
    number there) follows the same progress: SB3 updates it just before each ``train()``."""
    schedule = getattr(model, ENT_COEF_SCHEDULE, None)

    def update(num_timesteps: int, total_timesteps: int) -> None:
        model._current_progress_remaining = max(0.0, 1.0 - float(num_timesteps) / total)
        if schedule is not None:
            model.ent_coef = float(schedule(model._current_progress_remaining))

    model._update_current_progress_remaining = update  # type: ignore[method-assign]
    update(model.num_timesteps, 0)


def _build_model(
    cls: type[BaseAlgorithm],
    kwargs: dict[str, Any],
    view: VecEnv,
    role: Role,
    seed: int | None,
    device: str,
) -> BaseAlgorithm:
    kwargs = dict(kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    schedule = kwargs.get("ent_coef")
    if callable(schedule):
        if not issubclass(cls, OnPolicyAlgorithm):
            raise ValueError(
                f"The {role} agent {cls.__name__} got a schedule for ent_coef ({schedule!r}); "
                "only on-policy agents (PPO, A2C) take one. Off-policy agents take a number, or "
                "'auto' / 'auto_<start>' for SAC's learned coefficient."
            )
        kwargs["ent_coef"] = float(schedule(1.0))
    noise = kwargs.get("action_noise")
    if isinstance(noise, str):
        continuous = isinstance(view.action_space, gym.spaces.Box)
        if not (issubclass(cls, OffPolicyAlgorithm) and continuous):
            raise ValueError(
                f"The {role} agent {cls.__name__} got action_noise={noise!r}; only off-policy "
                "agents with a continuous action space (SAC, TD3, DDPG, TQC) take action noise."
            )
        kwargs["action_noise"] = action_noise(noise, view.action_space.shape)
    try:
        model = cls(policy, view, seed=seed, device=device, **kwargs)
    except AssertionError as e:  # SB3 checks its arguments with assert
        if "only supports" in str(e) or "action space" in str(e).lower():
            raise TypeError(
                f"{cls.__name__} cannot be the {role} agent: its view has the action space "
                f"{view.action_space!r} ({e})"
            ) from e
        raise ValueError(f"Invalid arguments for the {role} agent {cls.__name__}: {e}") from e
    except TypeError as e:
        raise TypeError(f"Invalid arguments for the {role} agent {cls.__name__}: {e}") from e
    if callable(schedule):
        setattr(model, ENT_COEF_SCHEDULE, schedule)  # saved and loaded with the model
    return model


def _make_logger(verbose: int, tensorboard_log: str | None, name: str) -> Logger:
    """One logger per agent for its whole life: stdout if verbose, TensorBoard run ``name_N``.

    (SB3's ``configure_logger`` would make a new one per ``learn`` call, i.e. per turn, and
    create a temporary folder even when nothing is logged.)
    """
    formats = [HumanOutputFormat(sys.stdout)] if verbose else []
    folder = None
    if tensorboard_log is not None:
        run_id = get_latest_run_id(tensorboard_log, name) + 1
        folder = os.path.join(tensorboard_log, f"{name}_{run_id}")
        formats.append(make_output_format("tensorboard", folder))
    return Logger(folder, formats)


def _make_venv(
    env: EnvSpec,
    n_envs: int,
    vec_env_cls: type[VecEnv] | None,
    seed: int | None,
    monitor_dir: str | None,
    append: bool = False,
) -> VecEnv:
    if n_envs < 1:
        raise ValueError(f"n_envs must be at least 1, got {n_envs}.")
    if isinstance(env, gym.Env):
        check_pamdp_action_space(make_env(env).action_space)
        if n_envs == 1:
            instance = env
            factory: str | Callable[[], gym.Env] = lambda: instance  # noqa: E731
        elif env.spec is not None:
            spec = env.spec
            factory = lambda: gym.make(spec)  # noqa: E731
        else:
            raise TypeError(
                "With n_envs > 1, give the environment as an id or a factory function, not an "
                "instance without a spec."
            )
    else:
        factory = env

    def make(rank: int) -> Callable[[], gym.Env]:
        def build() -> gym.Env:
            # In a subprocess worker, importing pamdp registers its environments there too.
            importlib.import_module("pamdp")
            env = make_env(factory)  # a OneOf action space gets its adapter here
            path = None if monitor_dir is None else str(Path(monitor_dir) / str(rank))
            if path is not None:
                Path(monitor_dir).mkdir(parents=True, exist_ok=True)
            before = _monitor_time(Path(f"{path}.{Monitor.EXT}")) if append and path else 0.0
            monitor = Monitor(env, filename=path, override_existing=not append)
            monitor.t_start -= before  # an appended log's time column carries on
            return monitor

        return build

    venv = (vec_env_cls or DummyVecEnv)([make(rank) for rank in range(n_envs)])
    venv.seed(seed)
    return venv


def _monitor_time(path: Path) -> float:
    """The time column ``t`` of the last episode in a ``Monitor`` CSV (0 if none)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return 0.0
    for line in reversed(lines[2:]):  # after the JSON header line and the column names
        try:
            return float(line.split(",")[2])
        except (IndexError, ValueError):
            continue
    return 0.0


# --- checkpoints ----------------------------------------------------------------------------
def _check_roles(
    path: str | Path,
    meta: dict[str, Any],
    layout: ParameterLayout,
    models: dict[Role, BaseAlgorithm],
) -> None:
    """Each loaded model acts and observes as its role's view needs (e.g. not swapped)."""
    obs_dim = int(np.prod(meta["observation_shape"]))
    extra = layout.n_actions if meta["include_action"] else 0
    expected = {
        "discrete": (gym.spaces.Discrete(layout.n_actions), (obs_dim,)),
        "continuous": (
            gym.spaces.Box(-1.0, 1.0, (layout.dim,), np.float32),
            (obs_dim + extra,),
        ),
    }
    for role, (action_space, obs_shape) in expected.items():
        model = models[role]
        acts = model.action_space
        same_action = (
            type(acts) is type(action_space)
            and getattr(acts, "n", None) == getattr(action_space, "n", None)
            and acts.shape == action_space.shape
        )
        if not same_action or tuple(model.observation_space.shape) != obs_shape:
            raise ValueError(
                f"{path}: the {role} agent ({type(model).__name__}) acts in {acts} on "
                f"observations of shape {model.observation_space.shape}, but the {role} agent "
                f"of this checkpoint's problem acts in {action_space} on observations of shape "
                f"{obs_shape} (are the roles swapped?)."
            )

