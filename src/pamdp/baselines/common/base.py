"""``BaselineAgent``: what every bespoke baseline shares: the wrapper stack applied inside
the agent (:mod:`~pamdp.baselines.common.preprocessing`), stepping the environment, the
training loop with periodic evaluation, and checkpoints."""

from __future__ import annotations

import dataclasses
import io
import math
import pickle
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
from gymnasium import spaces

from pamdp.base import (
    EnvSpec,
    EvaluationCallback,
    PamdpAgent,
    make_env,
    make_progress_bar,
)
from pamdp.baselines.common.layers import resolve_device
from pamdp.baselines.common.preprocessing import (
    ObservationPipeline,
    SpacesOnlyEnv,
    goal_features,
)
from pamdp.checks import positive_int
from pamdp.evaluation import Evaluation, PeriodicEvaluation
from pamdp.save_util import (
    LAYOUT_SCHEMA,
    CheckpointFormat,
    check_same_problem,
    existing_zip_path,
    import_class,
    layout_from_meta,
    layout_to_meta,
    load_from_zip_file,
    save_to_zip_file,
)
from pamdp.spaces import PamdpAction, ParameterLayout, check_pamdp_action_space

#: What ``baseline.json`` of a checkpoint holds (:func:`pamdp.save_util.check_meta`).
_META_SCHEMA = {
    "format": int,
    "class": str,
    "config": dict,
    "layout": LAYOUT_SCHEMA,
    "observation_space": {"low": [float], "high": [float]},
    "num_timesteps": int,
    "num_episodes": int,
    "seed": (int, type(None)),
    "rng_state": dict,
}
#: A checkpoint: ``baseline.json`` and the torch state of the networks and optimisers.
CHECKPOINT = CheckpointFormat("baseline", "baseline.json", ("state.pt",), 1, _META_SCHEMA)
AgentT = TypeVar("AgentT", bound="BaselineAgent")


# --- configuration --------------------------------------------------------------------------
def as_tuples(value: Any) -> Any:
    """Nested sequences (lists from JSON or YAML, OmegaConf ``ListConfig``) as nested tuples."""
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        return tuple(as_tuples(v) for v in value)
    return value


def normalise_config(config: Any) -> None:
    """Turn every sequence field of a frozen dataclass config into a tuple, in place."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if isinstance(value, Sequence) and not isinstance(value, str | bytes):
            object.__setattr__(config, f.name, as_tuples(value))


# --- the base class -------------------------------------------------------------------------
class BaselineAgent(PamdpAgent, ABC):
    """Base class of the bespoke PAMDP baselines (P-DQN, MP-DQN, PA-DDPG, Q-PAMDP).

    Subclasses set :attr:`algorithm_name` and :attr:`config_class`, build their model in
    :meth:`_build` and train in :meth:`_train`. The API mirrors :class:`pamdp.HybridPolicy`:
    :meth:`learn`, :meth:`predict` (nested PAMDP actions), :meth:`evaluate`, :meth:`save`,
    :meth:`load`, :attr:`num_timesteps`.

    :param env: the plain PAMDP environment (id, instance or factory); its action space must be
        ``Tuple(Discrete(K), Tuple(Box_0..Box_{K-1}))`` and its observations a flat ``Box``.
    :param seed: seed of everything random in the agent (network initialisation, exploration,
        replay sampling) and of the training environment's first reset. Equal seeds give equal
        runs; ``None`` draws fresh entropy.
    :param device: torch device (``"auto"``: CUDA if available).
    :param verbose: 1 prints a progress line every ``log_interval`` training episodes.
    :param log_interval: episodes between progress lines.
    :param config: a configuration dataclass of :attr:`config_class`; keyword
        ``hyperparameters`` override its fields.
    :raises TypeError: for a non-PAMDP action space, a non-``Box`` observation space or an
        unknown hyperparameter.
    """

    algorithm_name: ClassVar[str] = ""
    config_class: ClassVar[type]
    #: how the agent's parameters reach the environment: ``True`` for ``[-1, 1]`` units.
    scaled_parameters: bool = True

    def __init__(
        self,
        env: EnvSpec,
        *,
        seed: int | None = None,
        device: str | torch.device = "auto",
        verbose: int = 0,
        log_interval: int = 100,
        config: Any | None = None,
        **hyperparameters: Any,
    ) -> None:
        self.config = self._make_config(config, hyperparameters)
        self.env = make_env(env)
        self.layout: ParameterLayout = check_pamdp_action_space(self.env.action_space)
        self.observation_space = self.env.observation_space
        if not (
            isinstance(self.observation_space, spaces.Box)
            and len(self.observation_space.shape) == 1
        ):
            raise TypeError(
                f"{type(self).__name__} needs flat Box observations, got {self.observation_space}."
            )
        features = goal_features(self.env) if self.config.domain_features else None
        self.pipeline = ObservationPipeline(
            self.observation_space, features, self.config.scale_state
        )
        self.seed = seed
        self.device = resolve_device(device)
        self.verbose = verbose
        self.log_interval = log_interval
        self.rng = np.random.default_rng(seed)
        self.torch_generator = torch.Generator().manual_seed(int(self.rng.integers(2**62)))
        self.num_timesteps = 0
        self.num_episodes = 0
        #: unscaled return, length and success (NaN if not reported) of every training episode
        self.episode_returns: list[float] = []
        self.episode_lengths: list[int] = []
        self.episode_successes: list[float] = []
        self.eval_history: list[tuple[int, Evaluation]] = []
        self._episode_return = 0.0
        self._episode_length = 0
        self._reset_seed = seed
        self._stop_requested = False
        self._tick_hook: Callable[[], None] | None = None
        self._build()

    @classmethod
    def _make_config(cls, config: Any | None, hyperparameters: dict[str, Any]) -> Any:
        if config is not None and not isinstance(config, cls.config_class):
            raise TypeError(
                f"config must be a {cls.config_class.__name__}, got {type(config).__name__}."
            )
        base = config if config is not None else cls.config_class()
        valid = {f.name for f in dataclasses.fields(cls.config_class)}
        unknown = sorted(set(hyperparameters) - valid)
        if unknown:
            raise TypeError(
                f"Unknown hyperparameter(s) {unknown} for {cls.__name__}; valid: {sorted(valid)}."
            )
        merged = dataclasses.replace(base, **hyperparameters)
        normalise_config(merged)
        return merged

    # --- what subclasses provide ----------------------------------------------------------
    @abstractmethod
    def _build(self) -> None:
        """Create the model (networks, optimisers, weights) from :attr:`config`."""

    @abstractmethod
    def _train(self, should_stop: Callable[[], bool]) -> None:
        """Train until ``should_stop()`` is true; call it at every point where training may
        stop (it also runs due evaluations)."""

    @abstractmethod
    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """Discrete actions ``(n,)`` and flat parameters ``(n, P)`` for agent observations
        ``(n, d)``, in the agent's parameter units."""

    @abstractmethod
    def _state_tensors(self) -> dict[str, Any]:
        """Everything to checkpoint that is not in :attr:`config` (tensors, state dicts)."""

    @abstractmethod
    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`_state_tensors`."""

    def _extra_meta(self) -> dict[str, Any]:
        """JSON-serialisable training state (counters, schedules)."""
        return {}

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        """Inverse of :meth:`_extra_meta`."""

    # --- what the agent sees --------------------------------------------------------------
    @property
    def agent_observation_space(self) -> spaces.Box:
        """The observation space of the agent's networks (after features and scaling)."""
        return self.pipeline.space

    def preprocess(self, observation: Any) -> np.ndarray:
        """The agent's view (features, then scaling) of raw environment observation(s).

        :raises ValueError: if the result is not finite.
        """
        obs = self.pipeline(observation)
        if not np.all(np.isfinite(obs)):
            raise ValueError(
                f"{type(self).__name__}: the observation {np.asarray(observation).tolist()} gives "
                f"non-finite agent inputs {obs.tolist()}."
            )
        return obs

    def describe_inputs(self) -> str:
        """A one-line description of the wrapper stack applied inside the agent."""
        c = self.config
        params = "[-1, 1] -> env bounds" if self.scaled_parameters else "env units"
        return (
            f"{self.pipeline.describe()}; parameters {params} ({self.layout.describe()}); "
            f"reward x {c.reward_scale:g}; episode cap {c.max_episode_steps}"
        )

    def _to_env_params(self, flat: np.ndarray) -> np.ndarray:
        if self.scaled_parameters:
            return self.layout.to_env(flat)
        return np.clip(np.asarray(flat, np.float64), self.layout.low, self.layout.high)

    def _check_finite(self, name: str, value: np.ndarray | torch.Tensor) -> None:
        array = value.detach().cpu().numpy() if isinstance(value, torch.Tensor) else value
        if not np.all(np.isfinite(array)):
            raise ValueError(
                f"{type(self).__name__}'s {name} became non-finite (NaN or inf) after "
                f"{self.num_timesteps} steps; lower the learning rates or check the inputs."
            )

    # --- environment interaction ----------------------------------------------------------
    def _reset_env(self) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=self._reset_seed)
        self._reset_seed = None
        self._episode_return, self._episode_length = 0.0, 0
        return self.preprocess(obs), info

    def _env_step(
        self, k: int, flat_params: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the training environment with ``(k, parameters in agent units)``.

        Counts the step, applies the episode cap (as a truncation) and records the episode
        when it ends. Returns the *agent's* next observation and the *unscaled* reward.
        """
        env_params = self._to_env_params(flat_params)
        self.layout.check_finite(k, env_params, type(self).__name__)
        obs, reward, terminated, truncated, info = self.env.step(self.layout.action(k, env_params))
        self.num_timesteps += 1
        self._episode_return += float(reward)
        self._episode_length += 1
        cap = self.config.max_episode_steps
        if cap is not None and self._episode_length >= cap:
            truncated = True
        if terminated or truncated:
            self._record_episode(info)
        return self.preprocess(obs), float(reward), bool(terminated), bool(truncated), info

    def _record_episode(self, info: dict[str, Any]) -> None:
        self.num_episodes += 1
        self.episode_returns.append(self._episode_return)
        self.episode_lengths.append(self._episode_length)
        success = float(bool(info["is_success"])) if "is_success" in info else math.nan
        self.episode_successes.append(success)
        if self.verbose and self.num_episodes % self.log_interval == 0:
            recent = self.episode_returns[-self.log_interval :]
            print(
                f"{type(self).__name__} episode {self.num_episodes} step {self.num_timesteps}: "
                f"mean return {np.mean(self.episode_returns):.4f}, "
                f"last {len(recent)} {np.mean(recent):.4f}"
            )

    # --- training -------------------------------------------------------------------------
    def learn(
        self: AgentT,
        total_timesteps: int | None = None,
        *,
        total_episodes: int | None = None,
        eval_env: EnvSpec | None = None,
        eval_freq: int = 10_000,
        n_eval_episodes: int = 10,
        eval_log_path: str | Path | None = None,
        callback: EvaluationCallback | None = None,
        progress_bar: bool = False,
    ) -> AgentT:
        """Train for ``total_timesteps`` PAMDP steps and/or ``total_episodes`` episodes.

        Training stops when either budget of this call is used up. The deep agents check after
        every step (an unfinished episode is continued by the next call); Q-PAMDP checks only
        after each Sarsa episode or each whole eNAC update, so it can overshoot by up to one
        update (``rollouts`` episodes), as in the reference.

        :param total_timesteps: PAMDP steps (agent decisions) of this call.
        :param total_episodes: training episodes of this call (the reference's budget unit:
            20000 episodes on Platform and Goal).
        :param eval_env: environment for periodic greedy evaluation (ε = 0, no noise), or
            ``None``.
        :param eval_freq: evaluate every this many PAMDP steps (and at the start and the end).
        :param n_eval_episodes: episodes per evaluation.
        :param eval_log_path: directory for ``eval.csv`` and ``best_model.zip``.
        :param callback: called as ``callback(agent, timesteps, evaluation)`` after every
            evaluation; returning ``False`` stops training.
        :param progress_bar: a tqdm progress bar over the step budget (or the episode budget).
        :return: ``self``.
        """
        if total_timesteps is None and total_episodes is None:
            raise ValueError("Give total_timesteps and/or total_episodes.")
        if total_timesteps is not None:
            total_timesteps = positive_int("total_timesteps", total_timesteps)
        if total_episodes is not None:
            total_episodes = positive_int("total_episodes", total_episodes)
        end_t = None if total_timesteps is None else self.num_timesteps + total_timesteps
        end_e = None if total_episodes is None else self.num_episodes + total_episodes
        evaluator = None
        if eval_env is not None:
            evaluator = PeriodicEvaluation(
                self, make_env(eval_env), eval_freq, n_eval_episodes, eval_log_path, callback
            )
        bar = None
        if progress_bar:
            by_steps = total_timesteps is not None
            bar = make_progress_bar(
                total_timesteps if by_steps else total_episodes, "step" if by_steps else "episode"
            )
        start_t, start_e = self.num_timesteps, self.num_episodes

        def should_stop() -> bool:
            if bar is not None:
                done = (
                    self.num_timesteps - start_t
                    if end_t is not None
                    else (self.num_episodes - start_e)
                )
                bar.update(done - bar.n)
            if evaluator is not None:
                evaluator.maybe_evaluate()
                if evaluator.stopped:
                    return True
            return (end_t is not None and self.num_timesteps >= end_t) or (
                end_e is not None and self.num_episodes >= end_e
            )

        try:
            if evaluator is not None:
                evaluator.maybe_evaluate(force=True)
            if not (evaluator is not None and evaluator.stopped):
                self._train(should_stop)
            if evaluator is not None and not evaluator.stopped:
                evaluator.maybe_evaluate(force=True)
        finally:
            if bar is not None:
                bar.close()
        return self

    # --- acting ---------------------------------------------------------------------------
    def predict(
        self, observation: np.ndarray, deterministic: bool = True
    ) -> tuple[PamdpAction | list[PamdpAction], None]:
        """The PAMDP action(s) for raw environment observation(s).

        :param observation: a state ``(obs_dim,)`` or a batch ``(n, obs_dim)`` as the
            environment emits it (the agent applies its own features and scaling).
        :param deterministic: greedy action and noise-free parameters (the evaluation
            protocol); otherwise the training exploration.
        :return: ``((k, (p_0, ..., p_{K-1})), None)`` for one observation, or a list of actions
            for a batch; parameters are in the environment's units and bounds.
        :raises ValueError: for an observation of the wrong shape, an empty batch, a NaN or
            infinite observation, or if the networks produce non-finite values.
        """
        batch, single = self._observation_batch(observation)
        agent_obs = self.preprocess(batch)
        ks, params = self._predict_normalised(agent_obs, deterministic)
        env_params = self._to_env_params(np.asarray(params).reshape(len(agent_obs), -1))
        actions = [self.layout.action(int(k), p) for k, p in zip(ks, env_params)]
        for (k, _), p in zip(actions, env_params):
            self.layout.check_finite(k, p, type(self).__name__)
        return (actions[0] if single else actions), None


    # --- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Save the agent to one zip file (written atomically): the configuration, the
        spaces, the counters, the random state and the networks/weights with their optimiser
        states. The replay buffer is not saved."""
        obs_space = self.observation_space
        meta = {
            "algorithm": self.algorithm_name,
            "class": f"{type(self).__module__}:{type(self).__qualname__}",
            "config": dataclasses.asdict(self.config),
            "layout": layout_to_meta(self.layout),
            "observation_space": {
                "low": np.asarray(obs_space.low, np.float64).tolist(),
                "high": np.asarray(obs_space.high, np.float64).tolist(),
            },
            "num_timesteps": self.num_timesteps,
            "num_episodes": self.num_episodes,
            "seed": self.seed,
            "rng_state": self.rng.bit_generator.state,
            "extra": self._extra_meta(),
        }
        buffer = io.BytesIO()
        torch.save(self._state_tensors(), buffer)
        save_to_zip_file(path, CHECKPOINT, meta, {"state.pt": buffer.getvalue()})

    @classmethod
    def load(
        cls: type[AgentT],
        path: str | Path,
        env: EnvSpec | None = None,
        *,
        device: str | torch.device = "auto",
        verbose: int = 0,
    ) -> AgentT:
        """Load an agent saved by :meth:`save`.

        Called on :class:`BaselineAgent` itself, the class recorded in the checkpoint is used.

        :param env: the environment to continue training in; ``None`` loads for
            :meth:`predict` and :meth:`evaluate` only.
        :raises ValueError: if the file is missing, corrupted, not a baseline checkpoint, of
            another algorithm, or for an environment whose spaces differ from ``env``'s.
        """
        path = existing_zip_path(path)
        meta, blobs = load_from_zip_file(path, CHECKPOINT)
        target = cls
        recorded = import_class(meta["class"], path, BaselineAgent, "a baseline agent")
        if cls is BaselineAgent or cls.__abstractmethods__ or issubclass(recorded, cls):
            target = recorded
        else:
            raise ValueError(
                f"{path} holds a {recorded.__name__} checkpoint, not a {cls.__name__} one."
            )
        source = f"{path} ({CHECKPOINT.meta_name})"
        layout = layout_from_meta(meta["layout"], source)
        obs_meta = meta["observation_space"]
        try:
            obs_space = spaces.Box(
                np.asarray(obs_meta["low"], np.float32), np.asarray(obs_meta["high"], np.float32)
            )
        except ValueError as e:
            raise ValueError(f"{source} is not valid pamdp checkpoint metadata: {e}") from e
        config = meta["config"]
        if env is None:
            boxes = [
                spaces.Box(layout.low[s].astype(np.float32), layout.high[s].astype(np.float32))
                for s in layout.slices
            ]
            env = SpacesOnlyEnv(
                obs_space, spaces.Tuple((spaces.Discrete(layout.n_actions), spaces.Tuple(boxes)))
            )
        else:  # before building the agent, whose configuration may not fit another problem
            env = make_env(env)
            check_same_problem(
                path,
                layout,
                check_pamdp_action_space(env.action_space),
                obs_space.shape,
                env.observation_space.shape,
            )
        try:
            agent = target(env, seed=meta.get("seed"), device=device, verbose=verbose, **config)
        except TypeError as e:
            raise ValueError(f"{path} has an invalid configuration: {e}") from e
        try:
            state = torch.load(
                io.BytesIO(blobs["state.pt"]), map_location=agent.device, weights_only=True
            )
            agent._load_state_tensors(state)
            agent.num_timesteps = int(meta["num_timesteps"])
            agent.num_episodes = int(meta["num_episodes"])
            agent.rng.bit_generator.state = meta["rng_state"]
            agent._load_extra_meta(meta.get("extra", {}))
        except (
            RuntimeError,
            KeyError,
            TypeError,
            ValueError,
            EOFError,
            pickle.UnpicklingError,
        ) as e:
            raise ValueError(
                f"{path} is corrupted or incompatible with {target.__name__}: {e}"
            ) from e
        agent._reset_seed = None
        return agent

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.layout.describe()}, {self.describe_inputs()})"
