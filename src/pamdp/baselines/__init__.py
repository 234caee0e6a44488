"""Bespoke PAMDP baselines in PyTorch: P-DQN, MP-DQN, PA-DDPG and Q-PAMDP.

Each is constructed as ``Cls(env, seed=..., device=..., **hyperparameters)`` on the *plain*
PAMDP environment; the published wrapper stack (state and parameter scaling, Goal's 17
features, the frozen initial-parameter prior, reward scaling, the episode cap) is applied
inside the agent and configured by the hyperparameters (see
:mod:`pamdp.baselines.common.preprocessing`).

- :class:`PDQN`: Xiong et al. (2018), "Parametrized Deep Q-Networks Learning", arXiv:1810.06394.
- :class:`MPDQN`: Bester, James & Konidaris (2019), "Multi-Pass Q-Networks for Deep
  Reinforcement Learning with Parameterised Action Spaces", arXiv:1905.04388.
- :class:`PADDPG`: Hausknecht & Stone (2016), "Deep Reinforcement Learning in Parameterized
  Action Space", ICLR (with inverting gradients).
- :class:`QPAMDP`: Masson, Ranchod & Konidaris (2016), "Reinforcement Learning with
  Parameterized Actions", AAAI.
- :class:`HPPO`: Fan, Su, Zhang & Yu (2019), "Hybrid Actor-Critic Reinforcement Learning in
  Parameterized Action Space", IJCAI (on Stable-Baselines3's PPO).
- :class:`HybridSAC`: Delalleau et al. (2019), "Discrete and Continuous Action Representation
  for Practical RL in Video Games", arXiv:1912.11077.

Example::

    >>> import pamdp
    >>> from pamdp.baselines import make_baseline
    >>> agent = make_baseline("mpdqn", "Goal-v0", seed=0)   # published Goal settings
    >>> agent.learn(total_episodes=20_000, eval_env="Goal-v0", eval_log_path="runs/mpdqn")
    ... # doctest: +SKIP

The same, spelled out (what an experiment runner does)::

    hyperparameters = published_hyperparameters(algo, env_id)     # or domain_specific=False
    hyperparameters.update(user_overrides)                        # plain dict / ListConfig ok
    agent = BASELINES[algo](env_id, seed=seed, device=device, **hyperparameters)
    agent.learn(total_timesteps, eval_env=env_id, eval_freq=..., n_eval_episodes=...,
                eval_log_path=run_dir, callback=checkpoint_callback)   # eval.csv, best_model.zip
    agent.save(run_dir / "final_model.zip"); BaselineAgent.load(path)  # any baseline

Budgets are in PAMDP steps (``total_timesteps``) and/or episodes (``total_episodes``, the
reference's unit: 20000 on both domains, :data:`PUBLISHED_EPISODES`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from pamdp.base import EnvSpec, make_env
from pamdp.baselines.common import BaselineAgent, OffPolicyAgent
from pamdp.baselines.hppo import HPPO, HPPOConfig
from pamdp.baselines.hsac import HybridSAC, HybridSACConfig
from pamdp.baselines.hyperparams import (
    GOAL_PARAMETER_BIAS,
    GOAL_PARAMETER_WEIGHTS,
    PLATFORM_PARAMETER_BIAS,
    PRESETS,
    VANILLA,
)
from pamdp.baselines.paddpg import PADDPG, PADDPGConfig
from pamdp.baselines.pdqn import MPDQN, PDQN, PDQNConfig
from pamdp.baselines.qpamdp import QPAMDP, FourierBasis, QPAMDPConfig

#: The baselines by their runner name (``algo=...``).
BASELINES: dict[str, type[BaselineAgent]] = {
    "pdqn": PDQN,
    "mpdqn": MPDQN,
    "paddpg": PADDPG,
    "qpamdp": QPAMDP,
    "hppo": HPPO,
    "hsac": HybridSAC,
}

#: The reference's training budget (episodes) and evaluation episodes, per environment.
PUBLISHED_EPISODES = {"Platform-v0": 20_000, "Goal-v0": 20_000}


def _env_id(env: EnvSpec | str) -> str:
    if isinstance(env, str):
        return env
    instance = env if hasattr(env, "spec") else make_env(env)
    spec = getattr(instance, "spec", None)
    if spec is None:
        raise ValueError(f"Cannot tell the environment id of {env!r}; pass the id.")
    return spec.id


def published_hyperparameters(
    algo: str, env_id: str, *, domain_specific: bool = True, preset: str = "reference"
) -> dict[str, Any]:
    """The reference (cycraig/MP-DQN) hyperparameters of ``algo`` on ``env_id``, as keyword
    arguments for the baseline class (every configuration field): the configuration's defaults
    updated by the blocks of :mod:`pamdp.baselines.hyperparams`.

    :param algo: ``"pdqn"``, ``"mpdqn"``, ``"paddpg"``, ``"qpamdp"``, ``"hppo"`` or
        ``"hsac"``. On Moving-v0 and Sliding-v0 the published settings of ``"hppo"`` and
        ``"mpdqn"`` are DI-engine's.
    :param env_id: ``"Platform-v0"`` or ``"Goal-v0"`` (and Moving-v0, Sliding-v0 where
        DI-engine publishes settings); any other id gets the configuration defaults (the
        Platform settings without domain-specific pieces).
    :param domain_specific: ``False`` gives the "vanilla" variant: no Goal keeper features
        (``domain_features=False``) and no hand-made initial parameters
        (``initial_parameter_weights=None``, ``initial_parameter_bias=None``; for Q-PAMDP also
        ``parameter_features=None``, i.e. all state variables; H-PPO has only the features to
        lose). Everything else, including the bounds-derived state and parameter scaling and
        Goal's reward scale 1/50, is kept.
    :param preset: ``"reference"`` (cycraig/MP-DQN's run scripts, the default) or ``"sarl"``
        (ttollet/SARL's re-runs of P-DQN and Q-PAMDP, on top of the reference settings: plain
        P-DQN without the prior, γ = 0.95, ...; scaled Q-PAMDP with short alternations).
    :raises ValueError: for an unknown algorithm or preset.
    """
    if algo not in BASELINES:
        raise ValueError(f"Unknown baseline {algo!r}; choose one of {sorted(BASELINES)}.")
    if preset not in PRESETS:
        raise ValueError(f"Unknown preset {preset!r}; choose 'reference' or 'sarl'.")
    tables = PRESETS[preset]
    if algo not in tables[-1]:
        raise ValueError(f"SARL re-ran only {sorted(tables[-1])}, not {algo!r}.")
    config = dataclasses.asdict(BASELINES[algo].config_class())
    for table in tables:
        config.update(table[algo].get("default", {}))
        config.update(table[algo].get(env_id, {}))
    if not domain_specific:
        config.update(VANILLA[algo])
    return config


def make_baseline(
    algo: str,
    env: EnvSpec,
    *,
    seed: int | None = None,
    device: str = "auto",
    domain_specific: bool = True,
    preset: str = "reference",
    verbose: int = 0,
    **overrides: Any,
) -> BaselineAgent:
    """A baseline with the published hyperparameters for ``env`` (by its id), updated by
    ``overrides``: ``BASELINES[algo](env, seed=seed, device=device, **hyperparameters)``."""
    hyperparameters = published_hyperparameters(
        algo, _env_id(env), domain_specific=domain_specific, preset=preset
    )
    hyperparameters.update(overrides)
    return BASELINES[algo](env, seed=seed, device=device, verbose=verbose, **hyperparameters)


def load_baseline(path: str, env: EnvSpec | None = None, *, device: str = "auto") -> BaselineAgent:
    """Load any baseline checkpoint (the class is read from the file)."""
    return BaselineAgent.load(path, env, device=device)


__all__ = [
    "BASELINES",
    "GOAL_PARAMETER_BIAS",
    "GOAL_PARAMETER_WEIGHTS",
    "HPPO",
    "MPDQN",
    "PADDPG",
    "PDQN",
    "PLATFORM_PARAMETER_BIAS",
    "PUBLISHED_EPISODES",
    "QPAMDP",
    "BaselineAgent",
    "FourierBasis",
    "HPPOConfig",
    "HybridSAC",
    "HybridSACConfig",
    "OffPolicyAgent",
    "PADDPGConfig",
    "PDQNConfig",
    "QPAMDPConfig",
    "load_baseline",
    "make_baseline",
    "published_hyperparameters",
]
