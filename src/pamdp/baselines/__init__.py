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

import numpy as np

from pamdp.base import EnvSpec, make_env
from pamdp.baselines.common import BaselineAgent, OffPolicyAgent
from pamdp.baselines.paddpg import PADDPG, PADDPGConfig
from pamdp.baselines.pdqn import MPDQN, PDQN, PDQNConfig
from pamdp.baselines.qpamdp import QPAMDP, FourierBasis, QPAMDPConfig

#: The baselines by their runner name (``algo=...``).
BASELINES: dict[str, type[BaselineAgent]] = {
    "pdqn": PDQN,
    "mpdqn": MPDQN,
    "paddpg": PADDPG,
    "qpamdp": QPAMDP,
}

#: The reference's training budget (episodes) and evaluation episodes, per environment.
PUBLISHED_EPISODES = {"Platform-v0": 20_000, "Goal-v0": 20_000}

# --- the frozen initial-parameter priors (baseline spec §1), in scaled units ----------------
#: Platform: W = 0, b = the native (3, 10, 400) mapped from [0, (30, 720, 430)] to [-1, 1].
PLATFORM_PARAMETER_BIAS = (3.0 / 15.0 - 1.0, 10.0 / 360.0 - 1.0, 400.0 / 215.0 - 1.0)
_SHOOT = (14.02 / 2 - 1.0) / (14.02 / 2)  # ±6.01 of ±7.01: 0.857346647646...


def _goal_parameter_weights() -> tuple[tuple[float, ...], ...]:
    """Goal's 4×17 prior: Masson's hand-coded kick-to rule in scaled units."""
    w = np.zeros((4, 17))
    w[0, 10], w[0, 14] = 0.5, 0.0625  # kick-to x ← ball x, keeper→ball dx
    w[1, 11], w[1, 15] = 5.0 / 6.0, 1.0 / 9.0  # kick-to y ← ball y, dy (no effect, see Goal-v0)
    return tuple(tuple(float(v) for v in row) for row in w)


GOAL_PARAMETER_WEIGHTS = _goal_parameter_weights()
GOAL_PARAMETER_BIAS = (-0.375, 0.0, _SHOOT, -_SHOOT)

#: Q-PAMDP's initial W in native units (Table C), per action.
QPAMDP_PLATFORM_WEIGHTS = tuple(((b,) + (0.0,) * 9,) for b in (3.0, 10.0, 400.0))
QPAMDP_GOAL_WEIGHTS = (
    ((2.5, 1.0, 0.0, 50.0 / 40.0, 0.0), (0.0, 0.0, 1.0 - 5.0 / 30.0, 0.0, 50.0 / 30.0)),
    ((14.02 / 2 - 1.0, 0.0),),
    ((-(14.02 / 2 - 1.0), 0.0),),
)

_DEEP_DOMAIN = {
    "Platform-v0": {"initial_parameter_bias": PLATFORM_PARAMETER_BIAS},
    "Goal-v0": {
        "domain_features": True,
        "initial_parameter_weights": GOAL_PARAMETER_WEIGHTS,
        "initial_parameter_bias": GOAL_PARAMETER_BIAS,
        "reward_scale": 1.0 / 50.0,
        "max_episode_steps": 150,
    },
}

_PDQN = {  # Table A
    "Platform-v0": {},  # the dataclass defaults are the Platform settings
    "Goal-v0": {
        "gamma": 0.95,
        "replay_capacity": 20_000,
        "learning_starts": 128,
        "lr_parameters": 1e-5,
        "clip_grad": 1.0,
        "hidden_layers": (256,),
        "q_output_std": 1e-5,
        "parameter_output_std": 1e-5,
    },
}

_PADDPG = {  # Table B
    "Platform-v0": {},
    "Goal-v0": {
        "gamma": 0.95,
        "batch_size": 128,
        "replay_capacity": 20_000,
        "lr_critic": 1e-6,
        "lr_actor": 1e-7,
        "tau_actor": 1e-4,
        "clip_grad": 1.0,
        "hidden_layers": (128, 64),
        "actor_output_std": 1e-2,
    },
}

_QPAMDP = {  # Table C
    "Platform-v0": {
        "basis_dims": (0, 1, 2, 3),
        "exploration": (0.1, 0.1, 0.01),
        "initial_parameter_weights": QPAMDP_PLATFORM_WEIGHTS,
    },
    "Goal-v0": {
        "sarsa_alpha": 0.01,
        "adaptive_alpha": False,
        "gamma": 0.9,
        "frame_discount": False,
        "trace_decay": 0.1,
        "cooling": 1.0,
        "basis_dims": (0, 1, 2, 5, 6, 9, 10, 11),
        "basis_max_nonzero": 2,
        "shrink_includes_pi": True,
        "parameter_features": ((10, 11, 14, 15), (16,), (16,)),
        "exploration": (0.01, 0.01, 0.01),
        "initial_parameter_weights": QPAMDP_GOAL_WEIGHTS,
        "enac_alpha": 0.1,
        "normalize_gradient": True,
        "baseline_state_index": 1,
        "baseline_order": 2,
        "initial_episodes": 4000,
        "parameter_updates": 1000,
        "relearn_episodes": 2000,
        "domain_features": True,
        "max_episode_steps": 150,
    },
}

#: ttollet/SARL's re-run settings (baseline spec §7), the source of the seed paper's P-DQN and
#: Q-PAMDP numbers; episodes are capped at 500 decisions.
_SARL = {
    "pdqn": {
        "common": {
            "gamma": 0.95,
            "clip_grad": 1.0,
            "replay_capacity": 20_000,
            "learning_starts": 128,
            "lr_q": 1e-3,
            "lr_parameters": 1e-5,
            "tau_q": 0.1,
            "tau_parameters": 0.001,
            "max_episode_steps": 500,
            "initial_parameter_weights": None,  # the prior is commented out in SARL
            "initial_parameter_bias": None,
        },
        "Platform-v0": {
            "batch_size": 64,
            "hidden_layers": (128,),
            "parameter_output_std": 1e-4,
            "epsilon_final": 0.01,
        },
        "Goal-v0": {
            "batch_size": 128,
            "hidden_layers": (256,),
            "q_output_std": 1e-5,
            "parameter_output_std": 1e-5,
            "epsilon_final": 0.10,
            "reward_scale": 1.0 / 50.0,
            "domain_features": True,
        },
    },
    "qpamdp": {
        "common": {
            "scale_state": True,
            "scale_parameters": True,
            "exploration": (1e-4,) * 3,
            "max_episode_steps": 500,
        },
        "Platform-v0": {
            "initial_episodes": 100,
            "parameter_updates": 10,
            "rollouts": 40,
            "relearn_episodes": 50,
            "enac_alpha": 0.01,
            "sarsa_alpha": 0.1,
            "cooling": 0.996,
            "initial_parameter_weights": tuple(
                ((b,) + (0.0,) * 9,) for b in PLATFORM_PARAMETER_BIAS
            ),
        },
        "Goal-v0": {
            "initial_episodes": 1000,
            "parameter_updates": 100,
            "rollouts": 40,
            "relearn_episodes": 2000,
            "enac_alpha": 0.06,
            "normalize_gradient": True,
            "parameter_features": ((10, 11, 14, 15), (16, 0, 0, 0), (16, 0, 0, 0)),
            "initial_parameter_weights": None,  # defined but never applied in SARL
        },
    },
}

#: The pieces that ``domain_specific=False`` removes, per algorithm.
_VANILLA = {
    "pdqn": {
        "domain_features": False,
        "initial_parameter_weights": None,
        "initial_parameter_bias": None,
    },
    "qpamdp": {
        "domain_features": False,
        "initial_parameter_weights": None,
        "parameter_features": None,
    },
}
_VANILLA["mpdqn"] = _VANILLA["paddpg"] = _VANILLA["pdqn"]

_CONFIGS = {"pdqn": PDQNConfig, "mpdqn": PDQNConfig, "paddpg": PADDPGConfig, "qpamdp": QPAMDPConfig}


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
    arguments for the baseline class (every configuration field).

    :param algo: ``"pdqn"``, ``"mpdqn"``, ``"paddpg"`` or ``"qpamdp"``.
    :param env_id: ``"Platform-v0"`` or ``"Goal-v0"``; any other id gets the configuration
        defaults (the Platform settings without domain-specific pieces).
    :param domain_specific: ``False`` gives the "vanilla" variant: no Goal keeper features
        (``domain_features=False``) and no hand-made initial parameters
        (``initial_parameter_weights=None``, ``initial_parameter_bias=None``; for Q-PAMDP also
        ``parameter_features=None``, i.e. all state variables). Everything else, including the
        bounds-derived state and parameter scaling and Goal's reward scale 1/50, is kept.
    :param preset: ``"reference"`` (cycraig/MP-DQN's run scripts, the default) or ``"sarl"``
        (ttollet/SARL's re-runs of P-DQN and Q-PAMDP, on top of the reference settings: plain
        P-DQN without the prior, γ = 0.95, ...; scaled Q-PAMDP with short alternations).
    :raises ValueError: for an unknown algorithm or preset.
    """
    if algo not in BASELINES:
        raise ValueError(f"Unknown baseline {algo!r}; choose one of {sorted(BASELINES)}.")
    if preset not in ("reference", "sarl"):
        raise ValueError(f"Unknown preset {preset!r}; choose 'reference' or 'sarl'.")
    if preset == "sarl" and algo not in _SARL:
        raise ValueError(f"SARL re-ran only {sorted(_SARL)}, not {algo!r}.")
    config = dataclasses.asdict(_CONFIGS[algo]())
    if algo in ("pdqn", "mpdqn"):
        config.update(_DEEP_DOMAIN.get(env_id, {}))
        config.update(_PDQN.get(env_id, {}))
        config["multipass"] = algo == "mpdqn"
    elif algo == "paddpg":
        config.update(_DEEP_DOMAIN.get(env_id, {}))
        config.update(_PADDPG.get(env_id, {}))
    else:
        config.update(_QPAMDP.get(env_id, {}))
    if preset == "sarl":
        config.update(_SARL[algo]["common"])
        config.update(_SARL[algo].get(env_id, {}))
    if not domain_specific:
        config.update(_VANILLA[algo])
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
    "MPDQN",
    "PADDPG",
    "PDQN",
    "PLATFORM_PARAMETER_BIAS",
    "PUBLISHED_EPISODES",
    "QPAMDP",
    "BaselineAgent",
    "FourierBasis",
    "OffPolicyAgent",
    "PADDPGConfig",
    "PDQNConfig",
    "QPAMDPConfig",
    "load_baseline",
    "make_baseline",
    "published_hyperparameters",
]
