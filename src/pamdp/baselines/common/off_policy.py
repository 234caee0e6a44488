"""The off-policy training loop shared by P-DQN, MP-DQN, PA-DDPG and Hybrid SAC, and the
ε-greedy and Ornstein-Uhlenbeck exploration of the first three."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch

from pamdp.baselines.common.base import BaselineAgent
from pamdp.baselines.common.buffers import ReplayBuffer
from pamdp.baselines.common.noise import OrnsteinUhlenbeckNoise, epsilon_at, epsilon_decayed
from pamdp.baselines.common.preprocessing import StackConfig


@dataclass(frozen=True)
class OffPolicyConfig(StackConfig):
    """The fields of every off-policy baseline's configuration (defaults: the reference's
    Platform settings)."""

    gamma: float = 0.9
    batch_size: int = 128
    replay_capacity: int = 10_000
    #: updates start once the step counter reaches max(batch_size, learning_starts)
    learning_starts: int = 500
    #: ``gradient_steps`` updates after every ``train_freq`` steps (the reference: 1 and 1;
    #: DI-engine's collect-then-train loop: its ``n_sample`` and ``update_per_collect``)
    train_freq: int = 1
    gradient_steps: int = 1


@dataclass(frozen=True)
class NoisyExplorationConfig(OffPolicyConfig):
    """ε-greedy choice of ``k`` decaying per episode, and OU noise on the chosen parameters."""

    epsilon_final: float = 0.01
    epsilon_episodes: int = 1000
    #: ``None``: ε falls linearly per episode over ``epsilon_episodes`` (the reference); a
    #: number: ε = final + (1 − final)·exp(−t / epsilon_decay_steps) after t steps (DI-engine's
    #: ``exp`` decay)
    epsilon_decay_steps: int | None = None
    ou_noise: bool = True
    ou_theta: float = 0.15
    ou_sigma: float = 1e-4
    ou_mu: float = 0.0


class OffPolicyAgent(BaselineAgent):
    """The training loop shared by P-DQN, MP-DQN, PA-DDPG (cycraig/MP-DQN's run scripts) and
    Hybrid SAC.

    Per episode: act on ``s_0``; then repeatedly step the environment, choose the next action
    ``act(s')`` (before the update, as in the reference), store ``(s, k, a, r·scale, s', done)``,
    do one update once ``t ≥ max(batch_size, learning_starts)``, and shift ``s ← s'``. How an
    agent explores is its ``_act``: a sample of Hybrid SAC's stochastic policy, or the ε and OU
    exploration of :class:`NoisyExplorationAgent`.
    """

    #: Attributes (networks, optimisers) whose ``state_dict`` a checkpoint holds.
    persisted: ClassVar[tuple[str, ...]] = ()

    def _state_tensors(self) -> dict[str, Any]:
        return {name: getattr(self, name).state_dict() for name in self.persisted}

    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        for name in self.persisted:
            getattr(self, name).load_state_dict(state[name])

    def _build_off_policy(self, stored_dim: int) -> None:
        """The replay buffer (``stored_dim`` continuous values per transition) and the loop's
        state."""
        for name in ("train_freq", "gradient_steps"):
            if getattr(self.config, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self.config, name)}.")
        self.replay = ReplayBuffer(self.config.replay_capacity, self.pipeline.dim, stored_dim)
        self.num_updates = 0
        self._live: tuple[np.ndarray, int, np.ndarray, np.ndarray] | None = None

    @abstractmethod
    def _act(self, obs: np.ndarray, explore: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """For one agent observation: ``(k, stored continuous vector, flat parameters)``."""

    @abstractmethod
    def _update(self) -> None:
        """One gradient update from a replay minibatch."""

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
            if self.num_timesteps >= learning_starts and self.num_timesteps % c.train_freq == 0:
                for _ in range(c.gradient_steps):
                    self._update()
                    self.num_updates += 1
            if terminated or truncated:
                self._live = None
            else:
                self._live = (next_obs, next_k, next_stored, next_params)

    def _extra_meta(self) -> dict[str, Any]:
        return {"num_updates": self.num_updates}

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        self.num_updates = int(meta.get("num_updates", 0))

    def _to_tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array, dtype=torch.float32, device=self.device)

    def _batch(self) -> dict[str, torch.Tensor]:
        batch = self.replay.sample(self.config.batch_size, self.rng)
        out = {k: self._to_tensor(v) for k, v in batch.items() if k != "discrete"}
        out["discrete"] = torch.as_tensor(batch["discrete"], device=self.device)
        return out


class NoisyExplorationAgent(OffPolicyAgent):
    """:class:`OffPolicyAgent` with the exploration of P-DQN, MP-DQN and PA-DDPG: ε-greedy on
    the discrete choice, ε updated after each episode (:func:`epsilon_at`); with OU noise on
    (the default) the parameters are kept and the chosen action's slice of a never-reset OU
    process is added; with it off, ε-random actions get uniform parameters."""

    def _build_off_policy(self, stored_dim: int) -> None:
        super()._build_off_policy(stored_dim)
        c = self.config
        if c.epsilon_decay_steps is not None and c.epsilon_decay_steps < 1:
            raise ValueError(f"epsilon_decay_steps must be >= 1 or None, got "
                             f"{c.epsilon_decay_steps}.")
        self.noise = OrnsteinUhlenbeckNoise(self.layout.dim, c.ou_theta, c.ou_sigma, c.ou_mu)

    @property
    def epsilon(self) -> float:
        """The current ε of the discrete exploration."""
        c = self.config
        if c.epsilon_decay_steps is not None:
            return epsilon_decayed(self.num_timesteps, c.epsilon_final, c.epsilon_decay_steps)
        return epsilon_at(self.num_episodes, c.epsilon_final, c.epsilon_episodes)

    def _explore_parameters(self, k: int, params: np.ndarray) -> np.ndarray:
        """Add the chosen action's slice of the OU process (every call advances it)."""
        params = params.copy()
        if self.config.ou_noise:
            noise = self.noise.sample(self.rng)
            s = self.layout.slices[k]
            params[s] += noise[s]
        return params

    def _extra_meta(self) -> dict[str, Any]:
        return {**super()._extra_meta(), "ou_state": self.noise.state.tolist()}

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        super()._load_extra_meta(meta)
        if "ou_state" in meta:
            self.noise.state = np.asarray(meta["ou_state"], np.float64)
