"""The settings of a study (:class:`Settings`) and their validation (:func:`make_settings`)."""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import optuna

import pamdp  # noqa: F401  (registers the benchmark environments)
from pamdp.checks import positive_int
from pamdp.experiments.tune.spaces import check_tuned, is_baseline
from pamdp.save_util import import_object

METRICS = ("auto", "success_rate", "mean_return")
PRUNERS = ("median", "none")
#: How a trial's per-seed values become its objective (:func:`pamdp.experiments.tune.objective.
#: aggregate`); the first is the default.
AGGREGATES = ("worst", "mean-std", "mean")
#: Study settings that must not change when a study is resumed: they define the objective.
STUDY_KEYS = (
    "env_id", "env_wrapper", "reward_scale", "pair", "budget", "n_seeds", "aggregate", "metric",
    "eval_freq", "n_eval_episodes", "params",
)
#: What a study made before a setting existed used instead (its objective was the mean, and it
#: sampled the whole space).
LEGACY_STUDY_VALUES = {"aggregate": "mean", "params": []}


@dataclass(frozen=True)
class Settings:
    """Everything a worker process needs (picklable, for ``spawn``)."""

    env_id: str
    env_wrapper: str | None
    reward_scale: float
    #: what the study tunes: a pair (``"ppo-sac"``) or a baseline (``"hppo"``)
    pair: str
    budget: int
    #: the only parameters the study samples, the rest being the preset block's
    #: (:mod:`pamdp.experiments.tune.around`); empty: the whole space
    params: list[str]
    n_trials: int
    n_seeds: int
    aggregate: str
    eval_freq: int
    n_eval_episodes: int
    metric: str
    storage: Any
    study_name: str
    timeout: float | None
    sampler_seed: int | None
    n_startup_trials: int
    pruner: str
    warmup_fraction: float
    heartbeat_interval: int
    grace_period: int
    max_retry: int | None
    device: str
    log_level: int  # Optuna's verbosity, for the worker processes

    @property
    def seeds(self) -> list[int]:
        """The seeds every trial trains on."""
        return list(range(self.n_seeds))

    def study_attrs(self) -> dict[str, Any]:
        """What the study records about itself: :data:`STUDY_KEYS` and the seeds."""
        values = asdict(self)
        return {**{key: values[key] for key in STUDY_KEYS}, "seeds": self.seeds}


def _positive_number(name: str, value: Any) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name} must be a positive number, got {value!r}.")
    return float(value)


def _non_negative_int(name: str, value: Any) -> int:
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and value == 0:
        return 0
    try:
        return positive_int(name, value)
    except ValueError:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}.") from None


def _reports_success(env_id: str, max_steps: int = 10_000) -> bool | None:
    """Whether ``env_id``'s episodes end with an ``is_success`` info (one random episode);
    ``None`` if no episode ended within ``max_steps``."""
    try:
        env = gym.make(env_id)
    except gym.error.Error as e:
        raise ValueError(f"Unknown environment {env_id!r}: {e}") from e
    try:
        env.action_space.seed(0)
        env.reset(seed=0)
        for _ in range(max_steps):
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            if terminated or truncated:
                return "is_success" in info
        return None
    finally:
        env.close()


def resolve_metric(env_id: str, metric: str) -> str:
    """``metric``, with ``"auto"`` resolved for ``env_id``.

    :raises ValueError: for an unknown metric or environment, or a success rate the
        environment does not report.
    """
    if metric not in METRICS:
        raise ValueError(f"Unknown metric {metric!r}; choose from {', '.join(METRICS)}.")
    reports = _reports_success(env_id)
    if metric == "success_rate" and reports is False:
        raise ValueError(
            f"{env_id} does not report is_success, so its success rate is undefined; "
            "use --metric mean_return."
        )
    if metric == "auto":
        return "success_rate" if reports else "mean_return"
    return metric



def make_settings(env_id: str, pair: str, **kw: Any) -> Settings:
    """Check the arguments of :func:`pamdp.experiments.tune.tune` and make its settings.

    :raises ValueError: naming the first bad argument.
    """
    pair = check_tuned(pair)
    for name in ("budget", "n_trials", "n_seeds", "n_eval_episodes", "n_jobs"):
        positive_int(name, kw[name])
    positive_int("heartbeat_interval", kw["heartbeat_interval"])
    _non_negative_int("n_startup_trials", kw["n_startup_trials"])
    if kw["max_retry"] is not None:
        _non_negative_int("max_retry", kw["max_retry"])
    eval_freq = positive_int("eval_freq", kw["eval_freq"] or max(1, kw["budget"] // 10))
    if kw["timeout"] is not None:
        _positive_number("timeout", kw["timeout"])
    if kw["grace_period"] is not None:
        positive_int("grace_period", kw["grace_period"])
    if kw["pruner"] not in PRUNERS:
        raise ValueError(f"Unknown pruner {kw['pruner']!r}; choose from {', '.join(PRUNERS)}.")
    aggregate = kw.get("aggregate", AGGREGATES[0])
    if aggregate not in AGGREGATES:
        raise ValueError(
            f"Unknown aggregate {aggregate!r}; choose from {', '.join(AGGREGATES)}."
        )
    if not 0 <= kw["warmup_fraction"] <= 1:
        raise ValueError(f"warmup_fraction must be in [0, 1], got {kw['warmup_fraction']!r}.")
    storage = kw["storage"]
    if kw["n_jobs"] > 1 and not isinstance(storage, str | os.PathLike):
        raise ValueError("n_jobs > 1 needs a storage the processes can share: a file or URL.")
    if isinstance(storage, os.PathLike):
        storage = os.fspath(storage)
    if isinstance(storage, str) and "://" not in storage:
        storage = str(Path(storage).absolute())  # workers may run elsewhere (cwd)
    metric = resolve_metric(env_id, kw["metric"])
    wrapper = kw.get("env_wrapper")
    if wrapper is not None:
        import_object(wrapper)  # a clear ValueError now rather than one in every trial
    reward_scale = _positive_number("reward_scale", kw.get("reward_scale", 1.0))
    if is_baseline(pair) and (wrapper is not None or reward_scale != 1.0):
        raise ValueError(
            f"{pair} sees the environment through its own published settings (scale_state, "
            "domain_features, reward_scale among its kwargs); tune it without env_wrapper and "
            "reward_scale."
        )
    params = list(kw.get("params") or ())
    if params:
        params = _check_around(env_id, pair, params)
    return Settings(
        env_id=env_id,
        env_wrapper=wrapper,
        reward_scale=reward_scale,
        pair=pair,
        budget=int(kw["budget"]),
        params=params,
        n_trials=int(kw["n_trials"]),
        n_seeds=int(kw["n_seeds"]),
        aggregate=aggregate,
        eval_freq=eval_freq,
        n_eval_episodes=int(kw["n_eval_episodes"]),
        metric=metric,
        storage=storage,
        study_name=kw["study_name"] or f"{env_id}-{pair}",
        timeout=kw["timeout"],
        sampler_seed=kw["sampler_seed"],
        n_startup_trials=int(kw["n_startup_trials"]),
        pruner=kw["pruner"],
        warmup_fraction=float(kw["warmup_fraction"]),
        heartbeat_interval=int(kw["heartbeat_interval"]),
        grace_period=int(kw["grace_period"] or 3 * kw["heartbeat_interval"]),
        max_retry=None if kw["max_retry"] is None else int(kw["max_retry"]),
        device=kw["device"],
        log_level=optuna.logging.get_verbosity(),
    )


def _check_around(env_id: str, pair: str, params: list[str]) -> list[str]:
    """``params`` of a study around the preset block, checked."""
    from pamdp.experiments.tune.around import check_params
    from pamdp.experiments.tune.preset import preset_hyperparams

    if is_baseline(pair):
        raise ValueError(
            f"params tunes part of a pair's preset block; {pair} is a baseline, tune its "
            "whole space instead."
        )
    if preset_hyperparams(env_id, pair) is None:
        raise ValueError(
            f"params tunes part of the preset block, and {env_id} has no preset file; tune the "
            "whole space instead."
        )
    return check_params(pair, params)
