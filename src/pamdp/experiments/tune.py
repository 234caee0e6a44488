"""``pamdp tune``: hyperparameter tuning of a :class:`~pamdp.HybridPolicy` pair with Optuna.

Every trial samples the constructor kwargs of both agents (:data:`SAMPLERS`, one search space
per Stable-Baselines3 algorithm, parameter names prefixed by the agent's role, e.g.
``discrete.learning_rate``) and of the pairing itself (:func:`sample_hybrid`), trains the pair
for ``budget`` PAMDP steps with each of ``n_seeds`` seeds, and scores it by the mean over
seeds of the final evaluation's success rate (environments that report ``is_success``, e.g.
Platform and Goal, where it is P(goal)) or mean return. The first seed's periodic evaluations
feed Optuna's pruner, which stops hopeless trials early.

The study lives in a storage that several processes can share:

- a file path: Optuna's journal file (``JournalStorage(JournalFileBackend(path))``), for
  several workers on one machine or on an NFS share;
- an RDB URL (anything with ``://``: ``sqlite:///tune.db``, ``postgresql://...``), for many
  workers on a cluster (Slurm array jobs, Ray tasks) that each run ``pamdp tune`` with the same
  ``--storage`` and ``--study-name``.

Rerunning the command resumes the study: ``n_trials`` is the total for the study, not per run.
A worker that dies mid-trial leaves a ``RUNNING`` trial behind; the next worker that looks
marks it ``FAIL`` and queues a retry with the same hyperparameters. A dead worker is recognised
at once if it ran on the same machine, otherwise when its heartbeat is older than the grace
period (Optuna's own heartbeat for RDB storages; for journal files, which Optuna 5 has no
heartbeat for, a timestamp this module records in the trial).

At the end (or with ``--report-only``) the output directory gets ``best.yaml`` (the best
trial as a preset), ``trials.csv``, ``report.md``, ``history.png`` and ``importance.png``.

Example::

    pamdp tune --env Platform-v0 --pair ppo-sac --budget 100000 --n-trials 50 --n-jobs 2
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import functools
import io
import logging
import math
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import optuna
import yaml
from optuna.exceptions import ExperimentalWarning
from optuna.storages import BaseStorage
from optuna.trial import BaseTrial, FrozenTrial, TrialState

import pamdp  # noqa: F401  (registers the benchmark environments)
from pamdp.evaluation import Evaluation
from pamdp.hybrid.algorithms import algorithm_names
from pamdp.presets import env_factory, preset_file, read_preset_file
from pamdp.save_util import atomic_write_text, import_object

#: A search space: ``sampler(trial, prefix) -> constructor kwargs``; every parameter it
#: suggests is named ``f"{prefix}.{name}"``.
Sampler = Callable[[BaseTrial, str], dict[str, Any]]
METRICS = ("auto", "success_rate", "mean_return")
PRUNERS = ("median", "none")
#: Study settings that must not change when a study is resumed: they define the objective.
_STUDY_KEYS = (
    "env_id", "env_wrapper", "reward_scale", "pair", "budget", "n_seeds", "metric", "eval_freq",
    "n_eval_episodes",
)
_WORKER_ATTR = "pamdp:worker"
_HEARTBEAT_ATTR = "pamdp:heartbeat"
_log = logging.getLogger("pamdp.tune")


# --- search spaces ------------------------------------------------------------------------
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


def sample_td3(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """TD3: the actor-critic space plus the policy delay and the target smoothing noise.

    No exploration noise is sampled: ``action_noise`` is an object, which a preset file cannot
    hold; exploration comes from the random warm-up (``learning_starts``) and the partner.
    """
    kwargs = _actor_critic_common(trial, prefix)
    kwargs["policy_delay"] = trial.suggest_categorical(f"{prefix}.policy_delay", [1, 2, 3])
    kwargs["target_policy_noise"] = trial.suggest_categorical(
        f"{prefix}.target_policy_noise", [0.1, 0.2, 0.3]
    )
    kwargs["policy_kwargs"] = {"net_arch": _net_arch(trial, prefix, ("small", "medium", "large"))}
    return kwargs


def sample_ddpg(trial: BaseTrial, prefix: str) -> dict[str, Any]:
    """DDPG: the actor-critic space (see :func:`sample_td3` about exploration noise)."""
    kwargs = _actor_critic_common(trial, prefix)
    kwargs["policy_kwargs"] = {"net_arch": _net_arch(trial, prefix, ("small", "medium", "large"))}
    return kwargs


#: Search space of each algorithm, by its registered name (:mod:`pamdp.hybrid.algorithms`).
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


def sample_hybrid(trial: BaseTrial, prefix: str = "hybrid") -> dict[str, Any]:
    """The pairing's :class:`~pamdp.HybridPolicy` kwargs.

    ``{prefix}.discrete_turn`` is the discrete agent's turn (PAMDP steps) and
    ``{prefix}.continuous_share`` the continuous agent's turn as a multiple of it, together
    ``cycle_steps``; ``{prefix}.partner_exploration`` and ``{prefix}.partner_epsilon`` are
    passed through.
    """
    discrete_turn = trial.suggest_categorical(f"{prefix}.discrete_turn", [512, 1024, 2048])
    share = trial.suggest_categorical(f"{prefix}.continuous_share", [1, 2, 3])
    exploration = trial.suggest_categorical(f"{prefix}.partner_exploration", ["discrete", "both"])
    epsilon = trial.suggest_float(f"{prefix}.partner_epsilon", 0.0, 0.3, step=0.05)
    return {
        "cycle_steps": [discrete_turn, discrete_turn * share],
        "partner_exploration": exploration,
        "partner_epsilon": round(epsilon, 4),
    }


def sample_hyperparams(trial: BaseTrial, pair: str) -> dict[str, dict[str, Any]]:
    """All kwargs of one trial: ``{"hybrid": ..., "discrete": ..., "continuous": ...}``.

    With ``optuna.trial.FixedTrial(params)`` this rebuilds the kwargs of a finished trial.
    """
    discrete, continuous = parse_pair(pair)
    return {
        "hybrid": sample_hybrid(trial, "hybrid"),
        "discrete": SAMPLERS[discrete](trial, "discrete"),
        "continuous": SAMPLERS[continuous](trial, "continuous"),
    }


def parse_pair(pair: str) -> tuple[str, str]:
    """``"ppo-sac"`` -> ``("ppo", "sac")``, checking both have a search space and can play
    their role.

    :raises ValueError: for a malformed pair, an algorithm without a search space, or one that
        cannot play its half (e.g. SAC as the discrete agent).
    """
    parts = str(pair).lower().split("-")
    if len(parts) != 2 or not all(parts):
        raise ValueError(
            f"--pair must be DISCRETE-CONTINUOUS, e.g. ppo-sac or dqn-td3; got {pair!r}."
        )
    for role, name in zip(("discrete", "continuous"), parts):
        allowed = [n for n in algorithm_names(role) if n in SAMPLERS]
        if name not in SAMPLERS:
            raise ValueError(
                f"No search space for algorithm {name!r}; the {role} half can be one of "
                f"{', '.join(allowed)}."
            )
        if name not in allowed:
            raise ValueError(
                f"{name!r} cannot be the {role} half of the pair (it only acts in "
                f"{'continuous' if role == 'discrete' else 'discrete'} action spaces); choose "
                f"one of {', '.join(allowed)}."
            )
    return parts[0], parts[1]


# --- settings -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Settings:
    """Everything a worker process needs (picklable, for ``spawn``)."""

    env_id: str
    env_wrapper: str | None
    reward_scale: float
    pair: str
    budget: int
    n_trials: int
    n_seeds: int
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

    def study_attrs(self) -> dict[str, Any]:
        values = asdict(self)
        return {key: values[key] for key in _STUDY_KEYS}


def _check_positive(name: str, value: Any, kind: type = int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
        raise ValueError(f"{name} must be a positive number, got {value!r}.")
    if kind is int and int(value) != value:
        raise ValueError(f"{name} must be a positive integer, got {value!r}.")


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


def _resolve_metric(env_id: str, metric: str) -> str:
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


# --- storage, stale trials and retries ----------------------------------------------------
def make_storage(
    storage: str | os.PathLike | BaseStorage | None,
    *,
    heartbeat_interval: int = 60,
    grace_period: int | None = None,
    max_retry: int | None = 2,
) -> BaseStorage | None:
    """The Optuna storage for ``--storage``.

    :param storage: an RDB URL (contains ``://``), a journal file path, a storage, or ``None``
        (in memory).
    :param heartbeat_interval: seconds between heartbeats of a running trial (RDB storages;
        journal files get this module's own heartbeat, see :func:`tune`).
    :param grace_period: seconds without a heartbeat after which a running trial is stale
        (default ``3 * heartbeat_interval``).
    :param max_retry: how often a stale trial is re-queued (``None``: always).
    :raises ValueError: if the storage cannot be opened.
    """
    if storage is None or isinstance(storage, BaseStorage):
        return storage
    spec = os.fspath(storage)
    if "://" in spec:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            try:
                return optuna.storages.RDBStorage(
                    spec,
                    heartbeat_interval=heartbeat_interval,
                    grace_period=grace_period or 3 * heartbeat_interval,
                    heartbeat_stale_trial_callback=functools.partial(
                        retry_trial, max_retry=max_retry
                    ),
                )
            except ImportError as e:
                raise ValueError(f"Cannot open the storage {spec}: {e}") from e
            except Exception as e:  # sqlalchemy's errors (bad URL, no server, ...)
                raise ValueError(f"Cannot open the storage {spec}: {_one_line(e)}") from e
    path = Path(spec)
    if path.is_dir():
        raise ValueError(f"--storage {spec} is a directory; give a journal file path.")
    if path.is_file():
        with open(path, "rb") as f:
            if f.read(16).startswith(b"SQLite format 3"):
                raise ValueError(
                    f"{spec} is a SQLite database; give it as --storage sqlite:///{spec}."
                )
    path.parent.mkdir(parents=True, exist_ok=True)
    return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))


def retry_trial(study: optuna.Study, trial: FrozenTrial, max_retry: int | None = 2) -> None:
    """Queue a failed trial again with the same hyperparameters (at most ``max_retry`` times
    per original trial), like ``RetryHeartbeatStaleTrialCallback`` but without copying this
    module's worker bookkeeping into the new trial."""
    history = [*trial.system_attrs.get("retry_history", []), trial.number]
    if max_retry is not None and len(history) > max_retry:
        _log.warning(f"Trial {trial.number} failed {len(history)} times; not retrying it.")
        return
    study.add_trial(
        optuna.trial.create_trial(
            state=TrialState.WAITING,
            params=trial.params,
            distributions=trial.distributions,
            system_attrs={"failed_trial": history[0], "retry_history": history},
        )
    )


def _proc_stat(pid: int) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return f.read().rpartition(")")[2].split()
    except OSError:
        return None


def _machine() -> str:
    """This machine (and pid namespace): pids are only comparable within one."""
    parts = [socket.gethostname()]
    with contextlib.suppress(OSError):
        parts.append(Path("/proc/sys/kernel/random/boot_id").read_text().strip())
    with contextlib.suppress(OSError):
        parts.append(os.readlink("/proc/self/ns/pid"))
    return "|".join(parts)


def _worker_identity() -> dict[str, Any]:
    stat = _proc_stat(os.getpid())
    return {
        "host": socket.gethostname(),
        "machine": _machine(),
        "pid": os.getpid(),
        "start": stat[19] if stat else None,
    }


def _process_alive(worker: Mapping[str, Any]) -> bool:
    """Whether the worker process recorded in ``worker`` (same machine) still runs."""
    pid = int(worker["pid"])
    if pid == os.getpid():
        return False  # we run no trial while we look, so it is a leftover of a reused pid
    stat = _proc_stat(pid)
    if stat is not None:
        start = worker.get("start")
        return stat[0] != "Z" and (start is None or stat[19] == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _uses_own_heartbeat(storage: BaseStorage) -> bool:
    """Whether trials need this module's heartbeat: shared storages without Optuna's."""
    from optuna.storages._heartbeat import is_heartbeat_enabled

    in_memory = isinstance(storage, optuna.storages.InMemoryStorage)
    return not (in_memory or is_heartbeat_enabled(storage))


def fail_stale_trials(
    study: optuna.Study, grace_period: float, max_retry: int | None = 2
) -> list[int]:
    """Mark the running trials of dead workers ``FAIL`` and queue their retries.

    A trial is stale if the worker that runs it was on this machine and has exited, or (for
    storages without Optuna's heartbeat) if its last heartbeat is older than
    ``grace_period`` seconds. RDB storages also fail trials by Optuna's own heartbeat.

    :return: the numbers of the trials marked ``FAIL``.
    """
    storage = study._storage
    if isinstance(storage, optuna.storages.InMemoryStorage):
        return []  # one process: nothing can be left behind
    own_heartbeat = _uses_own_heartbeat(storage)
    machine, now, failed = _machine(), time.time(), []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = trial.system_attrs.get(_WORKER_ATTR)
        dead = bool(worker) and worker.get("machine") == machine and not _process_alive(worker)
        if not dead and own_heartbeat:
            started = trial.datetime_start.timestamp() if trial.datetime_start else now
            last = max(float(trial.system_attrs.get(_HEARTBEAT_ATTR, 0.0)), started)
            dead = now - last > grace_period
        if not dead:
            continue
        try:
            if not storage.set_trial_state_values(trial._trial_id, state=TrialState.FAIL):
                continue
        except optuna.exceptions.UpdateFinishedTrialError:
            continue  # another worker got there first
        _log.warning(
            f"Trial {trial.number} was left running by a dead worker "
            f"({(worker or {}).get('host', '?')}, pid {(worker or {}).get('pid', '?')}); "
            "marked it FAIL."
        )
        failed.append(trial.number)
        retry_trial(study, storage.get_trial(trial._trial_id), max_retry)
    return failed


def count_trials(study: optuna.Study) -> tuple[int, int]:
    """``(finished, running)`` trials of the study, counted towards ``n_trials``.

    Finished trials are complete, pruned or failed ones, except failed trials that were
    queued again (a retry takes their place).
    """
    trials = study.get_trials(deepcopy=False)
    retried = {n for t in trials for n in t.system_attrs.get("retry_history", [])}
    finished = sum(
        t.state in (TrialState.COMPLETE, TrialState.PRUNED)
        or (t.state == TrialState.FAIL and t.number not in retried)
        for t in trials
    )
    return finished, sum(t.state == TrialState.RUNNING for t in trials)


@contextlib.contextmanager
def _heartbeat(storage: BaseStorage, trial_id: int, interval: float) -> Iterator[None]:
    """Record ``time.time()`` in the trial every ``interval`` seconds while the block runs."""
    stop = threading.Event()

    def beat() -> None:
        while True:
            try:
                storage.set_trial_system_attr(trial_id, _HEARTBEAT_ATTR, time.time())
            except optuna.exceptions.UpdateFinishedTrialError:
                return
            except Exception as e:  # a flaky file system must not kill the trial
                _log.warning(f"Could not record the heartbeat of trial id {trial_id}: {e}")
            if stop.wait(interval):
                return

    thread = threading.Thread(target=beat, name=f"pamdp-heartbeat-{trial_id}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


# --- sampler ------------------------------------------------------------------------------
class _TrialSeededSampler(optuna.samplers.BaseSampler):
    """TPE whose randomness depends on ``(seed, trial number)`` only.

    A plain seeded ``TPESampler`` replays the same random start-up trials in every process and
    after every resume; here each trial number gets its own stream, so parallel workers and
    resumed runs sample different hyperparameters and a study is still reproducible.
    """

    def __init__(self, seed: int | None, **tpe_kwargs: Any) -> None:
        self._seed, self._kwargs = seed, tpe_kwargs
        self._samplers: dict[int, optuna.samplers.TPESampler] = {}

    def _tpe(self, trial: FrozenTrial) -> optuna.samplers.TPESampler:
        sampler = self._samplers.get(trial.number)
        if sampler is None:
            seed = None
            if self._seed is not None:
                seed = int(np.random.SeedSequence([self._seed, trial.number]).generate_state(1)[0])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExperimentalWarning)
                sampler = optuna.samplers.TPESampler(seed=seed, **self._kwargs)
            self._samplers[trial.number] = sampler
        return sampler

    def infer_relative_search_space(self, study: optuna.Study, trial: FrozenTrial) -> dict:
        return self._tpe(trial).infer_relative_search_space(study, trial)

    def sample_relative(self, study: optuna.Study, trial: FrozenTrial, search_space: dict) -> dict:
        return self._tpe(trial).sample_relative(study, trial, search_space)

    def sample_independent(
        self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: Any
    ) -> Any:
        return self._tpe(trial).sample_independent(study, trial, param_name, param_distribution)

    def before_trial(self, study: optuna.Study, trial: FrozenTrial) -> None:
        self._tpe(trial).before_trial(study, trial)

    def after_trial(
        self,
        study: optuna.Study,
        trial: FrozenTrial,
        state: TrialState,
        values: Sequence[float] | None,
    ) -> None:
        self._tpe(trial).after_trial(study, trial, state, values)
        self._samplers.pop(trial.number, None)

    def reseed_rng(self) -> None:
        self._samplers.clear()


def _make_sampler(settings: _Settings) -> optuna.samplers.BaseSampler:
    return _TrialSeededSampler(
        settings.sampler_seed,
        n_startup_trials=settings.n_startup_trials,
        multivariate=True,
        constant_liar=True,
    )


def _make_pruner(settings: _Settings) -> optuna.pruners.BasePruner:
    if settings.pruner == "none":
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(
        n_startup_trials=settings.n_startup_trials,
        n_warmup_steps=int(settings.warmup_fraction * settings.budget),
    )


def _open_study(settings: _Settings, create: bool) -> optuna.Study:
    storage = make_storage(
        settings.storage,
        heartbeat_interval=settings.heartbeat_interval,
        grace_period=settings.grace_period,
        max_retry=settings.max_retry,
    )
    kwargs = {
        "study_name": settings.study_name,
        "storage": storage,
        "sampler": _make_sampler(settings),
        "pruner": _make_pruner(settings),
    }
    if not create:
        return optuna.load_study(**kwargs)
    study = optuna.create_study(direction="maximize", load_if_exists=True, **kwargs)
    if study.direction != optuna.study.StudyDirection.MAXIMIZE:
        raise ValueError(f"Study {settings.study_name!r} exists and does not maximise.")
    wanted = settings.study_attrs()
    stored = study.user_attrs.get("settings")
    if stored is None:
        if study.trials:
            raise ValueError(
                f"Study {settings.study_name!r} exists but was not created by `pamdp tune`; "
                "choose another --study-name."
            )
        study.set_user_attr("settings", wanted)
    else:
        changed = [
            f"{key} {stored.get(key)!r} -> {wanted[key]!r}"
            for key in _STUDY_KEYS
            if stored.get(key) != wanted[key]
        ]
        if changed:
            raise ValueError(
                f"Study {settings.study_name!r} was created with other settings "
                f"({'; '.join(changed)}); resume it with the same ones or choose another "
                "--study-name / --output."
            )
    return study


# --- objective ----------------------------------------------------------------------------
class _Pruned(Exception):
    def __init__(self, timesteps: int, value: float) -> None:
        super().__init__(f"pruned after {timesteps} steps with {value:.4g}")


def _finite_or_none(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _one_line(error: BaseException) -> str:
    message = " ".join(str(error).split())
    return f"{type(error).__name__}: {message}" if message else type(error).__name__


class _Objective:
    """Train the sampled pair with every seed; the mean final metric over seeds."""

    def __init__(self, settings: _Settings, own_heartbeat: bool) -> None:
        self.settings = settings
        self.own_heartbeat = own_heartbeat
        self.discrete, self.continuous = parse_pair(settings.pair)
        self.current: int | None = None  # number of the trial being run

    def __call__(self, trial: optuna.Trial) -> float:
        self.current = trial.number
        trial.storage.set_trial_system_attr(trial._trial_id, _WORKER_ATTR, _worker_identity())
        beat = (
            _heartbeat(trial.storage, trial._trial_id, self.settings.heartbeat_interval)
            if self.own_heartbeat
            else contextlib.nullcontext()
        )
        with beat:
            return self._evaluate(trial)

    def _evaluate(self, trial: optuna.Trial) -> float:
        s = self.settings
        hyper = sample_hyperparams(trial, s.pair)
        trial.set_user_attr("hyperparams", hyper)
        values, returns, successes = [], [], []
        for index in range(s.n_seeds):
            try:
                evaluation = self._train(trial, hyper, seed=index, report=index == 0)
            except _Pruned as e:
                raise optuna.TrialPruned(str(e)) from None
            except (AssertionError, ValueError, TypeError) as e:
                # Invalid combinations, NaN-poisoned distributions, ...: a pruned trial keeps
                # TPE away from here (a failed one would be ignored by it).
                message = _one_line(e)
                trial.set_user_attr("error", message)
                raise optuna.TrialPruned(f"invalid hyperparameters: {message}") from e
            returns.append(evaluation.mean_return)
            successes.append(evaluation.success_rate)
            values.append(getattr(evaluation, s.metric))
            trial.set_user_attr(f"seed_{index}.mean_return", _finite_or_none(returns[-1]))
            trial.set_user_attr(f"seed_{index}.success_rate", _finite_or_none(successes[-1]))
        trial.set_user_attr("mean_return", _finite_or_none(float(np.mean(returns))))
        trial.set_user_attr("success_rate", _finite_or_none(float(np.mean(successes))))
        value = float(np.mean(values))
        if not math.isfinite(value):
            trial.set_user_attr("error", f"the objective is {value}")
        return value  # optuna marks a NaN objective FAIL

    def _train(
        self, trial: optuna.Trial, hyper: dict[str, dict[str, Any]], seed: int, report: bool
    ) -> Evaluation:
        from pamdp.hybrid import HybridPolicy

        s = self.settings
        hyper = copy.deepcopy(hyper)
        make_env = env_factory(s.env_id, s.env_wrapper)
        policy = HybridPolicy(
            make_env,
            (self.discrete, hyper["discrete"]),
            (self.continuous, hyper["continuous"]),
            seed=seed,
            device=s.device,
            reward_scale=s.reward_scale,
            **hyper["hybrid"],
        )
        pruned: list[tuple[int, float]] = []

        def callback(agent: Any, timesteps: int, evaluation: Evaluation) -> bool:
            if not report:
                return True
            value = float(getattr(evaluation, s.metric))
            trial.report(value, step=int(timesteps))
            # The evaluation at the end of the budget is the trial's result, not a reason to
            # throw the finished run away.
            if timesteps < s.budget and trial.should_prune():
                pruned.append((int(timesteps), value))
                return False
            return True

        try:
            policy.learn(
                s.budget,
                eval_env=make_env,
                eval_freq=s.eval_freq,
                n_eval_episodes=s.n_eval_episodes,
                callback=callback,
            )
        finally:
            policy.close()
        if pruned:
            raise _Pruned(*pruned[0])
        return policy.eval_history[-1][1]


# --- workers ------------------------------------------------------------------------------
def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _work(settings: _Settings, study: optuna.Study) -> None:
    """Run trials until the study has ``n_trials`` or this worker's ``timeout`` is up."""
    import torch

    torch.set_num_threads(1)
    objective = _Objective(settings, own_heartbeat=_uses_own_heartbeat(study._storage))
    started = time.monotonic()
    while True:
        fail_stale_trials(study, settings.grace_period, settings.max_retry)
        finished, running = count_trials(study)
        if finished + running >= settings.n_trials:
            break
        if settings.timeout is not None and time.monotonic() - started >= settings.timeout:
            _log.info(f"Timeout of {settings.timeout:g} s reached.")
            break
        objective.current = None
        try:
            study.optimize(objective, n_trials=1, catch=(Exception,), gc_after_trial=True)
        except ValueError as e:
            if not str(e).startswith("Cannot tell"):
                raise
            _log.warning(
                f"Trial {objective.current} was marked failed by another worker meanwhile "
                "(its heartbeat was late); its result is dropped."
            )
        except KeyboardInterrupt:
            _retry_interrupted(study, objective.current, settings.max_retry)
            raise


def _retry_interrupted(study: optuna.Study, number: int | None, max_retry: int | None) -> None:
    if number is None:
        return
    trial = study.get_trials(deepcopy=False)[number]
    if trial.state == TrialState.FAIL:
        _log.warning(f"Trial {number} was interrupted; it is queued to run again.")
        retry_trial(study, trial, max_retry)


def _setup_logging(level: int) -> None:
    """Optuna's log level, and this module's messages on stderr at the same level."""
    optuna.logging.set_verbosity(level)
    if not _log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("[pamdp tune] %(message)s"))
        _log.addHandler(handler)
        _log.propagate = False
    _log.setLevel(level)


def _worker_main(settings: _Settings) -> None:
    """Entry point of the extra worker processes of ``n_jobs``."""
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    _setup_logging(settings.log_level)
    try:
        _work(settings, _open_study(settings, create=False))
    except KeyboardInterrupt:
        sys.exit(130)


def tune(
    env_id: str,
    pair: str,
    *,
    budget: int,
    n_trials: int,
    n_seeds: int = 1,
    eval_freq: int | None = None,
    n_eval_episodes: int = 50,
    metric: str = "auto",
    storage: str | os.PathLike | BaseStorage | None = None,
    study_name: str | None = None,
    timeout: float | None = None,
    n_jobs: int = 1,
    sampler_seed: int | None = 0,
    n_startup_trials: int = 5,
    pruner: str = "median",
    warmup_fraction: float = 0.25,
    heartbeat_interval: int = 60,
    grace_period: int | None = None,
    max_retry: int | None = 2,
    device: str = "auto",
    env_wrapper: str | None = None,
    reward_scale: float = 1.0,
) -> optuna.Study:
    """Tune the hyperparameters of the pair ``pair`` on ``env_id``.

    :param env_id: a registered PAMDP id, e.g. ``"Platform-v0"``.
    :param env_wrapper: ``"module:Class"`` of a wrapper for every environment (e.g. Goal's
        17 features, ``pamdp.wrappers.goal_features:GoalObservationWrapper``); it is written
        into the preset.
    :param reward_scale: the :class:`pamdp.HybridPolicy` ``reward_scale`` of every trial (Goal's
        presets learn from reward / 50: ``0.02``); written into the preset.
    :param pair: ``"DISCRETE-CONTINUOUS"`` algorithm names, e.g. ``"ppo-sac"``.
    :param budget: PAMDP training steps per trial and seed.
    :param n_trials: trials of the whole study (a resumed study counts its earlier trials);
        complete, pruned and failed trials count, except failed ones that are retried.
    :param n_seeds: seeds per trial (``0 .. n_seeds-1``); the objective is their mean.
    :param eval_freq: PAMDP steps between evaluations (default ``budget // 10``).
    :param n_eval_episodes: episodes per evaluation.
    :param metric: ``"success_rate"``, ``"mean_return"`` or ``"auto"`` (success rate if the
        environment reports ``is_success``, else mean return).
    :param storage: journal file path, RDB URL, an Optuna storage, or ``None`` (in memory).
    :param study_name: default ``"<env_id>-<pair>"``.
    :param timeout: stop starting trials after this many seconds (per worker process).
    :param n_jobs: worker processes on this machine (each with one torch thread) sharing the
        storage; this process is one of them. Needs a file or URL storage if above 1.
    :param sampler_seed: seed of the TPE sampler (each trial number gets its own stream).
    :param n_startup_trials: random trials before TPE, and trials before the pruner prunes.
    :param pruner: ``"median"`` (Optuna's ``MedianPruner``) or ``"none"``.
    :param warmup_fraction: no pruning in the first ``warmup_fraction · budget`` steps.
    :param heartbeat_interval: seconds between heartbeats of a running trial.
    :param grace_period: seconds without a heartbeat before a running trial is considered
        abandoned (default ``3 · heartbeat_interval``).
    :param max_retry: how often an abandoned or interrupted trial is re-queued.
    :param device: torch device of the agents.
    :return: the study.
    :raises ValueError: for bad input (see :func:`parse_pair`, positive numbers, metric,
        pruner, storage, a resumed study with other settings).
    """
    settings = _make_settings(
        env_id,
        pair,
        env_wrapper=env_wrapper,
        reward_scale=reward_scale,
        budget=budget,
        n_trials=n_trials,
        n_seeds=n_seeds,
        eval_freq=eval_freq,
        n_eval_episodes=n_eval_episodes,
        metric=metric,
        storage=storage,
        study_name=study_name,
        timeout=timeout,
        n_jobs=n_jobs,
        sampler_seed=sampler_seed,
        n_startup_trials=n_startup_trials,
        pruner=pruner,
        warmup_fraction=warmup_fraction,
        heartbeat_interval=heartbeat_interval,
        grace_period=grace_period,
        max_retry=max_retry,
        device=device,
    )
    study = _open_study(settings, create=True)
    context = multiprocessing.get_context("spawn")
    workers = [
        context.Process(target=_worker_main, args=(settings,), name=f"pamdp-tune-{i}")
        for i in range(1, n_jobs)
    ]
    for worker in workers:
        worker.start()
    try:
        _work(settings, study)
    except BaseException:
        for worker in workers:
            if worker.is_alive():
                worker.terminate()  # SIGTERM: the worker re-queues its trial and exits
        raise
    finally:
        for worker in workers:
            worker.join()
    failed = [w for w in workers if w.exitcode not in (0, 130)]
    if failed:
        raise WorkerError(
            "Worker process(es) "
            + ", ".join(f"{w.name} (exit code {w.exitcode})" for w in failed)
            + " failed; see their log above."
        )
    return study


class WorkerError(RuntimeError):
    """An extra worker process of ``n_jobs`` exited with an error."""


def _make_settings(env_id: str, pair: str, **kw: Any) -> _Settings:
    parse_pair(pair)
    for name in (
        "budget",
        "n_trials",
        "n_seeds",
        "n_eval_episodes",
        "n_jobs",
        "heartbeat_interval",
    ):
        _check_positive(name, kw[name])
    for name in ("n_startup_trials",):
        if isinstance(kw[name], bool) or not isinstance(kw[name], int) or kw[name] < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {kw[name]!r}.")
    eval_freq = kw["eval_freq"] or max(1, kw["budget"] // 10)
    _check_positive("eval_freq", eval_freq)
    if kw["timeout"] is not None:
        _check_positive("timeout", kw["timeout"], float)
    if kw["grace_period"] is not None:
        _check_positive("grace_period", kw["grace_period"])
    if kw["max_retry"] is not None and (
        not isinstance(kw["max_retry"], int) or kw["max_retry"] < 0
    ):
        raise ValueError(f"max_retry must be a non-negative integer, got {kw['max_retry']!r}.")
    if kw["pruner"] not in PRUNERS:
        raise ValueError(f"Unknown pruner {kw['pruner']!r}; choose from {', '.join(PRUNERS)}.")
    if not 0 <= kw["warmup_fraction"] <= 1:
        raise ValueError(f"warmup_fraction must be in [0, 1], got {kw['warmup_fraction']!r}.")
    storage = kw["storage"]
    if kw["n_jobs"] > 1 and not isinstance(storage, str | os.PathLike):
        raise ValueError("n_jobs > 1 needs a storage the processes can share: a file or URL.")
    if isinstance(storage, os.PathLike):
        storage = os.fspath(storage)
    if isinstance(storage, str) and "://" not in storage:
        storage = str(Path(storage).absolute())  # workers may run elsewhere (cwd)
    metric = _resolve_metric(env_id, kw["metric"])
    wrapper = kw.get("env_wrapper")
    if wrapper is not None:
        import_object(wrapper)  # a clear ValueError now rather than one in every trial
    _check_positive("reward_scale", kw.get("reward_scale", 1.0), float)
    return _Settings(
        env_id=env_id,
        env_wrapper=wrapper,
        reward_scale=float(kw.get("reward_scale", 1.0)),
        pair=pair.lower(),
        budget=int(kw["budget"]),
        n_trials=int(kw["n_trials"]),
        n_seeds=int(kw["n_seeds"]),
        eval_freq=int(eval_freq),
        n_eval_episodes=int(kw["n_eval_episodes"]),
        metric=metric,
        storage=storage,
        study_name=kw["study_name"] or f"{env_id}-{pair.lower()}",
        timeout=kw["timeout"],
        sampler_seed=kw["sampler_seed"],
        n_startup_trials=kw["n_startup_trials"],
        pruner=kw["pruner"],
        warmup_fraction=float(kw["warmup_fraction"]),
        heartbeat_interval=int(kw["heartbeat_interval"]),
        grace_period=int(kw["grace_period"] or 3 * kw["heartbeat_interval"]),
        max_retry=kw["max_retry"],
        device=kw["device"],
        log_level=optuna.logging.get_verbosity(),
    )


# --- report -------------------------------------------------------------------------------
class _PresetDumper(yaml.SafeDumper):
    """Block mappings, flow lists (``net_arch: [64, 64]``), like the preset files."""


_PresetDumper.add_representer(
    list, lambda dumper, data: dumper.represent_sequence("tag:yaml.org,2002:seq", data, True)
)


def preset_yaml(study: optuna.Study, trial: FrozenTrial | None = None) -> str:
    """The preset file of ``trial`` (default: the best trial) of a ``pamdp tune`` study.

    :raises ValueError: if the study has no complete trial or was not made by ``pamdp tune``.
    """
    settings = study.user_attrs.get("settings")
    if settings is None:
        raise ValueError(f"Study {study.study_name!r} was not created by `pamdp tune`.")
    if trial is None:
        try:
            trial = study.best_trial
        except ValueError as e:
            raise ValueError(f"Study {study.study_name!r} has no complete trial yet.") from e
    hyper = trial.user_attrs.get("hyperparams")
    if hyper is None:
        hyper = sample_hyperparams(optuna.trial.FixedTrial(trial.params), settings["pair"])
    entry: dict[str, Any] = {"n_timesteps": settings["budget"]}
    if settings.get("env_wrapper"):
        entry["env_wrapper"] = settings["env_wrapper"]
    entry.update(hyper)
    if settings.get("reward_scale", 1.0) != 1.0:
        entry["hybrid"] = {**entry.get("hybrid", {}), "reward_scale": settings["reward_scale"]}
    header = (
        f"# Tuned by `pamdp tune` ({study.study_name}, trial {trial.number}, "
        f"objective={trial.value:.6g}, budget {settings['budget']}, "
        f"seeds {settings['n_seeds']})\n"
        f"# env {settings['env_id']}, objective = final {settings['metric']}\n"
    )
    body = yaml.dump({settings["pair"]: entry}, Dumper=_PresetDumper, sort_keys=False)
    return header + body


def _save_figure(ax: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    figure = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
    figure.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    figure.savefig(tmp, format="png", dpi=120)
    plt.close(figure)
    os.replace(tmp, path)


def _varying_params(trials: Sequence[FrozenTrial]) -> list[str]:
    names = set.intersection(*(set(t.params) for t in trials)) if trials else set()
    return sorted(n for n in names if len({repr(t.params[n]) for t in trials}) > 1)


def write_report(study: optuna.Study, output_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``best.yaml``, ``trials.csv``, ``report.md``, ``history.png`` and
    ``importance.png`` of ``study`` into ``output_dir`` (what cannot be made, e.g. the
    importance before two trials completed, is explained in ``report.md`` instead).

    :return: the written files by name.
    """
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    settings = study.user_attrs.get("settings", {})
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    lines = [f"# Tuning: {study.study_name}", ""]
    if settings:
        lines += [
            f"- environment: {settings['env_id']}, pair: {settings['pair']}",
            f"- budget: {settings['budget']} PAMDP steps per trial and seed, seeds: "
            f"{settings['n_seeds']}",
            f"- objective: final {settings['metric']} (mean over seeds), evaluated every "
            f"{settings['eval_freq']} steps over {settings['n_eval_episodes']} episodes",
            "",
        ]
    states = Counter(t.state.name for t in trials)
    lines += ["## Trials by state", "", "| state | trials |", "|---|---:|"]
    lines += [f"| {state} | {states[state]} |" for state in sorted(states)]
    lines += [f"| total | {len(trials)} |", ""]

    lines += ["## Best trial", ""]
    if complete and settings:
        best = study.best_trial
        text = preset_yaml(study, best)
        atomic_write_text(out / "best.yaml", text)
        written["best.yaml"] = out / "best.yaml"
        lines += [
            f"Trial {best.number}: objective {best.value:.6g} (mean return "
            f"{_fmt(best.user_attrs.get('mean_return'))}, success rate "
            f"{_fmt(best.user_attrs.get('success_rate'))}).",
            "",
            "| parameter | value |",
            "|---|---|",
            *(f"| {name} | {_fmt(value)} |" for name, value in best.params.items()),
            "",
            "Preset (`best.yaml`):",
            "",
            "```yaml",
            text.rstrip(),
            "```",
            "",
            f"The best of many trials on {settings['n_seeds']} seed(s) is partly luck: check it "
            "on new seeds before adopting it, e.g. `python benchmarks/learning.py --env "
            f"{settings['env_id']} --pair {settings['pair']} --seeds 5 --first-seed "
            f"{settings['n_seeds']}` once the block is in the preset file.",
            "",
        ]
    else:
        lines += ["No complete trial yet.", ""]

    errors = Counter(t.user_attrs["error"] for t in trials if "error" in t.user_attrs)
    if errors:
        lines += ["## Errors", "", "| trials | error |", "|---:|---|"]
        lines += [f"| {n} | {message} |" for message, n in errors.most_common()]
        lines += [""]

    try:
        frame = study.trials_dataframe()
    except ImportError as e:
        lines += [f"trials.csv skipped: {e}", ""]
    else:
        atomic_write_text(out / "trials.csv", frame.to_csv(index=False))
        written["trials.csv"] = out / "trials.csv"

    lines += ["## Plots", ""]
    lines += _plots(study, complete, out, written)
    atomic_write_text(out / "report.md", "\n".join(lines).rstrip() + "\n")
    written["report.md"] = out / "report.md"
    return written


def _plots(
    study: optuna.Study, complete: list[FrozenTrial], out: Path, written: dict[str, Path]
) -> list[str]:
    try:
        import matplotlib

        if "matplotlib.pyplot" not in sys.modules:
            matplotlib.use("Agg")
        from optuna.visualization import matplotlib as optuna_plots
    except ImportError as e:
        return [f"Plots skipped: {e} (`pip install matplotlib`)."]
    lines = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)
        warnings.simplefilter("ignore", UserWarning)
        if complete:
            _save_figure(optuna_plots.plot_optimization_history(study), out / "history.png")
            written["history.png"] = out / "history.png"
            lines += ["![optimisation history](history.png)", ""]
        else:
            lines += ["Optimisation history skipped: no complete trial yet.", ""]
        varying = _varying_params(complete)
        if len(complete) < 2 or not varying:
            lines += [
                "Parameter importance skipped: it needs at least 2 complete trials with "
                f"different parameters (have {len(complete)}).",
            ]
            return lines
        try:
            importance = optuna.importance.get_param_importances(study, params=varying)
            _save_figure(
                optuna_plots.plot_param_importances(study, params=varying), out / "importance.png"
            )
        except (ValueError, RuntimeError, ZeroDivisionError) as e:
            lines += [f"Parameter importance skipped: {_one_line(e)}"]
            return lines
        written["importance.png"] = out / "importance.png"
        lines += [
            "![parameter importance](importance.png)",
            "",
            "Parameter importance (PED-ANOVA, Optuna's default evaluator):",
            "",
            "| parameter | importance |",
            "|---|---:|",
            *(f"| {name} | {value:.3f} |" for name, value in importance.items()),
        ]
    return lines


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "n/a" if value is None else str(value)


# --- command line -------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pamdp tune",
        description="Tune the hyperparameters of a HybridPolicy pair with Optuna (TPE sampler, "
        "median pruner). Rerun the same command to resume; run it in several processes or on "
        "several machines with one --storage and --study-name to tune in parallel.",
    )
    add = parser.add_argument
    add("--env", required=True, help="PAMDP id, e.g. Platform-v0")
    add("--pair", required=True, help="DISCRETE-CONTINUOUS algorithms, e.g. ppo-sac")
    add(
        "--env-wrapper",
        default=None,
        help="module:Class of a wrapper for every environment, or 'none' (default: the "
        "env_wrapper of the environment's preset default block, e.g. Goal's "
        "pamdp.wrappers.goal_features:scaled_goal_features)",
    )
    add(
        "--reward-scale",
        type=float,
        default=None,
        help="factor on the rewards the agents learn from (default: the reward_scale of the "
        "environment's preset default block, else 1; Goal's: 0.02)",
    )
    add(
        "--budget",
        type=int,
        default=100_000,
        help="PAMDP steps per trial and seed (default: %(default)s)",
    )
    add(
        "--seeds",
        type=int,
        default=1,
        help="seeds per trial; the objective is their mean (default: %(default)s)",
    )
    add("--eval-freq", type=int, help="steps between evaluations (default: budget / 10)")
    add(
        "--eval-episodes",
        type=int,
        default=50,
        help="episodes per evaluation (default: %(default)s)",
    )
    add(
        "--n-trials",
        type=int,
        default=50,
        help="trials of the whole study, over all runs (default: %(default)s)",
    )
    add("--timeout", type=float, help="seconds after which this run starts no more trials")
    add(
        "--n-jobs",
        type=int,
        default=1,
        help="worker processes on this machine (default: %(default)s)",
    )
    add("--storage", help="journal file path or RDB URL (default: OUTPUT/study.log)")
    add("--study-name", help="(default: ENV-PAIR)")
    add("--output", help="directory of the report (default: tune/ENV/PAIR)")
    add(
        "--metric",
        default="auto",
        choices=METRICS,
        help="auto: success_rate if reported (default: %(default)s)",
    )
    add(
        "--sampler-seed", type=int, default=0, help="seed of the TPE sampler (default: %(default)s)"
    )
    add(
        "--n-startup-trials",
        type=int,
        default=5,
        help="random trials, unpruned trials (default: %(default)s)",
    )
    add(
        "--pruner",
        default="median",
        choices=PRUNERS,
        help="pruner of poor trials (default: %(default)s)",
    )
    add(
        "--warmup",
        type=float,
        default=0.25,
        help="no pruning in this fraction of the budget (default: %(default)s)",
    )
    add(
        "--heartbeat",
        type=int,
        default=60,
        help="seconds between heartbeats of a trial (default: %(default)s)",
    )
    add(
        "--grace",
        type=int,
        help="seconds without heartbeat until a trial counts as dead (default: 3 x heartbeat)",
    )
    add(
        "--max-retry",
        type=int,
        default=2,
        help="re-runs of a trial whose worker died (default: %(default)s)",
    )
    add("--device", default="auto", help="torch device (default: %(default)s)")
    add("--report-only", action="store_true", help="only write the report of the study")
    add("--quiet", action="store_true", help="no log line per trial")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``pamdp tune ...``.

    :return: 0 on success, 2 on bad input, 1 if a worker process failed, 130 if interrupted
        (the report is still written for the trials so far).
    """
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    _setup_logging(optuna.logging.WARNING if args.quiet else optuna.logging.INFO)
    try:
        env_wrapper, reward_scale = _preset_defaults(args.env, args.env_wrapper, args.reward_scale)
    except ValueError as e:
        print(f"pamdp tune: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    output = Path(args.output or Path("tune") / args.env / args.pair.lower())
    storage = args.storage or str(output / "study.log")
    study_name = args.study_name or f"{args.env}-{args.pair.lower()}"
    status = 0
    try:
        if args.report_only:
            study = _load_existing(storage, study_name)
        else:
            try:
                with _sigterm_interrupts():
                    study = tune(
                        args.env,
                        args.pair,
                        budget=args.budget,
                        n_trials=args.n_trials,
                        n_seeds=args.seeds,
                        eval_freq=args.eval_freq,
                        n_eval_episodes=args.eval_episodes,
                        metric=args.metric,
                        storage=storage,
                        study_name=study_name,
                        timeout=args.timeout,
                        n_jobs=args.n_jobs,
                        sampler_seed=args.sampler_seed,
                        n_startup_trials=args.n_startup_trials,
                        pruner=args.pruner,
                        warmup_fraction=args.warmup,
                        heartbeat_interval=args.heartbeat,
                        grace_period=args.grace,
                        max_retry=args.max_retry,
                        device=args.device,
                        env_wrapper=env_wrapper,
                        reward_scale=reward_scale,
                    )
            except WorkerError as e:
                print(f"pamdp tune: error: {e}", file=sys.stderr)
                status = 1
            except KeyboardInterrupt:
                print("pamdp tune: interrupted; rerun the command to resume.", file=sys.stderr)
                status = 130
            if status:
                try:
                    study = _load_existing(storage, study_name)
                except ValueError:
                    return status  # interrupted before the study existed
        written = write_report(study, output)
    except (ValueError, ImportError) as e:
        print(f"pamdp tune: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    _print_summary(study, written)
    return status


def _preset_defaults(
    env_id: str, env_wrapper: str | None, reward_scale: float | None
) -> tuple[str | None, float]:
    """The wrapper and reward scale of a study: as given, else those of the ``default:`` block
    of ``env_id``'s preset file, so that a study learns from what the presets learn from (Goal:
    the scaled 17 features, reward / 50). ``env_wrapper="none"`` asks for no wrapper."""
    default: dict[str, Any] = {}
    if env_wrapper is None or reward_scale is None:
        path = preset_file(env_id)
        if path.exists():
            default = read_preset_file(path).get("default", {})
    if env_wrapper is None:
        env_wrapper = default.get("env_wrapper")
        if env_wrapper:
            _log.info("env_wrapper %s (from the default block of %s)", env_wrapper, path.name)
    elif env_wrapper.lower() == "none":
        env_wrapper = None
    if reward_scale is None:
        reward_scale = default.get("hybrid", {}).get("reward_scale", 1.0)
        if reward_scale != 1.0:
            _log.info("reward_scale %s (from the default block of %s)", reward_scale, path.name)
    return env_wrapper, float(reward_scale)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """Treat SIGTERM (Slurm's time limit, ``kill``) like Ctrl-C, so that the running trial is
    re-queued before the process exits."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _load_existing(storage: str, study_name: str) -> optuna.Study:
    if "://" not in storage and not Path(storage).exists():
        raise ValueError(f"No study storage at {storage}.")
    try:
        return optuna.load_study(study_name=study_name, storage=make_storage(storage))
    except KeyError as e:
        raise ValueError(f"No study named {study_name!r} in {storage}.") from e


def _print_summary(study: optuna.Study, written: Mapping[str, Path]) -> None:
    finished, running = count_trials(study)
    waiting = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
    buffer = io.StringIO()
    buffer.write(
        f"Study {study.study_name}: {finished} finished trials, {running} running, "
        f"{waiting} queued.\n"
    )
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    if complete:
        best = study.best_trial
        buffer.write(f"Best: trial {best.number}, objective {best.value:.6g}.\n")
    for name, path in written.items():
        buffer.write(f"  {name}: {path}\n")
    sys.stdout.write(buffer.getvalue())


if __name__ == "__main__":
    sys.exit(main())
