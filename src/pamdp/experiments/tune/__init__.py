"""``pamdp tune``: hyperparameter tuning of a :class:`~pamdp.HybridPolicy` pair with Optuna
(Akiba et al., 2019, "Optuna: A Next-generation Hyperparameter Optimization Framework").

Every trial samples the constructor kwargs of both agents (:data:`SAMPLERS`, one search space
per algorithm, parameter names prefixed by the agent's role, e.g. ``discrete.learning_rate``)
and of the pairing itself (:func:`sample_hybrid`), trains the pair for ``budget`` PAMDP steps
on each of ``n_seeds`` seeds (default 3), and scores it by a robust aggregate over the seeds
(default: the worst seed) of the final evaluation's success rate (environments that report
``is_success``, e.g. Platform and Goal, where it is P(goal)) or mean return. The running
aggregate feeds Optuna's pruner, which stops hopeless trials early. The first trial of every
study is the environment's current preset block, so the report says whether tuning beat it.

The study lives in a storage that several processes can share, and rerunning the command
resumes it:

- a file path: Optuna's journal file (``JournalStorage(JournalFileBackend(path))``), for
  several workers on one machine or on an NFS share;
- an RDB URL (anything with ``://``: ``sqlite:///tune.db``, ``postgresql://...``), for many
  workers on a cluster (Slurm array jobs, Ray tasks) that each run ``pamdp tune`` with the same
  ``--storage`` and ``--study-name``.

At the end (or with ``--report-only``) the output directory gets ``best.yaml`` (the best
trial as a preset), ``trials.csv``, ``report.md``, ``history.png`` and ``importance.png``.

One concern per module: :mod:`~pamdp.experiments.tune.spaces` (search spaces),
:mod:`~pamdp.experiments.tune.settings` (study settings and their checks),
:mod:`~pamdp.experiments.tune.storage` (storages, heartbeats, retries of dead workers' trials),
:mod:`~pamdp.experiments.tune.preset` (the preset block as trial 0),
:mod:`~pamdp.experiments.tune.around` (studies of a few parameters around the preset block),
:mod:`~pamdp.experiments.tune.objective` (training and scoring a trial),
:mod:`~pamdp.experiments.tune.workers` (sampler, pruner, worker processes, :func:`tune`),
:mod:`~pamdp.experiments.tune.report` and :mod:`~pamdp.experiments.tune.cli`.

Example::

    pamdp tune --env Platform-v0 --pair ppo-sac --total-timesteps 100000 --n-trials 50 --n-jobs 2
    pamdp tune --env Moving-v0 --algo hppo --total-timesteps 300000 --n-trials 30 --n-jobs 2
"""

from pamdp.experiments.tune.cli import main
from pamdp.experiments.tune.objective import aggregate
from pamdp.experiments.tune.report import check_command, preset_yaml, write_report
from pamdp.experiments.tune.settings import AGGREGATES, METRICS, PRUNERS
from pamdp.experiments.tune.spaces import (
    BASELINE_SAMPLERS,
    SAMPLERS,
    Sampler,
    check_tuned,
    parse_pair,
    sample_a2c,
    sample_ddpg,
    sample_dqn,
    sample_hppo,
    sample_hsac,
    sample_hybrid,
    sample_hyperparams,
    sample_ppo,
    sample_qrdqn,
    sample_sac,
    sample_td3,
    sample_tqc,
)
from pamdp.experiments.tune.storage import (
    count_trials,
    fail_stale_trials,
    make_storage,
    retry_trial,
)
from pamdp.experiments.tune.workers import WorkerError, tune

__all__ = [
    "AGGREGATES",
    "BASELINE_SAMPLERS",
    "METRICS",
    "PRUNERS",
    "SAMPLERS",
    "Sampler",
    "WorkerError",
    "aggregate",
    "check_command",
    "check_tuned",
    "count_trials",
    "fail_stale_trials",
    "main",
    "make_storage",
    "parse_pair",
    "preset_yaml",
    "retry_trial",
    "sample_a2c",
    "sample_ddpg",
    "sample_dqn",
    "sample_hppo",
    "sample_hsac",
    "sample_hybrid",
    "sample_hyperparams",
    "sample_ppo",
    "sample_qrdqn",
    "sample_sac",
    "sample_td3",
    "sample_tqc",
    "tune",
    "write_report",
]
