"""Where a study lives, and what keeps it whole when workers die.

- :func:`make_storage`: a journal file (several workers on one machine or an NFS share) or an
  RDB URL (many workers on a cluster);
- :func:`fail_stale_trials` and :func:`retry_trial`: a trial left ``RUNNING`` by a dead worker
  is marked ``FAIL`` and queued again with the same hyperparameters. A dead worker is
  recognised at once if it ran on the same machine, otherwise when its heartbeat is older than
  the grace period (Optuna's own heartbeat for RDB storages; for journal files, which Optuna 5
  has no heartbeat for, :func:`heartbeat` records a timestamp in the trial);
- :func:`count_trials`: how far the study is, over every session that worked on it.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import threading
import time
import warnings
from collections.abc import Iterator
from pathlib import Path

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.storages import BaseStorage
from optuna.trial import FrozenTrial, TrialState

from pamdp.checks import one_line
from pamdp.experiments.processes import process_alive, this_machine
from pamdp.experiments.tune.preset import PRESET_ATTR

WORKER_ATTR = "pamdp:worker"
HEARTBEAT_ATTR = "pamdp:heartbeat"
_log = logging.getLogger("pamdp.tune")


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
        journal files get this module's own heartbeat, :func:`heartbeat`).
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
                raise ValueError(f"Cannot open the storage {spec}: {one_line(e)}") from e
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
    module's worker bookkeeping into the new trial. A retry of the preset trial trains the
    preset block again."""
    history = [*trial.system_attrs.get("retry_history", []), trial.number]
    if max_retry is not None and len(history) > max_retry:
        _log.warning(f"Trial {trial.number} failed {len(history)} times; not retrying it.")
        return
    study.add_trial(
        optuna.trial.create_trial(
            state=TrialState.WAITING,
            params=trial.params,
            distributions=trial.distributions,
            user_attrs={k: v for k, v in trial.user_attrs.items() if k == PRESET_ATTR},
            system_attrs={"failed_trial": history[0], "retry_history": history},
        )
    )


def uses_own_heartbeat(storage: BaseStorage) -> bool:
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
    own_heartbeat = uses_own_heartbeat(storage)
    machine, now, failed = this_machine(), time.time(), []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = trial.system_attrs.get(WORKER_ATTR)
        dead = bool(worker) and worker.get("machine") == machine and not process_alive(worker)
        if not dead and own_heartbeat:
            started = trial.datetime_start.timestamp() if trial.datetime_start else now
            last = max(float(trial.system_attrs.get(HEARTBEAT_ATTR, 0.0)), started)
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
def heartbeat(storage: BaseStorage, trial_id: int, interval: float) -> Iterator[None]:
    """Record ``time.time()`` in the trial every ``interval`` seconds while the block runs."""
    stop = threading.Event()

    def beat() -> None:
        while True:
            try:
                storage.set_trial_system_attr(trial_id, HEARTBEAT_ATTR, time.time())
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

