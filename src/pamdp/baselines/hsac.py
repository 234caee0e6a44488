"""Hybrid SAC: soft actor-critic with a softmax head over the discrete action and a squashed
Gaussian head for the parameters of every action.

O. Delalleau, M. Peter, E. Alonso and A. Logut (2019), "Discrete and Continuous Action
Representation for Practical Reinforcement Learning in Video Games", arXiv:1912.11077.

The actor has a shared trunk and three heads: logits over ``k`` (``π(k|s)``), and the mean and
log standard deviation of a Gaussian over all ``P`` parameters, squashed by ``tanh`` into the
agent's ``[-1, 1]`` units. The critic scores every ``k`` at once given the state and *all*
parameters, ``Q(s, θ) ∈ R^K``; there are two critics and their target copies, as in SAC.

With ``log π(θ_k|s)`` the log-density of action ``k``'s slice of the parameters (0 for an action
without parameters), the update per environment step once ``t ≥ max(batch_size,
learning_starts)``, on a replay minibatch:

1. ``y = r + γ(1 − d)·Σ_k π(k|s')·[min_i Q'_i(s', θ')_k − α_d log π(k|s') − α_c log π(θ'_k|s')]``
   with ``θ' ~ π(·|s')`` (one reparameterised sample);
2. one Adam step on ``Σ_i mean (Q_i(s, θ)_{k} − y)²`` at the stored ``(k, θ)``;
3. one Adam step on the policy loss, the expectation over ``k`` taken exactly with the softmax
   probabilities and over ``θ`` with one reparameterised sample:
   ``mean_s Σ_k π(k|s)·[α_d log π(k|s) + α_c log π(θ_k|s) − min_i Q_i(s, θ)_k]``;
4. each temperature toward its own target entropy: the discrete entropy
   ``H_d = −Σ_k π(k|s) log π(k|s)`` toward ``target_entropy_discrete`` and the parameters'
   entropy ``H_c = −Σ_k π(k|s) log π(θ_k|s)`` toward ``target_entropy_continuous``, by one Adam
   step on ``log α·(H − target)`` each;
5. soft target updates of both critics with ``tau``.

The first ``learning_starts`` steps act uniformly at random. The defaults and the published
blocks (:mod:`pamdp.baselines.hyperparams`) are the settings of nisheeth-golakiya/hybrid-sac, a
public single-file reimplementation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from pamdp.baselines.common.layers import clone_module, linear, soft_update, trainable_pairs
from pamdp.baselines.common.off_policy import OffPolicyAgent, OffPolicyConfig
from pamdp.baselines.pdqn import action_masks


@dataclass(frozen=True)
class HybridSACConfig(OffPolicyConfig):
    """Hyperparameters of Hybrid SAC.

    The defaults are nisheeth-golakiya/hybrid-sac's Platform settings; see
    :func:`pamdp.baselines.published_hyperparameters` for the per-domain settings.
    """

    # --- learning (and gamma, batch_size, replay_capacity: OffPolicyConfig)
    #: uniformly random actions, and no updates, before this many steps (at least batch_size)
    learning_starts: int = 1000
    lr_q: float = 1e-3
    lr_policy: float = 1e-4
    lr_temperature: float = 1e-4
    #: soft update rate of the target critics, every step
    tau: float = 0.1
    # --- entropy: a temperature per head, each learned toward its own target entropy
    initial_temperature_discrete: float = 1.0
    initial_temperature_continuous: float = 1.0
    #: target of ``H_d`` in nats (at most ``log K``)
    target_entropy_discrete: float = 0.25
    #: target of ``H_c``, the probability-weighted entropy of the chosen action's parameters
    target_entropy_continuous: float = -0.25
    # --- networks (ReLU, Kaiming-normal hidden layers; actor and critics alike)
    hidden_layers: tuple[int, ...] = (128,)
    #: the log standard deviation is squashed into [log_std_min, log_std_max]
    log_std_min: float = -3.0
    log_std_max: float = 0.0


def mlp(n_in: int, n_out: int, hidden: tuple[int, ...], generator: torch.Generator) -> nn.Module:
    """ReLU hidden layers (Kaiming-normal) and a linear output (PyTorch's default init)."""
    layers: list[nn.Module] = []
    width = n_in
    for h in hidden:
        layers += [linear(width, h, "kaiming", generator), nn.ReLU()]
        width = h
    layers.append(linear(width, n_out, "default", generator))
    return nn.Sequential(*layers)


class HybridActor(nn.Module):
    """A shared trunk and three heads: ``(logits (B, K), mean (B, P), log_std (B, P))``, the
    log standard deviation squashed into ``[log_std_min, log_std_max]``."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        param_dim: int,
        hidden: tuple[int, ...],
        log_std_bounds: tuple[float, float],
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim
        for h in hidden:
            layers += [linear(width, h, "kaiming", generator), nn.ReLU()]
            width = h
        self.trunk = nn.Sequential(*layers)
        self.logits = linear(width, n_actions, "default", generator)
        self.mean = linear(width, param_dim, "default", generator)
        self.log_std = linear(width, param_dim, "default", generator)
        self.log_std_min, self.log_std_max = log_std_bounds

    def forward(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        x = self.trunk(state)
        unit = (torch.tanh(self.log_std(x)) + 1.0) / 2.0
        log_std = self.log_std_min + (self.log_std_max - self.log_std_min) * unit
        return self.logits(x), self.mean(x), log_std


class TwinCritic(nn.Module):
    """Two Q-networks ``Q_i(s, θ) ∈ R^K`` on the concatenation ``[s; θ]`` of the state and all
    parameters; :meth:`forward` returns both ``(B, K)`` tensors."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        param_dim: int,
        hidden: tuple[int, ...],
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.q_networks = nn.ModuleList(
            [mlp(obs_dim + param_dim, n_actions, hidden, generator) for _ in range(2)]
        )

    def forward(
        self, state: torch.Tensor, params: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        x = torch.cat([state, params], dim=1)
        q1, q2 = (q(x) for q in self.q_networks)
        return q1, q2


class Temperatures(nn.Module):
    """The two learned temperatures, ``α_d`` (discrete head) and ``α_c`` (parameter head), as
    log values."""

    def __init__(self, discrete: float, continuous: float) -> None:
        super().__init__()
        if discrete <= 0 or continuous <= 0:
            raise ValueError(
                f"The initial temperatures must be positive, got {discrete} and {continuous}."
            )
        self.log_discrete = nn.Parameter(torch.tensor(math.log(discrete)))
        self.log_continuous = nn.Parameter(torch.tensor(math.log(continuous)))

    def values(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``(α_d, α_c)``, detached."""
        return self.log_discrete.exp().detach(), self.log_continuous.exp().detach()


class PolicySample(NamedTuple):
    """One draw from the hybrid policy for a batch: the discrete distribution exactly and one
    reparameterised sample of all parameters."""

    #: ``π(k|s)`` and ``log π(k|s)``, ``(B, K)``
    probs: torch.Tensor
    log_probs: torch.Tensor
    #: ``θ = tanh(u)``, ``u ~ N(mean, std²)``, ``(B, P)``
    params: torch.Tensor
    #: ``log π(θ_k|s)``: the log-density of action ``k``'s slice, ``(B, K)``
    param_log_probs: torch.Tensor


def squashed_gaussian(
    mean: torch.Tensor, log_std: torch.Tensor, noise: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """``θ = tanh(mean + std·noise)`` and the log-density of every dimension of ``θ``
    (the Gaussian's, corrected for the ``tanh``: ``log(1 − tanh²u) = 2(log 2 − u −
    softplus(−2u))``, which is stable for large ``|u|``)."""
    u = mean + log_std.exp() * noise
    gaussian = -0.5 * noise.pow(2) - log_std - 0.5 * math.log(2.0 * math.pi)
    correction = 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return torch.tanh(u), gaussian - correction


def policy_loss(
    sample: PolicySample,
    q: torch.Tensor,
    alpha_discrete: torch.Tensor,
    alpha_continuous: torch.Tensor,
) -> torch.Tensor:
    """``mean_s Σ_k π(k|s)·[α_d log π(k|s) + α_c log π(θ_k|s) − Q(s, θ)_k]``: the expectation
    over ``k`` taken exactly with the softmax probabilities.

    :param q: ``(B, K)`` Q-values at the sampled parameters (the minimum of the two critics).
    """
    per_action = alpha_discrete * sample.log_probs + alpha_continuous * sample.param_log_probs - q
    return (sample.probs * per_action).sum(dim=1).mean()


class HybridSAC(OffPolicyAgent):
    """Hybrid SAC (Delalleau et al. 2019).

    :param env: the plain PAMDP environment (id, instance or factory).
    :param seed: seed of the networks, the exploration, the replay sampling and the training
        environment's first reset.
    :param device: torch device.
    :param hyperparameters: fields of :class:`HybridSACConfig`, e.g. from
        ``published_hyperparameters("hsac", "Goal-v0")``.

    Example::

        >>> import pamdp
        >>> from pamdp.baselines import HybridSAC, published_hyperparameters
        >>> hyperparameters = published_hyperparameters("hsac", "Platform-v0")
        >>> agent = HybridSAC("Platform-v0", seed=1, **hyperparameters)
        >>> agent.learn(total_timesteps=100_000)                               # doctest: +SKIP
    """

    persisted = (
        "actor",
        "critic",
        "critic_target",
        "temperatures",
        "actor_optimizer",
        "critic_optimizer",
        "temperature_optimizer",
    )

    algorithm_name = "hsac"
    config_class = HybridSACConfig
    config: HybridSACConfig

    def _build(self) -> None:
        c, n, k_actions, p = self.config, self.pipeline.dim, self.layout.n_actions, self.layout.dim
        if not c.log_std_min < c.log_std_max:
            raise ValueError(
                f"log_std_min ({c.log_std_min}) must be below log_std_max ({c.log_std_max})."
            )
        g = self.torch_generator
        bounds = (c.log_std_min, c.log_std_max)
        self.actor = HybridActor(n, k_actions, p, c.hidden_layers, bounds, g).to(self.device)
        self.critic = TwinCritic(n, k_actions, p, c.hidden_layers, g).to(self.device)
        self.critic_target = clone_module(self.critic)
        self.temperatures = Temperatures(
            c.initial_temperature_discrete, c.initial_temperature_continuous
        ).to(self.device)
        self.actor_optimizer = torch.optim.Adam(
            self.actor.parameters(), lr=c.lr_policy, foreach=True
        )
        self.critic_optimizer = torch.optim.Adam(self.critic.parameters(), lr=c.lr_q, foreach=True)
        self.temperature_optimizer = torch.optim.Adam(
            self.temperatures.parameters(), lr=c.lr_temperature, foreach=True
        )
        self._critic_pairs = trainable_pairs(self.critic_target, self.critic)
        #: (P, K): sums per-dimension log-densities into each action's slice
        self.slice_sums = action_masks(self.layout.slices, p).T.to(self.device)
        self._build_off_policy(stored_dim=p)

    # --- the policy -----------------------------------------------------------------------
    def sample(self, state: torch.Tensor, noise: torch.Tensor | None = None) -> PolicySample:
        """The hybrid policy at ``state``: the exact discrete distribution and one
        reparameterised parameter sample (standard-normal ``noise`` of shape ``(B, P)``; drawn
        from the agent's generator if not given)."""
        logits, mean, log_std = self.actor(state)
        if noise is None:
            noise = torch.randn(mean.shape, generator=self.torch_generator).to(self.device)
        params, log_density = squashed_gaussian(mean, log_std, noise)
        log_probs = F.log_softmax(logits, dim=1)
        return PolicySample(log_probs.exp(), log_probs, params, log_density @ self.slice_sums)

    @torch.no_grad()
    def _policy_outputs(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(π(·|s), mean, std)`` for agent observations, as float64 arrays."""
        logits, mean, log_std = self.actor(self._to_tensor(obs))
        self._check_finite("policy outputs", torch.cat([logits, mean, log_std], dim=1))
        probs = torch.softmax(logits.double(), dim=1).cpu().numpy()
        return probs, mean.double().cpu().numpy(), log_std.double().exp().cpu().numpy()

    def _sample_numpy(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``k ~ π(·|s)`` and ``θ = tanh(mean + std·ε)`` for agent observations, from
        :attr:`rng`."""
        probs, mean, std = self._policy_outputs(obs)
        cumulative = np.cumsum(probs, axis=1)
        draws = self.rng.random((len(obs), 1)) * cumulative[:, -1:]
        ks = np.minimum((draws >= cumulative).sum(axis=1), self.layout.n_actions - 1)
        params = np.tanh(mean + std * self.rng.standard_normal(mean.shape))
        return ks, params

    def _act(self, obs: np.ndarray, explore: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """Uniformly random before ``learning_starts``, then a sample of the policy. Returns
        ``(k, stored θ, θ)``: the critic scores all parameters, so all are stored."""
        if self.num_timesteps < self.config.learning_starts:
            k = int(self.rng.integers(self.layout.n_actions))
            params = self.rng.uniform(-1.0, 1.0, self.layout.dim)
        else:
            ks, sampled = self._sample_numpy(obs[None])
            k, params = int(ks[0]), sampled[0]
        return k, params, params

    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        if deterministic:
            probs, mean, _ = self._policy_outputs(obs)
            return probs.argmax(axis=1), np.tanh(mean)
        return self._sample_numpy(obs)

    # --- learning -------------------------------------------------------------------------
    def _update(self) -> None:
        c, b = self.config, self._batch()
        state, next_state = b["obs"], b["next_obs"]
        alpha_d, alpha_c = self.temperatures.values()
        # 1. soft target, the expectation over k' exact
        with torch.no_grad():
            nxt = self.sample(next_state)
            q1_next, q2_next = self.critic_target(next_state, nxt.params)
            soft_q = (
                torch.min(q1_next, q2_next)
                - alpha_d * nxt.log_probs
                - alpha_c * nxt.param_log_probs
            )
            next_v = (nxt.probs * soft_q).sum(dim=1)
            target = b["rewards"] + c.gamma * (1.0 - b["terminated"]) * next_v
        # 2. both critics at the stored (k, θ)
        taken = b["discrete"].unsqueeze(1)
        q1, q2 = self.critic(state, b["actions"])
        critic_loss = F.mse_loss(q1.gather(1, taken).squeeze(1), target) + F.mse_loss(
            q2.gather(1, taken).squeeze(1), target
        )
        self._check_finite("critic loss", critic_loss)
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()
        # 3. the policy through the updated critics (held fixed: no gradient for their weights)
        pi = self.sample(state)
        self.critic.requires_grad_(False)
        q1_pi, q2_pi = self.critic(state, pi.params)
        self.critic.requires_grad_(True)
        actor_loss = policy_loss(pi, torch.min(q1_pi, q2_pi), alpha_d, alpha_c)
        self._check_finite("policy loss", actor_loss)
        self.actor_optimizer.zero_grad()
        actor_loss.backward()
        self.actor_optimizer.step()
        # 4. each temperature toward its target entropy
        with torch.no_grad():
            entropy_d = -(pi.probs * pi.log_probs).sum(dim=1).mean()
            entropy_c = -(pi.probs * pi.param_log_probs).sum(dim=1).mean()
        t = self.temperatures
        temperature_loss = t.log_discrete * (entropy_d - c.target_entropy_discrete) + (
            t.log_continuous * (entropy_c - c.target_entropy_continuous)
        )
        self.temperature_optimizer.zero_grad()
        temperature_loss.backward()
        self.temperature_optimizer.step()
        # 5. soft target updates
        soft_update(*self._critic_pairs, c.tau)

    @property
    def temperature(self) -> tuple[float, float]:
        """The current ``(α_d, α_c)``."""
        alpha_d, alpha_c = self.temperatures.values()
        return float(alpha_d), float(alpha_c)

    # --- persistence ----------------------------------------------------------------------
    def _state_tensors(self) -> dict[str, Any]:
        return {**super()._state_tensors(), "generator": self.torch_generator.get_state()}

    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        super()._load_state_tensors(state)
        self.torch_generator.set_state(state["generator"])

