"""H-PPO: one actor-critic over the hybrid action, a categorical head for ``k`` and Gaussian
heads for the parameters, trained by Stable-Baselines3's PPO.

Z. Fan, R. Su, W. Zhang and Y. Yu (2019), "Hybrid Actor-Critic Reinforcement Learning in
Parameterized Action Space", IJCAI.

How it sits on SB3: the PAMDP is seen through :class:`pamdp.wrappers.flat_action.FlatHybridAction`
(one ``Box`` action ``[k, θ_flat]``), and an unmodified :class:`stable_baselines3.PPO` trains
:class:`HybridActorCriticPolicy`, an ``ActorCriticPolicy`` whose action distribution is
:class:`HybridDistribution`. SB3's rollout buffer, GAE, clipped objective, logger and
parameter save/load do the rest; :class:`HPPO` gives it the contract of every pamdp baseline
(:class:`pamdp.baselines.BaselineAgent`: the wrapper stack inside the agent, ``learn`` budgets
with periodic evaluation, ``predict`` in the environment's units, one checkpoint format).

Choices, where the paper leaves room:

- **One ratio.** PPO's clipped objective is applied to the probability ratio of the *hybrid*
  action, ``log π(k|s) + log π(θ_k|s)``: the parameters of the chosen action only. The other
  actions' parameters are sampled too (they are part of the flat action) but had no effect on
  the environment, so they enter neither the ratio nor the gradient. (Fan et al. train the
  discrete and the continuous actor with a clipped objective each; DI-engine's H-PPO, the
  public implementation, uses the one joint ratio as here.)
- **Entropy** is that of the same distribution, ``H(k) + Σ_k π(k|s) H(θ_k|s)`` (so that
  ``-E[log π]`` is the entropy SB3's ``ent_coef`` rewards).
- **Means** are bounded by ``tanh`` (DI-engine's ``bound_type='tanh'``), so the greedy
  parameters lie inside ``[-1, 1]``; samples are clipped to the box by SB3 before they reach the
  environment and stored unclipped. ``σ`` is state-independent per parameter, learned from
  ``log_std_init`` or fixed (``learn_std=False``, DI-engine's ``sigma_type='fixed'``).
- **Budgets are exact.** ``learn(n)`` takes exactly ``n`` PAMDP steps; a rollout cut short by
  the budget (or by an evaluation callback) is not trained on, so budgets that are multiples of
  ``n_steps`` waste nothing.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit, TransformObservation, TransformReward
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn
from torch.distributions import Categorical, Normal

from pamdp.baselines.common.base import BaselineAgent
from pamdp.baselines.common.preprocessing import StackConfig
from pamdp.wrappers.flat_action import FlatHybridAction

ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU}


# --- the distribution and the policy --------------------------------------------------------
class HybridDistribution(Distribution):
    """π(k, θ | s) = Categorical(k; logits) · N(θ_k; μ_k, σ_k²), over flat actions
    ``[k, θ_0, ..., θ_{P-1}]`` (all actions' parameters, as :class:`FlatHybridAction` lays
    them out).

    :param parameter_sizes: the number of parameters of each discrete action (``K`` entries).
    """

    def __init__(self, parameter_sizes: tuple[int, ...]) -> None:
        super().__init__()
        self.parameter_sizes = tuple(int(size) for size in parameter_sizes)
        self.n_actions = len(self.parameter_sizes)
        self.parameter_dim = sum(self.parameter_sizes)
        owner = np.repeat(np.arange(self.n_actions), self.parameter_sizes)
        #: (P, K): 1 where parameter j belongs to action k
        self._belongs = torch.as_tensor(np.eye(self.n_actions)[owner], dtype=torch.float32)
        self.categorical: Categorical | None = None
        self.gaussian: Normal | None = None

    def proba_distribution_net(
        self, latent_dim: int, log_std_init: float = 0.0, learn_std: bool = True
    ) -> tuple[nn.Module, nn.Parameter]:
        """One linear layer giving ``K`` logits and ``P`` means, and the ``log σ`` vector."""
        net = nn.Linear(latent_dim, self.n_actions + self.parameter_dim)
        log_std = nn.Parameter(
            torch.full((self.parameter_dim,), float(log_std_init)), requires_grad=learn_std
        )
        return net, log_std

    def proba_distribution(
        self, logits: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
    ) -> HybridDistribution:
        """Set the distribution for logits ``(n, K)``, means ``(n, P)`` and ``log σ`` ``(P,)``."""
        # The policy checks that its outputs are finite; torch's own checks only cost time.
        self.categorical = Categorical(logits=logits, validate_args=False)
        self.gaussian = Normal(mean, log_std.exp().expand_as(mean), validate_args=False)
        return self

    def _chosen(self, k: torch.Tensor) -> torch.Tensor:
        """(n, P): 1 for the parameters of the chosen actions ``k``."""
        return self._belongs.to(k.device)[:, k].T

    def log_prob(self, actions: torch.Tensor) -> torch.Tensor:
        """``log π(k|s) + log N(θ_k; μ_k, σ_k²)`` of flat actions ``(n, 1 + P)``."""
        k = actions[:, 0].round().long().clamp(0, self.n_actions - 1)
        gaussian = self.gaussian.log_prob(actions[:, 1:]) * self._chosen(k)
        return self.categorical.log_prob(k) + gaussian.sum(dim=1)

    def entropy(self) -> torch.Tensor:
        """``H(k) + Σ_k π(k|s) H(θ_k|s)``, the entropy of the hybrid action."""
        per_action = self.gaussian.entropy() @ self._belongs.to(self.gaussian.loc.device)
        return self.categorical.entropy() + (self.categorical.probs * per_action).sum(dim=1)

    def sample(self) -> torch.Tensor:
        k = self.categorical.sample()
        return torch.cat([k[:, None].to(self.gaussian.loc.dtype), self.gaussian.sample()], dim=1)

    def mode(self) -> torch.Tensor:
        """The greedy action: ``argmax_k π(k|s)`` and the means."""
        k = self.categorical.probs.argmax(dim=1)
        return torch.cat([k[:, None].to(self.gaussian.loc.dtype), self.gaussian.loc], dim=1)

    def actions_from_params(
        self,
        logits: torch.Tensor,
        mean: torch.Tensor,
        log_std: torch.Tensor,
        deterministic: bool = False,
    ) -> torch.Tensor:
        self.proba_distribution(logits, mean, log_std)
        return self.get_actions(deterministic=deterministic)

    def log_prob_from_params(
        self, logits: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        actions = self.actions_from_params(logits, mean, log_std)
        return actions, self.log_prob(actions)


class SharedMlp(BaseFeaturesExtractor):
    """Hidden layers shared by the actor and the critic (DI-engine's encoder).

    :param observation_space: a flat ``Box``.
    :param layers: the widths of the hidden layers.
    :param activation_fn: the activation after each layer.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        layers: tuple[int, ...] = (64,),
        activation_fn: type[nn.Module] = nn.Tanh,
    ) -> None:
        super().__init__(observation_space, int(layers[-1]))
        modules: list[nn.Module] = [nn.Flatten()]
        width = int(np.prod(observation_space.shape))
        for size in layers:
            modules += [nn.Linear(width, int(size)), activation_fn()]
            width = int(size)
        self.net = nn.Sequential(*modules)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.net(observations)


class HybridActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``ActorCriticPolicy`` with a :class:`HybridDistribution` head, for the flat action
    space of :class:`FlatHybridAction`.

    :param parameter_sizes: the number of parameters of each discrete action.
    :param learn_std: learn ``log σ`` (otherwise it stays at ``log_std_init``).
    :param kwargs: the arguments of ``ActorCriticPolicy`` (``net_arch``, ``activation_fn``,
        ``log_std_init``, ``ortho_init``, ...; ``use_sde`` is not supported).
    :raises TypeError: if the action space is not ``FlatHybridAction``'s ``Box`` for
        ``parameter_sizes``.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Callable[[float], float],
        *,
        parameter_sizes: tuple[int, ...],
        learn_std: bool = True,
        **kwargs: Any,
    ) -> None:
        sizes = tuple(int(size) for size in parameter_sizes)
        _check_flat_hybrid_space(action_space, sizes)
        if kwargs.get("use_sde"):
            raise ValueError("HybridActorCriticPolicy does not support use_sde.")
        self.parameter_sizes = sizes
        self.learn_std = bool(learn_std)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule: Callable[[float], float]) -> None:
        # ActorCriticPolicy._build knows only SB3's own distributions; this is its
        # construction with the hybrid head in their place.
        self.action_dist = HybridDistribution(self.parameter_sizes)
        self._build_mlp_extractor()
        self.action_net, self.log_std = self.action_dist.proba_distribution_net(
            self.mlp_extractor.latent_dim_pi, self.log_std_init, self.learn_std
        )
        self.value_net = nn.Linear(self.mlp_extractor.latent_dim_vf, 1)
        if self.ortho_init:
            gains = {self.mlp_extractor: np.sqrt(2), self.action_net: 0.01, self.value_net: 1}
            if self.share_features_extractor:
                gains[self.features_extractor] = np.sqrt(2)
            else:
                gains[self.pi_features_extractor] = np.sqrt(2)
                gains[self.vf_features_extractor] = np.sqrt(2)
            for module, gain in gains.items():
                module.apply(partial(self.init_weights, gain=gain))
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor) -> HybridDistribution:
        out = self.action_net(latent_pi)
        if not (torch.isfinite(out).all() and torch.isfinite(self.log_std).all()):
            raise ValueError(
                "H-PPO's policy produced non-finite (NaN or inf) outputs; lower the learning "
                "rate or check the observations."
            )
        n_actions = self.action_dist.n_actions
        mean = torch.tanh(out[:, n_actions:])
        return self.action_dist.proba_distribution(out[:, :n_actions], mean, self.log_std)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(parameter_sizes=self.parameter_sizes, learn_std=self.learn_std)
        return data


def _check_flat_hybrid_space(space: spaces.Space, sizes: tuple[int, ...]) -> None:
    dim = sum(sizes)
    low = np.concatenate([[0.0], -np.ones(dim)])
    high = np.concatenate([[len(sizes) - 1.0], np.ones(dim)])
    if not (
        isinstance(space, spaces.Box)
        and space.shape == (1 + dim,)
        and np.array_equal(space.low, low)
        and np.array_equal(space.high, high)
    ):
        raise TypeError(
            f"HybridActorCriticPolicy acts in FlatHybridAction's Box [k, θ] for parameter sizes "
            f"{sizes}: Box({low.tolist()}, {high.tolist()}); got {space!r}."
        )


# --- the agent ------------------------------------------------------------------------------
@dataclass(frozen=True)
class HPPOConfig(StackConfig):
    """Hyperparameters of H-PPO.

    The defaults are SB3's PPO defaults (no paper gives domain-free settings);
    :func:`pamdp.baselines.published_hyperparameters` adds DI-engine's Moving/Sliding settings.
    The PPO fields carry SB3's names and meaning.
    """

    # --- PPO
    learning_rate: float = 3e-4
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    normalize_advantage: bool = True
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = None
    # --- networks
    #: hidden layers shared by actor and critic (before their own ones); empty: none
    shared_layers: tuple[int, ...] = ()
    policy_layers: tuple[int, ...] = (64, 64)
    value_layers: tuple[int, ...] = (64, 64)
    activation: str = "tanh"
    ortho_init: bool = True
    log_std_init: float = 0.0
    learn_std: bool = True


class HPPO(BaselineAgent):
    """H-PPO (Fan et al. 2019) on Stable-Baselines3's PPO.

    :param env: the plain PAMDP environment (id, instance or factory).
    :param seed: seed of the policy, the sampling and the training environment (SB3 seeds
        PyTorch's and NumPy's global generators with it, as every SB3 model does).
    :param device: torch device (``"auto"``: CUDA if available).
    :param verbose: 1 prints SB3's training table after each update and a progress line every
        ``log_interval`` episodes.
    :param hyperparameters: fields of :class:`HPPOConfig`.
    :raises TypeError: for a non-PAMDP action space or an unknown hyperparameter.
    :raises ValueError: for invalid PPO settings (e.g. ``batch_size=1``).

    Attributes: :attr:`model` is the SB3 ``PPO`` (its ``logger``, ``policy``, ``rollout_buffer``),
    acting in :attr:`training_env`, the agent's view of the environment.

    Example::

        >>> from pamdp.baselines import make_baseline
        >>> agent = make_baseline("hppo", "Moving-v0", seed=0)  # DI-engine's Moving settings
        >>> agent.learn(total_timesteps=320_000, eval_env="Moving-v0", eval_freq=16_000)
        ... # doctest: +SKIP
    """

    algorithm_name = "hppo"
    config_class = HPPOConfig

    def _build(self) -> None:
        cfg = self.config
        if cfg.activation not in ACTIVATIONS:
            raise ValueError(
                f"activation must be one of {sorted(ACTIVATIONS)}, got {cfg.activation!r}."
            )
        activation = ACTIVATIONS[cfg.activation]
        self.training_env = DummyVecEnv([self._agent_view])
        policy_kwargs: dict[str, Any] = {
            "parameter_sizes": self.layout.sizes,
            "learn_std": cfg.learn_std,
            "log_std_init": cfg.log_std_init,
            "net_arch": {"pi": list(cfg.policy_layers), "vf": list(cfg.value_layers)},
            "activation_fn": activation,
            "ortho_init": cfg.ortho_init,
        }
        if cfg.shared_layers:
            policy_kwargs["features_extractor_class"] = SharedMlp
            policy_kwargs["features_extractor_kwargs"] = {
                "layers": cfg.shared_layers,
                "activation_fn": activation,
            }
        try:
            self.model = PPO(
                HybridActorCriticPolicy,
                self.training_env,
                learning_rate=cfg.learning_rate,
                n_steps=cfg.n_steps,
                batch_size=cfg.batch_size,
                n_epochs=cfg.n_epochs,
                gamma=cfg.gamma,
                gae_lambda=cfg.gae_lambda,
                clip_range=cfg.clip_range,
                normalize_advantage=cfg.normalize_advantage,
                ent_coef=cfg.ent_coef,
                vf_coef=cfg.vf_coef,
                max_grad_norm=cfg.max_grad_norm,
                target_kl=cfg.target_kl,
                policy_kwargs=policy_kwargs,
                seed=self.seed,
                device=self.device,
            )
        except AssertionError as e:  # SB3 checks PPO's arguments with assert
            raise ValueError(f"Invalid PPO settings for HPPO: {e}") from e
        formats = [HumanOutputFormat(sys.stdout)] if self.verbose else []
        self.model.set_logger(Logger(None, formats))
        self._step_budget: int | None = None

    def _agent_view(self) -> FlatHybridAction:
        """The training environment as PPO sees it: the episode cap, a ``Monitor`` of the
        unscaled episodes, the observation pipeline, the reward scale, the flat action."""
        cfg = self.config
        env = self.env
        if cfg.max_episode_steps is not None:
            env = TimeLimit(env, cfg.max_episode_steps)
        env = Monitor(env)
        env = TransformObservation(env, self.preprocess, self.pipeline.space)
        if cfg.reward_scale != 1.0:
            env = TransformReward(env, lambda reward: cfg.reward_scale * reward)
        return FlatHybridAction(env)

    def learn(self, total_timesteps: int | None = None, **kwargs: Any) -> HPPO:
        """:meth:`BaselineAgent.learn`; the step budget also sets PPO's schedule horizon."""
        self._step_budget = total_timesteps
        return super().learn(total_timesteps, **kwargs)

    def _train(self, should_stop: Callable[[], bool]) -> None:
        # An episode budget alone has no step count: PPO's schedules then stay at their start.
        budget = int(self._step_budget) if self._step_budget is not None else 2**62
        self.model.learn(
            budget, callback=_Steps(self, should_stop), reset_num_timesteps=False,
            log_interval=1,
        )

    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        actions, _ = self.model.policy.predict(obs, deterministic=deterministic)
        actions = np.asarray(actions, np.float64).reshape(len(obs), -1)
        return np.rint(actions[:, 0]).astype(np.int64), actions[:, 1:]

    def _state_tensors(self) -> dict[str, Any]:
        return self.model.get_parameters()

    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        self.model.set_parameters(state, exact_match=True, device=self.device)

    def _extra_meta(self) -> dict[str, Any]:
        return {"n_updates": int(self.model._n_updates)}

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        self.model._n_updates = int(meta.get("n_updates", 0))
        self.model.num_timesteps = self.num_timesteps


class _Steps(BaseCallback):
    """Keeps :class:`HPPO`'s counters and episode log in step with PPO and stops it when the
    budget is used up (or an evaluation callback says so)."""

    def __init__(self, agent: HPPO, should_stop: Callable[[], bool]) -> None:
        super().__init__()
        self.agent, self.should_stop = agent, should_stop

    def _on_step(self) -> bool:
        agent = self.agent
        agent.num_timesteps = self.model.num_timesteps
        for info, done in zip(self.locals["infos"], self.locals["dones"]):
            if done and "episode" in info:
                agent._episode_return = float(info["episode"]["r"])
                agent._episode_length = int(info["episode"]["l"])
                agent._record_episode(info)
        if not self.should_stop():
            return True
        # PPO returns before it keeps this step's observation; keep it here, so that the next
        # learn call goes on from where the environment is.
        self.model._last_obs = self.locals["new_obs"]
        self.model._last_episode_starts = self.locals["dones"]
        return False
