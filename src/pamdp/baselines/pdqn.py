"""P-DQN and MP-DQN: a Q-network over the discrete actions given all parameters, and a
deterministic parameter network trained through it.

- **P-DQN**: J. Xiong, Q. Wang, Z. Yang, P. Sun, L. Han, Y. Zheng, H. Fu, T. Zhang, J. Liu and
  H. Liu (2018), "Parametrized Deep Q-Networks Learning: Reinforcement Learning with
  Discrete-Continuous Hybrid Action Space", arXiv:1810.06394.
- **MP-DQN**: C. J. Bester, S. D. James and G. D. Konidaris (2019), "Multi-Pass Q-Networks for
  Deep Reinforcement Learning with Parameterised Action Spaces", arXiv:1905.04388. The same
  agent, except that the Q-network is evaluated in K passes, pass ``k`` seeing only action
  ``k``'s parameters, so ``Q_k`` does not depend on the other actions' parameters.

Both follow the reference implementation (cycraig/MP-DQN) and its Platform and Goal run
scripts; :func:`published_hyperparameters` gives their settings. The update, per environment
step once ``t ≥ max(batch_size, learning_starts)``:

1. ``y = r + γ(1 − d)·max_k Q'_k(s', x'(s'))`` (plain max, no double-Q);
2. one Adam step on ``mean (Q_{k_b}(s_b, x_b) − y_b)²`` (stored parameters ``x_b``), clipped;
3. with the *updated* Q-network, ``g = ∂/∂x mean_b Σ_k Q_k(s_b, x(s_b))`` (summed over all K
   actions), inverting gradients (:func:`~pamdp.baselines.common.layers.invert_gradients`) on ``g``,
   and one Adam step on the surrogate ``−Σ ĝ·x(s)`` for the parameter network, clipped;
4. soft target updates with ``tau_q`` and ``tau_parameters``.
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
    hard_update,
    invert_gradients,
    linear,
    passthrough_layer,
    soft_update,
    trainable_pairs,
)
from pamdp.baselines.common.off_policy import NoisyExplorationAgent, NoisyExplorationConfig


@dataclass(frozen=True)
class PDQNConfig(NoisyExplorationConfig):
    """Hyperparameters of P-DQN / MP-DQN.

    The defaults are the reference's Platform settings (cycraig/MP-DQN's run script) *without*
    the domain-specific pieces (no initial parameter prior); see
    :func:`pamdp.baselines.published_hyperparameters` for the exact per-domain settings.
    """

    # --- learning (and gamma, batch_size, replay_capacity, learning_starts: OffPolicyConfig)
    lr_q: float = 1e-3
    lr_parameters: float = 1e-4
    tau_q: float = 0.1
    tau_parameters: float = 0.001
    #: maximal total L2 gradient norm of each network
    clip_grad: float = 10.0
    # --- exploration: ε-greedy per episode, OU noise on the chosen parameters
    #: (NoisyExplorationConfig)
    # --- networks (ReLU, Kaiming-normal hidden layers)
    hidden_layers: tuple[int, ...] = (128,)
    #: σ of the Q output weights; ``None`` keeps PyTorch's default init (Platform)
    q_output_std: float | None = None
    parameter_output_std: float = 1e-4
    #: MP-DQN's multi-pass Q-network (:class:`MPDQN` sets it)
    multipass: bool = False
    #: frozen pass-through prior ``W·s + b`` on the parameter output, in scaled units:
    #: ``(P, obs_dim)`` weights and ``(P,)`` bias; ``None`` is zero
    initial_parameter_weights: tuple[tuple[float, ...], ...] | None = None
    initial_parameter_bias: tuple[float, ...] | None = None


class QNetwork(nn.Module):
    """``Q(s, x) ∈ R^K`` from the concatenation ``[s; x]`` of the state and all parameters."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        param_dim: int,
        hidden: tuple[int, ...],
        output_std: float | None,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim + param_dim
        for h in hidden:
            layers += [linear(width, h, "kaiming", generator), nn.ReLU()]
            width = h
        init = "default" if output_std is None else "normal"
        layers.append(linear(width, n_actions, init, generator, output_std))
        if output_std is None:
            with torch.no_grad():
                layers[-1].bias.zero_()  # the reference zeroes the Q output bias in any case
        self.net = nn.Sequential(*layers)

    def forward(self, state: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([state, params], dim=1))


class ParameterNetwork(nn.Module):
    """``x(s) ∈ R^P`` in ``[-1, 1]`` units (unbounded; inverting gradients keeps it inside),
    plus the frozen pass-through prior."""

    def __init__(
        self,
        obs_dim: int,
        param_dim: int,
        hidden: tuple[int, ...],
        output_std: float,
        prior_weights: Any,
        prior_bias: Any,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim
        for h in hidden:
            layers += [linear(width, h, "kaiming", generator), nn.ReLU()]
            width = h
        layers.append(linear(width, param_dim, "normal", generator, output_std))
        self.net = nn.Sequential(*layers)
        self.passthrough = passthrough_layer(obs_dim, param_dim, prior_weights, prior_bias)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.net(state) + self.passthrough(state)


def action_masks(slices: tuple[slice, ...], param_dim: int) -> torch.Tensor:
    """``(K, P)`` 0/1 masks: row ``k`` keeps only action ``k``'s parameters."""
    masks = torch.zeros(len(slices), param_dim)
    for k, s in enumerate(slices):
        masks[k, s] = 1.0
    return masks


def multipass_q_values(
    q_net: QNetwork, state: torch.Tensor, params: torch.Tensor, masks: torch.Tensor
) -> torch.Tensor:
    """MP-DQN's forward pass: ``Q_k(s) = Q(s, M_k ⊙ x)_k``.

    The ``B`` states are repeated K times, pass ``k`` gets the parameters with everything but
    action ``k``'s slice zeroed, and one batched forward of size ``K·B`` gives an output ``O``
    of shape ``(K, B, K)``, of which the diagonal blocks ``O[k, :, k]`` are kept. Hence
    ``∂Q_k/∂x_j = 0`` outside action ``k``'s slice.

    :return: ``(B, K)`` Q-values.
    """
    n_actions, batch = masks.shape[0], state.shape[0]
    states = state.repeat(n_actions, 1)
    masked = (params.unsqueeze(0) * masks.unsqueeze(1)).reshape(n_actions * batch, -1)
    out = q_net(states, masked).view(n_actions, batch, n_actions)
    return torch.diagonal(out, dim1=0, dim2=2)  # [b, k] = out[k, b, k]


class PDQN(NoisyExplorationAgent):
    """P-DQN (Xiong et al. 2018) as in cycraig/MP-DQN; ``multipass=True`` gives MP-DQN.

    :param env: the plain PAMDP environment (id, instance or factory).
    :param seed: seed of the networks, the exploration, the replay sampling and the training
        environment's first reset.
    :param device: torch device.
    :param hyperparameters: fields of :class:`PDQNConfig`, e.g. from
        ``published_hyperparameters("pdqn", "Goal-v0")``.

    Example::

        >>> import pamdp
        >>> from pamdp.baselines import PDQN, published_hyperparameters
        >>> agent = PDQN("Platform-v0", seed=1, **published_hyperparameters("pdqn", "Platform-v0"))
        >>> agent.learn(total_episodes=20_000)                                 # doctest: +SKIP
    """

    persisted = (
        "q_net",
        "q_target",
        "parameter_net",
        "parameter_target",
        "q_optimizer",
        "parameter_optimizer",
    )

    algorithm_name = "pdqn"
    config_class = PDQNConfig
    config: PDQNConfig

    def _build(self) -> None:
        c, n, k_actions, p = self.config, self.pipeline.dim, self.layout.n_actions, self.layout.dim
        g = self.torch_generator
        self.q_net = QNetwork(n, k_actions, p, c.hidden_layers, c.q_output_std, g).to(self.device)
        self.parameter_net = ParameterNetwork(
            n,
            p,
            c.hidden_layers,
            c.parameter_output_std,
            c.initial_parameter_weights,
            c.initial_parameter_bias,
            g,
        ).to(self.device)
        self.q_target = clone_module(self.q_net)
        self.parameter_target = clone_module(self.parameter_net)
        self._q_params = list(self.q_net.parameters())
        self._parameter_params = [w for w in self.parameter_net.parameters() if w.requires_grad]
        self.q_optimizer = torch.optim.Adam(self._q_params, lr=c.lr_q, foreach=True)
        self.parameter_optimizer = torch.optim.Adam(
            self._parameter_params, lr=c.lr_parameters, foreach=True
        )
        self._q_pairs = trainable_pairs(self.q_target, self.q_net)
        self._parameter_pairs = trainable_pairs(self.parameter_target, self.parameter_net)
        self.masks = action_masks(self.layout.slices, p).to(self.device)
        self._build_off_policy(stored_dim=p)

    # --- the Q-function (single- or multi-pass) -------------------------------------------
    def q_values(self, q_net: QNetwork, state: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
        """``(B, K)`` Q-values of ``q_net`` (the online or the target network)."""
        if self.config.multipass:
            return multipass_q_values(q_net, state, params, self.masks)
        return q_net(state, params)

    # --- acting ---------------------------------------------------------------------------
    @torch.no_grad()
    def _greedy(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        state = self._to_tensor(obs)
        params = self.parameter_net(state)
        q = self.q_values(self.q_net, state, params)
        self._check_finite("parameter network output", params)
        self._check_finite("Q-values", q)
        return q.argmax(dim=1).cpu().numpy(), params.cpu().numpy().astype(np.float64), q

    def _act(self, obs: np.ndarray, explore: bool) -> tuple[int, np.ndarray, np.ndarray]:
        """Reference ``act``: x = x(s); with probability ε a uniform k (and, only without OU
        noise, uniform parameters), else argmax_k Q(s, x); then the OU slice on x_k. Returns
        ``(k, stored x, x)``."""
        if not explore:
            ks, params, _ = self._greedy(obs[None])
            return int(ks[0]), params[0], params[0]
        with torch.no_grad():
            params_t = self.parameter_net(self._to_tensor(obs[None]))
        self._check_finite("parameter network output", params_t)
        params = params_t[0].cpu().numpy().astype(np.float64)
        if self.rng.random() < self.epsilon:
            k = int(self.rng.integers(self.layout.n_actions))
            if not self.config.ou_noise:
                params = self.rng.uniform(-1.0, 1.0, self.layout.dim)
        else:
            with torch.no_grad():
                q = self.q_values(self.q_net, self._to_tensor(obs[None]), params_t)
            self._check_finite("Q-values", q)
            k = int(q.argmax(dim=1).item())
        params = self._explore_parameters(k, params)
        return k, params, params

    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        if deterministic:
            ks, params, _ = self._greedy(obs)
            return ks, params
        acts = [self._act(o, explore=True) for o in obs]
        return np.array([a[0] for a in acts]), np.stack([a[2] for a in acts])

    # --- learning -------------------------------------------------------------------------
    def _update(self) -> None:
        c, b = self.config, self._batch()
        state, next_state = b["obs"], b["next_obs"]
        # 1. target: plain max over the target Q-network at the target parameters
        with torch.no_grad():
            next_params = self.parameter_target(next_state)
            next_q = self.q_values(self.q_target, next_state, next_params).max(dim=1).values
            target = b["rewards"] + c.gamma * (1.0 - b["terminated"]) * next_q
        # 2. Q loss on the stored parameters
        q = self.q_values(self.q_net, state, b["actions"])
        q_taken = q.gather(1, b["discrete"].unsqueeze(1)).squeeze(1)
        q_loss = F.mse_loss(q_taken, target)
        self._check_finite("Q loss", q_loss)
        self.q_optimizer.zero_grad()
        q_loss.backward()
        nn.utils.clip_grad_norm_(self._q_params, c.clip_grad, foreach=True)
        self.q_optimizer.step()
        # 3. parameter loss through the updated Q-network, summed over all K actions
        with torch.no_grad():
            params = self.parameter_net(state)
        params.requires_grad_(True)
        objective = self.q_values(self.q_net, state, params).sum(dim=1).mean()
        (ascent,) = torch.autograd.grad(objective, params)
        ascent = invert_gradients(ascent, params.detach())
        surrogate = -(ascent * self.parameter_net(state)).sum()
        self._check_finite("parameter loss", surrogate)
        self.parameter_optimizer.zero_grad()
        surrogate.backward()
        nn.utils.clip_grad_norm_(self._parameter_params, c.clip_grad, foreach=True)
        self.parameter_optimizer.step()
        # 4. soft target updates
        soft_update(*self._q_pairs, c.tau_q)
        soft_update(*self._parameter_pairs, c.tau_parameters)

    def sync_targets(self) -> None:
        """Hard-copy both networks into their targets."""
        hard_update(self.q_target, self.q_net)
        hard_update(self.parameter_target, self.parameter_net)


class MPDQN(PDQN):
    """MP-DQN (Bester, James & Konidaris 2019): :class:`PDQN` with the multi-pass Q-network
    (:func:`multipass_q_values`) in acting, targets, the Q loss and the parameter loss.

    Same arguments and hyperparameters as :class:`PDQN`; ``multipass`` is always ``True``.
    """

    algorithm_name = "mpdqn"

    def __init__(self, env: Any, **kwargs: Any) -> None:
        if kwargs.get("multipass", True) is not True:
            raise ValueError("MPDQN is multi-pass; use PDQN for the single-pass P-DQN.")
        config = kwargs.pop("config", None)
        super().__init__(env, config=config, **{**kwargs, "multipass": True})
