"""The published hyperparameters of the baselines, as data.

rl-zoo3's layout: per baseline, a ``"default"`` block and one block per environment id, merged
in that order over the configuration dataclass's defaults (which are the reference's Platform
settings without the domain-specific pieces). :func:`pamdp.baselines.published_hyperparameters`
looks them up; a new baseline adds its blocks here.

- :data:`REFERENCE`: cycraig/MP-DQN's run scripts (Bester, James & Konidaris 2019), the
  reference implementation of P-DQN, MP-DQN and PA-DDPG, and of Masson's Q-PAMDP;
- :data:`SARL`: ttollet/SARL's re-runs of P-DQN and Q-PAMDP (the source of the seed paper's
  numbers), applied over :data:`REFERENCE`; episodes are capped at 500 decisions;
- :data:`VANILLA`: what ``domain_specific=False`` removes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pamdp.wrappers.goal_features import GOAL_PARAMETER_BIAS, GOAL_PARAMETER_WEIGHTS

#: baseline -> block (``"default"`` or an environment id) -> keyword arguments.
Table = dict[str, dict[str, dict[str, Any]]]

# --- the frozen initial-parameter priors, in scaled units -----------------------------------
#: Platform: W = 0, b = the native (3, 10, 400) mapped from [0, (30, 720, 430)] to [-1, 1].
PLATFORM_PARAMETER_BIAS = (3.0 / 15.0 - 1.0, 10.0 / 360.0 - 1.0, 400.0 / 215.0 - 1.0)
# Goal's (Masson's hand-coded kick-to rule) lives beside Goal's features, which it reads:
# pamdp.wrappers.goal_features.GOAL_PARAMETER_WEIGHTS and GOAL_PARAMETER_BIAS.

#: Q-PAMDP's initial W in native units (Masson's code, as run by cycraig/MP-DQN), per action.
QPAMDP_PLATFORM_WEIGHTS = tuple(((b,) + (0.0,) * 9,) for b in (3.0, 10.0, 400.0))
QPAMDP_GOAL_WEIGHTS = (
    ((2.5, 1.0, 0.0, 50.0 / 40.0, 0.0), (0.0, 0.0, 1.0 - 5.0 / 30.0, 0.0, 50.0 / 30.0)),
    ((14.02 / 2 - 1.0, 0.0),),
    ((-(14.02 / 2 - 1.0), 0.0),),
)

# --- what the deep agents share per domain ---------------------------------------------------
_DEEP_PLATFORM: dict[str, Any] = {"initial_parameter_bias": PLATFORM_PARAMETER_BIAS}
_DEEP_GOAL: dict[str, Any] = {
    "domain_features": True,
    "initial_parameter_weights": GOAL_PARAMETER_WEIGHTS,
    "initial_parameter_bias": GOAL_PARAMETER_BIAS,
    "reward_scale": 1.0 / 50.0,
    "max_episode_steps": 150,
}
_PDQN_GOAL: dict[str, Any] = {
    "gamma": 0.95,
    "replay_capacity": 20_000,
    "learning_starts": 128,
    "lr_parameters": 1e-5,
    "clip_grad": 1.0,
    "hidden_layers": (256,),
    "q_output_std": 1e-5,
    "parameter_output_std": 1e-5,
}

#: DI-engine's MP-DQN configuration for gym-hybrid (opendilab/DI-engine,
#: dizoo/gym_hybrid/config/gym_hybrid_mpdqn_config.py; env_id Moving-v0, its comment names
#: Sliding-v0 too; stop_value 1.8), mapped onto the reference's MP-DQN: discount 0.99,
#: batch_size 320, both learning rates 3e-4, target_theta 0.001 for both target networks, a
#: replay of 1e6, ε from 1 to 0.1 with exponential decay over 1e5 steps, Gaussian noise of
#: σ 0.1 on the parameters in [-1, 1] (an OU process with θ = 1), raw observations, and
#: DI-engine's [128, 128, 64] encoder width as the hidden layers of both networks.
#: update_per_collect 500 after every n_sample 3200 with update_circle 10 alternates the two
#: networks in blocks of five, so each gets 250 updates per 3,200 steps: here ``train_freq``
#: 3200 and ``gradient_steps`` 250, both networks at each. Not carried over: DI-engine's
#: separate state encoders, dueling Q head and tanh parameter head, and its loss for the
#: parameters (the sum of the K Q-values; the reference's inverting gradients are kept).
_MPDQN_DI_ENGINE_GYM_HYBRID: dict[str, Any] = {
    "gamma": 0.99,
    "batch_size": 320,
    "replay_capacity": 1_000_000,
    "train_freq": 3200,
    "gradient_steps": 250,
    "lr_q": 3e-4,
    "lr_parameters": 3e-4,
    "tau_q": 0.001,
    "tau_parameters": 0.001,
    "hidden_layers": (128, 128, 64),
    "epsilon_final": 0.1,
    "epsilon_decay_steps": 100_000,
    "ou_theta": 1.0,
    "ou_sigma": 0.1,
    "scale_state": False,
}

#: The reference settings (the dataclass defaults are their Platform settings).
REFERENCE: Table = {
    "pdqn": {
        "default": {"multipass": False},
        "Platform-v0": _DEEP_PLATFORM,
        "Goal-v0": {**_DEEP_GOAL, **_PDQN_GOAL},
    },
    "mpdqn": {
        "default": {"multipass": True},
        "Platform-v0": _DEEP_PLATFORM,
        "Goal-v0": {**_DEEP_GOAL, **_PDQN_GOAL},
        "Moving-v0": _MPDQN_DI_ENGINE_GYM_HYBRID,
        "Sliding-v0": _MPDQN_DI_ENGINE_GYM_HYBRID,
    },
    "paddpg": {
        "Platform-v0": _DEEP_PLATFORM,
        "Goal-v0": {
            **_DEEP_GOAL,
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
    },
    "qpamdp": {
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
    },
    # nisheeth-golakiya/hybrid-sac (hybrid_sac_platform.py, hybrid_sac_goal.py and the README's
    # training commands), the public reimplementation of Delalleau et al. (2019); the
    # HybridSACConfig defaults are its Platform settings (learning_starts 1000 as in the
    # README's Platform command). The paper gives no per-domain hyperparameters.
    "hsac": {
        "Platform-v0": {},
        "Goal-v0": {
            "gamma": 0.95,
            "replay_capacity": 20_000,
            "learning_starts": 257,
            "hidden_layers": (256,),
            "log_std_min": -5.0,
            "target_entropy_discrete": 0.1498,
            "target_entropy_continuous": -0.99,
            "domain_features": True,
            "reward_scale": 1.0 / 50.0,
            "max_episode_steps": 150,
        },
    },
}

#: ttollet/SARL's re-run settings, over :data:`REFERENCE`.
SARL: Table = {
    "pdqn": {
        "default": {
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
        "default": {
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

# --- H-PPO ----------------------------------------------------------------------------------
#: DI-engine's H-PPO configuration for gym-hybrid (opendilab/DI-engine,
#: dizoo/gym_hybrid/config/gym_hybrid_hppo_config.py; its env_id comment names both Moving-v0
#: and Sliding-v0; stop_value 1.8): learning_rate 3e-4, n_sample 3200 per collection (8 envs;
#: here one env, n_steps 3200), batch_size 320, epoch_per_collect 10, clip_ratio 0.2,
#: entropy_weight 0.03, value_weight 0.5, discount 0.99, gae_lambda 0.95, adv_norm, a shared
#: encoder [256, 128, 64, 64] then 64-unit actor and critic heads (DI-engine's default head
#: width, ReLU), sigma_type 'fixed' at 0.3, bound_type 'tanh', raw observations (no scaling),
#: act_scale (parameters in [-1, 1]). Not carried over: value_norm and recompute_adv (SB3's
#: PPO has neither) and DI-engine's separate hidden layer per actor head.
_HPPO_DI_ENGINE_GYM_HYBRID: dict[str, Any] = {
    "learning_rate": 3e-4,
    "n_steps": 3200,
    "batch_size": 320,
    "n_epochs": 10,
    "clip_range": 0.2,
    "ent_coef": 0.03,
    "vf_coef": 0.5,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "normalize_advantage": True,
    "shared_layers": (256, 128, 64, 64),
    "policy_layers": (64,),
    "value_layers": (64,),
    "activation": "relu",
    "log_std_init": float(np.log(0.3)),
    "learn_std": False,
    "scale_state": False,
}
#: H-PPO: SB3's PPO defaults (the configuration's defaults) where nothing is published; Goal
#: gets the wrapper stack every deep baseline has there (features, reward / 50, cap 150).
HPPO_TABLE: dict[str, dict[str, Any]] = {
    "default": {},
    "Moving-v0": _HPPO_DI_ENGINE_GYM_HYBRID,
    "Sliding-v0": _HPPO_DI_ENGINE_GYM_HYBRID,
    "Goal-v0": {"domain_features": True, "reward_scale": 1.0 / 50.0, "max_episode_steps": 150},
}
REFERENCE["hppo"] = HPPO_TABLE

#: The pieces that ``domain_specific=False`` removes, per baseline.
VANILLA: dict[str, dict[str, Any]] = {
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
    "hsac": {"domain_features": False},
}
VANILLA["mpdqn"] = VANILLA["paddpg"] = VANILLA["pdqn"]
VANILLA["hppo"] = {"domain_features": False}

#: The hyperparameter sets ``published_hyperparameters(preset=...)`` knows, each applied over
#: the ones before it.
PRESETS: dict[str, tuple[Table, ...]] = {"reference": (REFERENCE,), "sarl": (REFERENCE, SARL)}
