"""Workers: the study's sampler and pruner, opening (or resuming) a study, and the processes
that run its trials (:func:`tune`).

Rerunning :func:`tune` with the same storage and study name resumes the study: ``n_trials``
is the total for the study, not per run, and trials left behind by dead workers are re-queued
(:mod:`pamdp.experiments.tune.storage`). A new study gets the environment's preset block as
its first trial (:mod:`pamdp.experiments.tune.preset`).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.storages import BaseStorage
from optuna.trial import FrozenTrial, TrialState

from pamdp.experiments.tune.objective import Objective
from pamdp.experiments.tune.preset import enqueue_preset
from pamdp.experiments.tune.settings import (
    LEGACY_STUDY_VALUES,
    STUDY_KEYS,
    Settings,
    make_settings,
)
from pamdp.experiments.tune.storage import (
    count_trials,
    fail_stale_trials,
    make_storage,
    retry_trial,
    uses_own_heartbeat,
)

_log = logging.getLogger("pamdp.tune")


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


def _make_sampler(settings: Settings) -> optuna.samplers.BaseSampler:
    return _TrialSeededSampler(
        settings.sampler_seed,
        n_startup_trials=settings.n_startup_trials,
        multivariate=True,
        constant_liar=True,
    )


def make_pruner(settings: Settings) -> optuna.pruners.BasePruner:
    """Optuna's ``MedianPruner`` (warm-up in the first seed's steps), or no pruning."""
    if settings.pruner == "none":
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(
        n_startup_trials=settings.n_startup_trials,
        n_warmup_steps=int(settings.warmup_fraction * settings.budget),
    )


def open_study(settings: Settings, create: bool) -> optuna.Study:
    """The study of ``settings``: loaded, or (``create``) created or resumed.

    :raises ValueError: if a resumed study was made with other :data:`STUDY_KEYS` settings, or
        not by ``pamdp tune``.
    """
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
        "pruner": make_pruner(settings),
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
        enqueue_preset(study, settings.env_id, settings.pair)
    else:
        stored = {**LEGACY_STUDY_VALUES, **stored}
        changed = [
            f"{key} {stored.get(key)!r} -> {wanted[key]!r}"
            for key in STUDY_KEYS
            if stored.get(key) != wanted[key]
        ]
        if changed:
            raise ValueError(
                f"Study {settings.study_name!r} was created with other settings "
                f"({'; '.join(changed)}); resume it with the same ones or choose another "
                "--study-name / --output."
            )
    return study



def raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _work(settings: Settings, study: optuna.Study) -> None:
    """Run trials until the study has ``n_trials`` or this worker's ``timeout`` is up."""
    import torch

    torch.set_num_threads(1)
    objective = Objective(settings, own_heartbeat=uses_own_heartbeat(study._storage))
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


def setup_logging(level: int) -> None:
    """Optuna's log level, and this module's messages on stderr at the same level."""
    optuna.logging.set_verbosity(level)
    if not _log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("[pamdp tune] %(message)s"))
        _log.addHandler(handler)
        _log.propagate = False
    _log.setLevel(level)


def _worker_main(settings: Settings) -> None:
    """Entry point of the extra worker processes of ``n_jobs``."""
    signal.signal(signal.SIGTERM, raise_keyboard_interrupt)
    setup_logging(settings.log_level)
    try:
        _work(settings, open_study(settings, create=False))
    except KeyboardInterrupt:
        sys.exit(130)


def tune(
    env_id: str,
    pair: str,
    *,
    budget: int,
    n_trials: int,
    n_seeds: int = 3,
    aggregate: str = "worst",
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
    params: Sequence[str] = (),
) -> optuna.Study:
    """Tune the hyperparameters of the pair ``pair`` on ``env_id``.

    The first trial of a new study trains the environment's preset block
    (:func:`pamdp.experiments.tune.preset.enqueue_preset`); every trial trains ``n_seeds``
    seeds and scores their ``aggregate`` (:mod:`pamdp.experiments.tune.objective`).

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
    :param n_seeds: seeds per trial (``0 .. n_seeds-1``).
    :param aggregate: the objective of the seeds' final metrics: ``"worst"``, ``"mean-std"``
        or ``"mean"`` (:func:`pamdp.experiments.tune.objective.aggregate`).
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
    :param warmup_fraction: no pruning in the first ``warmup_fraction · budget`` steps (of the
        first seed).
    :param heartbeat_interval: seconds between heartbeats of a running trial.
    :param grace_period: seconds without a heartbeat before a running trial is considered
        abandoned (default ``3 · heartbeat_interval``).
    :param max_retry: how often an abandoned or interrupted trial is re-queued.
    :param device: torch device of the agents.
    :param params: sample only these parameters of the space (``"discrete.gamma"``); every
        other setting of a trial is the pair's preset block, as trial 0 trains it
        (:mod:`pamdp.experiments.tune.around`). Empty: the whole space.
    :return: the study.
    :raises ValueError: for bad input (see :func:`parse_pair`, positive numbers, metric,
        pruner, storage, a resumed study with other settings).
    """
    settings = make_settings(
        env_id,
        pair,
        env_wrapper=env_wrapper,
        reward_scale=reward_scale,
        budget=budget,
        n_trials=n_trials,
        n_seeds=n_seeds,
        aggregate=aggregate,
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
        params=params,
    )
    study = open_study(settings, create=True)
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

