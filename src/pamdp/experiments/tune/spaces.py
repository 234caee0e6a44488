"""Search spaces: one small sampler per algorithm (rl-zoo3's ``hyperparams_opt.py`` style) in
:data:`SAMPLERS`, keyed by the algorithm's registered name, and the pairing's own space.

A new algorithm plugs in with one entry: ``SAMPLERS["name"] = sample_name``, where
``sample_name(trial, prefix)`` returns the algorithm's constructor kwargs and names every
parameter it suggests ``f"{prefix}.{name}"`` (``prefix`` is the agent's role).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from optuna.trial import BaseTrial

from pamdp.algos import ROLES, Pair, algorithm_names

#: A search space: ``sampler(trial, prefix) -> constructor kwargs``; every parameter it
#: suggests is named ``f"{prefix}.{name}"``.
Sampler = Callable[[BaseTrial, str], dict[str, Any]]


_GAMMAS = [0.9, 0.95, 0.98, 0.99, 0.995, 0.999]
_NET_ARCHS = {"small": [64, 64], "medium": [256, 256], "large": [400, 300]}


def _gamma(trial: BaseTrial, prefix: str) -> float:
    return trial.suggest_categorical(f"{prefix}.gamma", _GAMMAS)


def _net_arch(trial: BaseTrial, prefix: str, sizes: Sequence[str] = ("small", "medium")) -> list:
    return list(_NET_ARCHS[trial.suggest_categorical(f"{prefix}.net_arch", list(sizes))])


def sample_ppo(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """PPO: rollout length, minibatch size, learning rate, discount, GAE λ, epochs, clipping,
    entropy bonus, gradient clipping and network size."""
    return {
        "n_steps": trial.suggest_categorical(f"{prefix}.n_steps", [256, 512, 1024, 2048]),
        "batch_size": trial.suggest_categorical(f"{prefix}.batch_size", [32, 64, 128, 256]),
        "learning_rate": trial.suggest_float(f"{prefix}.learning_rate", 1e-5, 3e-3, log=True),
        "gamma": _gamma(trial, prefix),
        "gae_lambda": trial.suggest_categorical(
            f"{prefix}.gae_lambda", [0.8, 0.9, 0.95, 0.98, 1.0]
        ),
        "n_epochs": trial.suggest_categorical(f"{prefix}.n_epochs", [1, 5, 10, 20]),
        "clip_range": trial.suggest_categorical(f"{prefix}.clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": trial.suggest_float(f"{prefix}.ent_coef", 1e-8, 0.1, log=True),
        "max_grad_norm": trial.suggest_categorical(f"{prefix}.max_grad_norm", [0.3, 0.5, 1.0, 5.0]),
        "policy_kwargs": {"net_arch": _net_arch(trial, prefix)},
    }


def sample_a2c(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """A2C: rollout length, learning rate, discount, GAE λ, entropy and value coefficients,
    gradient clipping, advantage normalisation and network size."""
    return {
        "n_steps": trial.suggest_categorical(f"{prefix}.n_steps", [5, 8, 16, 32, 64, 128]),
        "learning_rate": trial.suggest_float(f"{prefix}.learning_rate", 1e-5, 3e-3, log=True),
        "gamma": _gamma(trial, prefix),
        "gae_lambda": trial.suggest_categorical(
            f"{prefix}.gae_lambda", [0.8, 0.9, 0.95, 0.98, 1.0]
        ),
        "ent_coef": trial.suggest_float(f"{prefix}.ent_coef", 1e-8, 0.1, log=True),
        "vf_coef": trial.suggest_categorical(f"{prefix}.vf_coef", [0.25, 0.5, 0.75, 1.0]),
        "max_grad_norm": trial.suggest_categorical(f"{prefix}.max_grad_norm", [0.3, 0.5, 1.0, 5.0]),
        "normalize_advantage": trial.suggest_categorical(
            f"{prefix}.normalize_advantage", [False, True]
        ),
        "policy_kwargs": {"net_arch": _net_arch(trial, prefix)},
    }


def _off_policy_common(trial: BaseTrial, prefix: str, batch_sizes: list[int]) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_float(f"{prefix}.learning_rate", 1e-5, 3e-3, log=True),
        "gamma": _gamma(trial, prefix),
        "batch_size": trial.suggest_categorical(f"{prefix}.batch_size", batch_sizes),
        "buffer_size": trial.suggest_categorical(
            f"{prefix}.buffer_size", [10_000, 100_000, 1_000_000]
        ),
        "learning_starts": trial.suggest_categorical(
            f"{prefix}.learning_starts", [0, 100, 1000, 5000]
        ),
    }


def sample_dqn(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """DQN: learning rate, discount, minibatch and buffer size, warm-up, ε schedule, training
    frequency (gradient steps = ``train_freq // subsample_steps``), target updates and network
    size."""
    kwargs = _off_policy_common(trial, prefix, [32, 64, 128, 256])
    train_freq = trial.suggest_categorical(f"{prefix}.train_freq", [1, 4, 8, 16])
    subsample = trial.suggest_categorical(f"{prefix}.subsample_steps", [1, 2, 4, 8])
    kwargs.update(
        {
            "train_freq": train_freq,
            "gradient_steps": max(train_freq // subsample, 1),
            # > 0: SB3's linear schedule divides by it.
            "exploration_fraction": trial.suggest_float(
                f"{prefix}.exploration_fraction", 0.05, 0.5
            ),
            "exploration_final_eps": trial.suggest_float(
                f"{prefix}.exploration_final_eps", 0.0, 0.2
            ),
            "target_update_interval": trial.suggest_categorical(
                f"{prefix}.target_update_interval", [100, 500, 1000, 5000, 10_000]
            ),
            "policy_kwargs": {"net_arch": _net_arch(trial, prefix)},
        }
    )
    return kwargs


def sample_qrdqn(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """QR-DQN (sb3-contrib): DQN's space plus the number of quantiles."""
    kwargs = sample_dqn(trial, prefix)
    kwargs["policy_kwargs"]["n_quantiles"] = trial.suggest_categorical(
        f"{prefix}.n_quantiles", [25, 50, 100, 200]
    )
    return kwargs


def _actor_critic_common(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    kwargs = _off_policy_common(trial, prefix, [64, 128, 256, 512])
    train_freq = trial.suggest_categorical(f"{prefix}.train_freq", [1, 4, 8, 16, 32])
    kwargs.update(
        {
            "train_freq": train_freq,
            "gradient_steps": train_freq,
            "tau": trial.suggest_categorical(f"{prefix}.tau", [0.001, 0.005, 0.01, 0.02, 0.05]),
        }
    )
    return kwargs


def sample_sac(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """SAC: learning rate, discount, minibatch and buffer size, warm-up, training frequency
    (one gradient step per environment step), Polyak τ, entropy coefficient and network size."""
    kwargs = _actor_critic_common(trial, prefix)
    ent_coef = trial.suggest_categorical(
        f"{prefix}.ent_coef", ["auto", "auto_0.1", "0.01", "0.001"]
    )
    kwargs["ent_coef"] = ent_coef if ent_coef.startswith("auto") else float(ent_coef)
    kwargs["policy_kwargs"] = {"net_arch": _net_arch(trial, prefix, ("small", "medium", "large"))}
    return kwargs


def sample_tqc(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """TQC (sb3-contrib): SAC's space plus the number of dropped top quantiles."""
    kwargs = sample_sac(trial, prefix)
    kwargs["top_quantiles_to_drop_per_net"] = trial.suggest_categorical(
        f"{prefix}.top_quantiles_to_drop_per_net", [0, 1, 2, 3, 5]
    )
    return kwargs


def sample_action_noise(trial: BaseTrial, prefix: str) -> str | None:
    """The exploration noise of a deterministic actor (TD3, DDPG): none (SB3's default, which
    leaves exploration to the random warm-up and the partner) or Gaussian noise of standard
    deviation 0.1 (the value SB3's examples use), 0.2 or 0.3, written as a preset holds it
    (``normal_<sigma>``, :func:`pamdp.presets.action_noise`)."""
    return trial.suggest_categorical(
        f"{prefix}.action_noise", [None, "normal_0.1", "normal_0.2", "normal_0.3"]
    )


def sample_td3(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """TD3: the actor-critic space plus the policy delay, the target smoothing noise and the
    exploration noise (:func:`sample_action_noise`)."""
    kwargs = _actor_critic_common(trial, prefix)
    kwargs["action_noise"] = sample_action_noise(trial, prefix)
    kwargs["policy_delay"] = trial.suggest_categorical(f"{prefix}.policy_delay", [1, 2, 3])
    kwargs["target_policy_noise"] = trial.suggest_categorical(
        f"{prefix}.target_policy_noise", [0.1, 0.2, 0.3]
    )
    kwargs["policy_kwargs"] = {"net_arch": _net_arch(trial, prefix, ("small", "medium", "large"))}
    return kwargs


def sample_ddpg(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """DDPG: the actor-critic space and the exploration noise (:func:`sample_action_noise`)."""
    kwargs = _actor_critic_common(trial, prefix)
    kwargs["action_noise"] = sample_action_noise(trial, prefix)
    kwargs["policy_kwargs"] = {"net_arch": _net_arch(trial, prefix, ("small", "medium", "large"))}
    return kwargs


#: Search space of each algorithm, by its registered name (:data:`pamdp.algos.ALGOS`).
SAMPLERS: dict[str, Sampler] = {
    "ppo": sample_ppo,
    "a2c": sample_a2c,
    "dqn": sample_dqn,
    "qrdqn": sample_qrdqn,
    "sac": sample_sac,
    "tqc": sample_tqc,
    "td3": sample_td3,
    "ddpg": sample_ddpg,
}


def sample_hppo(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """H-PPO (:class:`pamdp.baselines.HPPO`): PPO's space, its network size as the actor's and
    the critic's hidden layers."""
    kwargs = sample_ppo(trial, prefix)
    layers = kwargs.pop("policy_kwargs")["net_arch"]
    return {**kwargs, "policy_layers": layers, "value_layers": list(layers)}


def sample_hsac(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """Hybrid SAC (:class:`pamdp.baselines.HybridSAC`): the learning rates of the critics, the
    actor and the temperatures, discount, minibatch and buffer size, warm-up, target updates,
    the two entropy targets and the network size."""
    return {
        "lr_q": trial.suggest_float(f"{prefix}.lr_q", 1e-5, 3e-3, log=True),
        "lr_policy": trial.suggest_float(f"{prefix}.lr_policy", 1e-5, 3e-3, log=True),
        "lr_temperature": trial.suggest_float(f"{prefix}.lr_temperature", 1e-5, 3e-3, log=True),
        "gamma": _gamma(trial, prefix),
        "batch_size": trial.suggest_categorical(f"{prefix}.batch_size", [64, 128, 256]),
        "replay_capacity": trial.suggest_categorical(
            f"{prefix}.replay_capacity", [10_000, 100_000, 1_000_000]
        ),
        "learning_starts": trial.suggest_categorical(
            f"{prefix}.learning_starts", [256, 1000, 5000]
        ),
        "tau": trial.suggest_categorical(f"{prefix}.tau", [0.005, 0.02, 0.1]),
        "target_entropy_discrete": trial.suggest_float(
            f"{prefix}.target_entropy_discrete", 0.05, 0.5
        ),
        "target_entropy_continuous": trial.suggest_float(
            f"{prefix}.target_entropy_continuous", -2.0, 0.0
        ),
        "hidden_layers": {"small": [128], "medium": [256, 256], "large": [400, 300]}[
            trial.suggest_categorical(f"{prefix}.net_arch", ["small", "medium", "large"])
        ],
    }


#: Search space of each baseline that ``pamdp tune --algo NAME`` tunes, by its name
#: (:data:`pamdp.experiments.methods.METHODS`); the other baselines keep their published
#: settings.
BASELINE_SAMPLERS: dict[str, Sampler] = {"hppo": sample_hppo, "hsac": sample_hsac}


def sample_hybrid(trial: BaseTrial, prefix: str = "hybrid") -> dict[str, Any]:
    """The pairing's :class:`~pamdp.HybridPolicy` kwargs.

    ``{prefix}.discrete_turn`` is the discrete agent's turn (PAMDP steps) and
    ``{prefix}.continuous_share`` the continuous agent's turn as a multiple of it, together
    ``turn_steps``; ``{prefix}.partner_exploration`` and ``{prefix}.partner_epsilon`` are
    passed through.
    """
    discrete_turn = trial.suggest_categorical(f"{prefix}.discrete_turn", [512, 1024, 2048])
    share = trial.suggest_categorical(f"{prefix}.continuous_share", [1, 2, 3])
    exploration = trial.suggest_categorical(f"{prefix}.partner_exploration", ["discrete", "both"])
    epsilon = trial.suggest_float(f"{prefix}.partner_epsilon", 0.0, 0.3, step=0.05)
    return {
        "turn_steps": [discrete_turn, discrete_turn * share],
        "partner_exploration": exploration,
        "partner_epsilon": round(epsilon, 4),
    }


def sample_hyperparams(trial: BaseTrial, pair: str) -> dict[str, dict[str, Any]]:
    """All kwargs of one trial: ``{"hybrid": ..., "discrete": ..., "continuous": ...}`` for a
    pair, ``{"algo": ...}`` (the baseline's constructor kwargs) for a baseline.

    With ``optuna.trial.FixedTrial(params)`` this rebuilds the kwargs of a finished trial.
    """
    if is_baseline(pair):
        return {"algo": BASELINE_SAMPLERS[pair](trial, "algo")}
    discrete, continuous = parse_pair(pair)
    return {
        "hybrid": sample_hybrid(trial, "hybrid"),
        "discrete": SAMPLERS[discrete](trial, "discrete"),
        "continuous": SAMPLERS[continuous](trial, "continuous"),
    }


def is_baseline(tuned: str) -> bool:
    """Whether a study tunes the baseline ``tuned`` (``"hppo"``) rather than a pair."""
    return tuned in BASELINE_SAMPLERS


def check_tuned(tuned: str) -> str:
    """What a study tunes, checked: a pair's id (:func:`parse_pair`) or the name of a baseline
    with a search space.

    :raises ValueError: for anything else, naming what can be tuned.
    """
    name = str(tuned).strip().lower()
    if is_baseline(name):
        return name
    if "-" not in name:
        raise ValueError(
            f"{tuned!r} is neither a pair (DISCRETE-CONTINUOUS, e.g. ppo-sac) nor a baseline "
            f"with a search space ({', '.join(BASELINE_SAMPLERS)})."
        )
    return parse_pair(name).id


def parse_pair(pair: str) -> Pair:
    """``"ppo-sac"`` -> ``Pair("ppo", "sac")`` (:meth:`pamdp.algos.Pair.parse`), checking
    that both halves have a search space.

    :raises ValueError: for a malformed pair, an unknown name, one that cannot play its half
        (e.g. SAC as the discrete agent), or an algorithm without a search space.
    """
    parsed = Pair.parse(pair)
    for role in ROLES:
        name = parsed.half(role)
        if name not in SAMPLERS:
            allowed = [n for n in algorithm_names(role) if n in SAMPLERS]
            raise ValueError(
                f"No search space for algorithm {name!r}; the {role} half can be one of "
                f"{', '.join(allowed)}."
            )
    return parsed
