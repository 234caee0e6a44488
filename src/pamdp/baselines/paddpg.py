"""PA-DDPG: DDPG over the joint vector of discrete-action scores and all parameters, bounded
by inverting gradients.

M. Hausknecht and P. Stone (2016), "Deep Reinforcement Learning in Parameterized Action
Space", ICLR. Implemented as in cycraig/MP-DQN's ``PADDPGAgent`` and its Platform and Goal run
scripts (:func:`pamdp.baselines.published_hyperparameters`):

- the actor outputs K unbounded action scores ``a(s)`` and the P parameters ``x(s)`` (plus the
  frozen pass-through prior); the critic ``Q(s, a, x)`` is a scalar;
- acting: with probability ε the scores are replaced by U(0, 1) draws; ``k = argmax_k a_k``;
  the chosen action's OU slice is added to its parameters; ``[a; x]`` is stored;
- update, per step once ``t ≥ max(batch_size, learning_starts)``: critic regression to
  ``r + γ(1 − d)·Q'(s', actor'(s'))``; then ``g = ∂ mean Q(s, a(s), x(s)) / ∂[a; x]`` with the
  updated critic, inverting gradients on the score block and on the parameter block (both in
  ``[-1, 1]``) and one actor step on ``−Σ ĝ ⊙ [a; x]``; soft target updates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from pamdp.baselines.common.layers import (
    clone_module,
    invert_gradients,
    linear,
    passthrough_layer,
    soft_update,
    trainable_pairs,
)
from pamdp.baselines.common.off_policy import NoisyExplorationAgent, NoisyExplorationConfig


@dataclass(frozen=True)
class PADDPGConfig(NoisyExplorationConfig):
    """Hyperparameters of PA-DDPG.

    The defaults are the reference's Platform settings (cycraig/MP-DQN's run script) without
    the initial parameter prior; see :func:`pamdp.baselines.published_hyperparameters`.
    """

    # --- learning (and gamma, replay_capacity: OffPolicyConfig)
    batch_size: int = 32
    learning_starts: int = 128
    lr_critic: float = 1e-3
    lr_actor: float = 1e-4
    tau_critic: float = 0.01
    tau_actor: float = 0.01
    clip_grad: float = 10.0
    # --- exploration: NoisyExplorationConfig
    # --- networks (leaky ReLU with slope 0.01, Kaiming-normal hidden layers)
    hidden_layers: tuple[int, ...] = (256, 128)
    #: σ of both actor heads (scores and parameters)
    actor_output_std: float = 1e-4
    critic_output_std: float = 1e-2
    #: frozen pass-through prior on the parameter head, ``(P, obs_dim)`` and ``(P,)``
    initial_parameter_weights: tuple[tuple[float, ...], ...] | None = None
    initial_parameter_bias: tuple[float, ...] | None = None


def _trunk(width: int, hidden: tuple[int, ...], generator: torch.Generator) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [linear(width, h, "kaiming", generator), nn.LeakyReLU(0.01)]
        width = h
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """``s ↦ (a(s) ∈ R^K, x(s) ∈ R^P)``: action scores and parameters (plus the prior)."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        param_dim: int,
        hidden: tuple[int, ...],
        output_std: float,
        prior_weights: Any,
        prior_bias: Any,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.trunk = _trunk(obs_dim, hidden, generator)
        width = hidden[-1] if hidden else obs_dim
        self.scores = linear(width, n_actions, "normal", generator, output_std)
        self.parameters_head = linear(width, param_dim, "normal", generator, output_std)
        self.passthrough = passthrough_layer(obs_dim, param_dim, prior_weights, prior_bias)

    def forward(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.trunk(state)
        return self.scores(h), self.parameters_head(h) + self.passthrough(state)


class Critic(nn.Module):
    """``Q(s, a, x)``, a scalar, from ``[s; a; x]``."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        param_dim: int,
        hidden: tuple[int, ...],
        output_std: float,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.trunk = _trunk(obs_dim + n_actions + param_dim, hidden, generator)
        width = hidden[-1] if hidden else obs_dim + n_actions + param_dim
        self.out = linear(width, 1, "normal", generator, output_std)

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``action`` is the joint ``[a; x]``; returns ``(B,)``."""
        return self.out(self.trunk(torch.cat([state, action], dim=1))).squeeze(1)


class PADDPG(NoisyExplorationAgent):
    """PA-DDPG (Hausknecht & Stone 2016) as in cycraig/MP-DQN.

    :param env: the plain PAMDP environment (id, instance or factory).
    :param seed: seed of the networks, the exploration, the replay sampling and the training
        environment's first reset.
    :param device: torch device.
    :param hyperparameters: fields of :class:`PADDPGConfig`.
    """

    persisted = (
        "actor",
        "critic",
        "actor_target",
        "critic_target",
        "actor_optimizer",
        "critic_optimizer",
    )

    algorithm_name = "paddpg"
    config_class = PADDPGConfig
    config: PADDPGConfig

    def _build(self) -> None:
        c, n, k_actions, p = self.config, self.pipeline.dim, self.layout.n_actions, self.layout.dim
        g = self.torch_generator
        self.actor = Actor(
            n,
            k_actions,
            p,
            c.hidden_layers,
            c.actor_output_std,
            c.initial_parameter_weights,
            c.initial_parameter_bias,
            g,
        ).to(self.device)
        self.critic = Critic(n, k_actions, p, c.hidden_layers, c.critic_output_std, g).to(
            self.device
        )
        self.actor_target = clone_module(self.actor)
        self.critic_target = clone_module(self.critic)
        self._actor_params = [w for w in self.actor.parameters() if w.requires_grad]
        self._critic_params = list(self.critic.parameters())
        self.actor_optimizer = torch.optim.Adam(self._actor_params, lr=c.lr_actor, foreach=True)
        self.critic_optimizer = torch.optim.Adam(self._critic_params, lr=c.lr_critic, foreach=True)
        self._actor_pairs = trainable_pairs(self.actor_target, self.actor)
        self._critic_pairs = trainable_pairs(self.critic_target, self.critic)
        self._build_off_policy(stored_dim=k_actions + p)

    # --- acting ---------------------------------------------------------------------------
    @torch.no_grad()
    def _actor_outputs(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        scores, params = self.actor(self._to_tensor(obs))
        self._check_finite("action scores", scores)
        self._check_finite("parameter output", params)
        return scores.cpu().numpy().astype(np.float64), params.cpu().numpy().astype(np.float64)

    def _act(self, obs: np.ndarray, explore: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """Returns ``(k, stored [a; x], x)``."""
        scores, params = (v[0] for v in self._actor_outputs(obs[None]))
        if explore:
            if self.rng.random() < self.epsilon:
                scores = self.rng.uniform(0.0, 1.0, self.layout.n_actions)
                if not self.config.ou_noise:
                    params = self.rng.uniform(-1.0, 1.0, self.layout.dim)
        k = int(np.argmax(scores))
        if explore:
            params = self._explore_parameters(k, params)
        return k, np.concatenate([scores, params]), params

    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        if deterministic:
            scores, params = self._actor_outputs(obs)
            return scores.argmax(axis=1), params
        acts = [self._act(o, explore=True) for o in obs]
        return np.array([a[0] for a in acts]), np.stack([a[2] for a in acts])

    # --- learning -------------------------------------------------------------------------
    def _update(self) -> None:
        c, b = self.config, self._batch()
        k_actions = self.layout.n_actions
        # critic: regression to the target actor-critic's value of s'
        with torch.no_grad():
            next_scores, next_params = self.actor_target(b["next_obs"])
            next_q = self.critic_target(b["next_obs"], torch.cat([next_scores, next_params], 1))
            target = b["rewards"] + c.gamma * (1.0 - b["terminated"]) * next_q
        critic_loss = F.mse_loss(self.critic(b["obs"], b["actions"]), target)
        self._check_finite("critic loss", critic_loss)
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        nn.utils.clip_grad_norm_(self._critic_params, c.clip_grad, foreach=True)
        self.critic_optimizer.step()
        # actor: inverting gradients of the updated critic, per block
        with torch.no_grad():
            joint = torch.cat(self.actor(b["obs"]), dim=1)
        joint.requires_grad_(True)
        (ascent,) = torch.autograd.grad(self.critic(b["obs"], joint).mean(), joint)
        values = joint.detach()
        ascent = torch.cat(
            [
                invert_gradients(ascent[:, :k_actions], values[:, :k_actions]),
                invert_gradients(ascent[:, k_actions:], values[:, k_actions:]),
            ],
            dim=1,
        )
        actor_loss = -(ascent * torch.cat(self.actor(b["obs"]), dim=1)).sum()
        self._check_finite("actor loss", actor_loss)
        self.actor_optimizer.zero_grad()
        actor_loss.backward()
        nn.utils.clip_grad_norm_(self._actor_params, c.clip_grad, foreach=True)
        self.actor_optimizer.step()
        soft_update(*self._critic_pairs, c.tau_critic)
        soft_update(*self._actor_pairs, c.tau_actor)

