"""Shared machinery of the bespoke baselines: what the agent sees, the training loop with
periodic evaluation, checkpoints, the replay buffer, Ornstein–Uhlenbeck noise, inverting
gradients and target-network updates.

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

import copy
import dataclasses
import io
import math
import pickle
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar, Protocol, TypeVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from pamdp.base import (
    EnvSpec,
    EvaluationCallback,
    PamdpAgent,
    make_env,
    make_progress_bar,
    positive_int,
)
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


class StackConfig(Protocol):
    """The fields of every baseline configuration that define what the agent sees."""

    scale_state: bool
    domain_features: bool
    reward_scale: float
    max_episode_steps: int | None


# --- environments and observations ----------------------------------------------------------
def resolve_device(device: str | torch.device) -> torch.device:
    """``"auto"`` is CUDA when available, else the CPU."""
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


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


class _SpacesOnlyEnv(gym.Env):
    """Stands in for the environment of an agent loaded for prediction only."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        raise RuntimeError("This agent was loaded without an environment; pass env= to load().")

    def step(self, action: Any) -> Any:
        raise RuntimeError("This agent was loaded without an environment; pass env= to load().")


# --- building blocks ------------------------------------------------------------------------
class ReplayBuffer:
    """A FIFO ring buffer of transitions ``(s, k, a, r, s', terminated)``, sampled uniformly
    with replacement from its current contents.

    ``a`` is the continuous part the agent stores: P-DQN the full parameter vector, PA-DDPG the
    action scores and the parameters.
    """

    def __init__(self, capacity: int, obs_dim: int, action_dim: int) -> None:
        if capacity < 1:
            raise ValueError(f"Replay capacity must be positive, got {capacity}.")
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.discrete = np.zeros(capacity, np.int64)
        self.actions = np.zeros((capacity, action_dim), np.float32)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.position = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray,
        k: int,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        i = self.position
        self.obs[i], self.discrete[i], self.actions[i] = obs, k, action
        self.rewards[i], self.next_obs[i], self.terminated[i] = reward, next_obs, terminated
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``batch_size`` transitions drawn uniformly with replacement."""
        if self.size == 0:
            raise ValueError("Cannot sample from an empty replay buffer.")
        idx = rng.integers(0, self.size, size=batch_size)
        return {
            "obs": self.obs[idx],
            "discrete": self.discrete[idx],
            "actions": self.actions[idx],
            "rewards": self.rewards[idx],
            "next_obs": self.next_obs[idx],
            "terminated": self.terminated[idx],
        }


class OrnsteinUhlenbeckNoise:
    """``X ← X + θ(μ − X) + σ·N(0, I)`` on every :meth:`sample`, starting at ``X = μ``.

    As in the reference, the process is never reset, not even between episodes.
    """

    def __init__(self, dim: int, theta: float, sigma: float, mu: float = 0.0) -> None:
        self.theta, self.sigma, self.mu = theta, sigma, mu
        self.state = np.full(dim, mu, np.float64)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        self.state = (
            self.state
            + self.theta * (self.mu - self.state)
            + self.sigma * rng.standard_normal(self.state.shape)
        )
        return self.state.copy()


def invert_gradients(
    grad: torch.Tensor, values: torch.Tensor, low: float = -1.0, high: float = 1.0
) -> torch.Tensor:
    """Hausknecht & Stone's (2016) inverting-gradients rule for bounded outputs.

    For an ascent direction ``g`` on an output ``x`` bounded by ``[low, high]``, element-wise::

        ĝ = g · (high − x)/(high − low)   if g > 0
        ĝ = g · (x − low)/(high − low)    otherwise

    The step shrinks as ``x`` approaches the bound it is pushed towards, and changes sign once
    ``x`` is beyond it, which pushes ``x`` back inside.

    :param grad: ``∂J/∂x`` (the ascent direction).
    :param values: the outputs ``x`` (without exploration noise).
    :return: the modified gradient (a new tensor).
    """
    width = high - low
    return torch.where(grad > 0, grad * (high - values) / width, grad * (values - low) / width)


def soft_update(
    target: nn.Module | Sequence[torch.Tensor],
    source: nn.Module | Sequence[torch.Tensor],
    tau: float,
) -> None:
    """``θ' ← τ·θ + (1 − τ)·θ'`` for every trainable parameter (frozen ones are identical copies
    and are left as they are).

    :param target: the target network, or its trainable parameters from
        :func:`trainable_pairs` (faster: no module traversal).
    :param source: the online network, or its trainable parameters.
    """
    if isinstance(target, nn.Module) or isinstance(source, nn.Module):
        target, source = trainable_pairs(target, source)  # type: ignore[arg-type]
    target, source = list(target), list(source)
    if target:
        with torch.no_grad():
            torch._foreach_lerp_(target, source, tau)


def trainable_pairs(
    target: nn.Module, source: nn.Module
) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """The target's and the source's parameters that the source trains, in matching order."""
    pairs = [
        (t, s)
        for t, s in zip(target.parameters(), source.parameters(), strict=True)
        if s.requires_grad
    ]
    return [t for t, _ in pairs], [s for _, s in pairs]


def hard_update(target: nn.Module, source: nn.Module) -> None:
    """Make ``target`` an exact copy of ``source``."""
    target.load_state_dict(source.state_dict())


def epsilon_at(episodes_done: int, final: float, episodes: int) -> float:
    """The reference's per-episode ε schedule: 1 in the first episode, then linear to ``final``
    over ``episodes`` completed episodes, ``final`` afterwards."""
    if episodes_done >= episodes:
        return final
    return 1.0 - (1.0 - final) * episodes_done / episodes


def linear(
    n_in: int, n_out: int, init: str, generator: torch.Generator, std: float | None = None
) -> nn.Linear:
    """A linear layer initialised from ``generator`` (the global torch RNG is not touched).

    :param init: ``"kaiming"`` (weights N(0, 2/fan_in), bias 0), ``"normal"`` (weights
        N(0, std²), bias 0) or ``"default"`` (PyTorch's nn.Linear default, U(±1/√fan_in) for
        weights and bias).
    """
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
    with torch.no_grad():
        if init == "kaiming":
            nn.init.kaiming_normal_(layer.weight, nonlinearity="relu", generator=generator)
            layer.bias.zero_()
        elif init == "normal":
            if std is None:
                raise ValueError("init='normal' needs std.")
            layer.weight.normal_(0.0, std, generator=generator)
            layer.bias.zero_()
        elif init == "default":
            bound = 1.0 / math.sqrt(n_in) if n_in > 0 else 0.0
            layer.weight.uniform_(-bound, bound, generator=generator)
            layer.bias.uniform_(-bound, bound, generator=generator)
        else:
            raise ValueError(f"Unknown init {init!r}.")
    return layer


def passthrough_layer(
    n_in: int,
    n_out: int,
    weights: Sequence[Sequence[float]] | None,
    bias: Sequence[float] | None,
) -> nn.Linear:
    """The frozen linear prior ``s ↦ W·s + b`` added to the parameter output (zero if not
    given). It gets no gradient, is never trained and is copied into the target network."""
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()
        if weights is not None:
            w = torch.as_tensor(np.asarray(weights, np.float32))
            if tuple(w.shape) != (n_out, n_in):
                raise ValueError(
                    f"initial_parameter_weights must have shape (P, obs_dim) = ({n_out}, {n_in})"
                    f" in the agent's (scaled) units, got {tuple(w.shape)}."
                )
            layer.weight.copy_(w)
        if bias is not None:
            b = torch.as_tensor(np.asarray(bias, np.float32))
            if tuple(b.shape) != (n_out,):
                raise ValueError(
                    f"initial_parameter_bias must have P = {n_out} entries, got {tuple(b.shape)}."
                )
            layer.bias.copy_(b)
    layer.requires_grad_(False)
    return layer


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
            env = _SpacesOnlyEnv(
                obs_space, spaces.Tuple((spaces.Discrete(layout.n_actions), spaces.Tuple(boxes)))
            )
        try:
            agent = target(env, seed=meta.get("seed"), device=device, verbose=verbose, **config)
        except TypeError as e:
            raise ValueError(f"{path} has an invalid configuration: {e}") from e
        check_same_problem(
            path, layout, agent.layout, obs_space.shape, agent.observation_space.shape
        )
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


# --- the off-policy loop of the deep agents ------------------------------------------------
class OffPolicyAgent(BaselineAgent):
    """The training loop shared by P-DQN, MP-DQN and PA-DDPG (cycraig/MP-DQN's run scripts).

    Per episode: act on ``s_0``; then repeatedly step the environment, choose the next action
    ``act(s')`` (before the update, as in the reference), store ``(s, k, a, r·scale, s', done)``,
    do one update once ``t ≥ max(batch_size, learning_starts)``, and shift ``s ← s'``. ε is
    updated after each episode (:func:`epsilon_at`). Exploration: ε-greedy on the discrete
    choice; with OU noise on (the default) the parameters are kept and the chosen action's slice
    of a never-reset OU process is added; with it off, ε-random actions get uniform parameters.
    """

    #: Attributes (networks, optimisers) whose ``state_dict`` a checkpoint holds.
    persisted: ClassVar[tuple[str, ...]] = ()

    def _state_tensors(self) -> dict[str, Any]:
        return {name: getattr(self, name).state_dict() for name in self.persisted}

    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        for name in self.persisted:
            getattr(self, name).load_state_dict(state[name])

    def _build_off_policy(self, stored_dim: int) -> None:
        c = self.config
        self.replay = ReplayBuffer(c.replay_capacity, self.pipeline.dim, stored_dim)
        self.noise = OrnsteinUhlenbeckNoise(self.layout.dim, c.ou_theta, c.ou_sigma, c.ou_mu)
        self.num_updates = 0
        self._live: tuple[np.ndarray, int, np.ndarray, np.ndarray] | None = None

    @property
    def epsilon(self) -> float:
        """The current ε of the discrete exploration."""
        return epsilon_at(
            self.num_episodes, self.config.epsilon_final, self.config.epsilon_episodes
        )

    @abstractmethod
    def _act(self, obs: np.ndarray, explore: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """For one agent observation: ``(k, stored continuous vector, flat parameters)``."""

    @abstractmethod
    def _update(self) -> None:
        """One gradient update from a replay minibatch."""

    def _explore_parameters(self, k: int, params: np.ndarray) -> np.ndarray:
        """Add the chosen action's slice of the OU process (every call advances it)."""
        params = params.copy()
        if self.config.ou_noise:
            noise = self.noise.sample(self.rng)
            s = self.layout.slices[k]
            params[s] += noise[s]
        return params

    def _train(self, should_stop: Callable[[], bool]) -> None:
        c = self.config
        learning_starts = max(c.batch_size, c.learning_starts)
        while not should_stop():
            if self._live is None:
                obs, _ = self._reset_env()
                self._live = (obs, *self._act(obs, explore=True))
            obs, k, stored, params = self._live
            next_obs, reward, terminated, truncated, _ = self._env_step(k, params)
            next_k, next_stored, next_params = self._act(next_obs, explore=True)
            self.replay.add(obs, k, stored, reward * c.reward_scale, next_obs, terminated)
            if self.num_timesteps >= learning_starts:
                self._update()
                self.num_updates += 1
            if terminated or truncated:
                self._live = None
            else:
                self._live = (next_obs, next_k, next_stored, next_params)

    def _extra_meta(self) -> dict[str, Any]:
        return {"num_updates": self.num_updates, "ou_state": self.noise.state.tolist()}

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        self.num_updates = int(meta.get("num_updates", 0))
        if "ou_state" in meta:
            self.noise.state = np.asarray(meta["ou_state"], np.float64)

    def _to_tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array, dtype=torch.float32, device=self.device)

    def _batch(self) -> dict[str, torch.Tensor]:
        batch = self.replay.sample(self.config.batch_size, self.rng)
        out = {k: self._to_tensor(v) for k, v in batch.items() if k != "discrete"}
        out["discrete"] = torch.as_tensor(batch["discrete"], device=self.device)
        return out


def clone_module(module: nn.Module) -> nn.Module:
    """A target network: an exact, independent copy of ``module``."""
    target = copy.deepcopy(module)
    target.requires_grad_(False)
    return target
