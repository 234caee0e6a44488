"""``pamdp tune ...`` (and ``python -m pamdp.experiments.tune ...``): the command line."""

from __future__ import annotations

import argparse
import contextlib
import io
import logging
import signal
import sys
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import optuna
from optuna.trial import TrialState

from pamdp.experiments.tune.preset import preset_block
from pamdp.experiments.tune.report import write_report
from pamdp.experiments.tune.settings import AGGREGATES, METRICS, PRUNERS
from pamdp.experiments.tune.spaces import BASELINE_SAMPLERS, check_tuned, is_baseline
from pamdp.experiments.tune.storage import count_trials, make_storage
from pamdp.experiments.tune.workers import (
    WorkerError,
    raise_keyboard_interrupt,
    setup_logging,
    tune,
)

_log = logging.getLogger("pamdp.tune")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pamdp tune",
        description="Tune the hyperparameters of a HybridPolicy pair (--pair) or of a baseline "
        "(--algo) with Optuna (TPE sampler, median pruner). Rerun the same command to resume; "
        "run it in several processes or on several machines with one --storage and "
        "--study-name to tune in parallel.",
    )
    add = parser.add_argument
    add("--env", required=True, help="PAMDP id, e.g. Platform-v0")
    tuned = parser.add_mutually_exclusive_group(required=True)
    tuned.add_argument("--pair", dest="tuned", help="DISCRETE-CONTINUOUS algorithms, e.g. ppo-sac")
    tuned.add_argument(
        "--algo", dest="tuned", choices=list(BASELINE_SAMPLERS),
        help="a baseline, its published settings as the first trial",
    )
    add(
        "--env-wrapper",
        default=None,
        help="module:Class of a wrapper for every environment, or 'none' (default: the "
        "env_wrapper of the pair's preset block, e.g. Goal's dqn-sac: "
        "pamdp.wrappers.goal_features:scaled_goal_features_with_prior)",
    )
    add(
        "--reward-scale",
        type=float,
        default=None,
        help="factor on the rewards the agents learn from (default: the reward_scale of the "
        "pair's preset block, else 1; Goal's: 0.02)",
    )
    add(
        "--total-timesteps",
        "--budget",
        dest="budget",
        type=int,
        default=100_000,
        help="PAMDP steps per trial and seed (default: %(default)s)",
    )
    add(
        "--seeds",
        type=int,
        default=3,
        help="seeds per trial, 0 .. N-1 (default: %(default)s)",
    )
    add(
        "--aggregate",
        default=AGGREGATES[0],
        choices=AGGREGATES,
        help="objective of a trial from its seeds' final metric: the worst seed, the mean "
        "minus the standard deviation, or the mean (default: %(default)s)",
    )
    add(
        "--params",
        type=lambda text: text.split(","),
        default=[],
        help="tune only these parameters of the space, comma-separated (e.g. "
        "discrete.gamma,continuous.ent_coef); every other setting is the preset block's "
        "(default: the whole space)",
    )
    add("--eval-freq", type=int, help="steps between evaluations (default: budget / 10)")
    add(
        "--n-eval-episodes",
        "--eval-episodes",
        dest="eval_episodes",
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
    setup_logging(optuna.logging.WARNING if args.quiet else optuna.logging.INFO)
    try:
        tuned = check_tuned(args.tuned)
        if is_baseline(tuned):  # a baseline sees the environment through its own settings
            env_wrapper = None if args.env_wrapper in (None, "none") else args.env_wrapper
            reward_scale = 1.0 if args.reward_scale is None else args.reward_scale
        else:
            env_wrapper, reward_scale = _preset_defaults(
                args.env, tuned, args.env_wrapper, args.reward_scale
            )
    except ValueError as e:
        print(f"pamdp tune: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    output = Path(args.output or Path("tune") / args.env / tuned)
    storage = args.storage or str(output / "study.log")
    study_name = args.study_name or f"{args.env}-{tuned}"
    status = 0
    try:
        if args.report_only:
            study = _load_existing(storage, study_name)
        else:
            try:
                with _sigterm_interrupts():
                    study = tune(
                        args.env,
                        tuned,
                        budget=args.budget,
                        n_trials=args.n_trials,
                        n_seeds=args.seeds,
                        aggregate=args.aggregate,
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
                        params=args.params,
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
    env_id: str, pair: str, env_wrapper: str | None, reward_scale: float | None
) -> tuple[str | None, float]:
    """The wrapper and reward scale of a study: as given, else those of ``pair``'s preset block
    on ``env_id`` (its ``experimental`` block where it has no tuned one; the ``default:``
    block where it has neither; the generic file where the environment has none), so that a
    study learns from what the preset learns from and trial 0 is the block as it ships (Goal:
    the scaled 17 features, reward / 50, and for ``dqn-sac`` the parameter prior).
    ``env_wrapper="none"`` asks for no wrapper."""
    block, where = None, ""
    if env_wrapper is None or reward_scale is None:
        found = preset_block(env_id, pair)
        if found is not None:
            block, what = found
            where = f"from the {what} of {block.source.name}"
    if env_wrapper is None:
        env_wrapper = block.env_wrapper if block is not None else None
        if env_wrapper:
            _log.info("env_wrapper %s (%s)", env_wrapper, where)
    elif env_wrapper.lower() == "none":
        env_wrapper = None
    if reward_scale is None:
        reward_scale = block.hybrid.get("reward_scale", 1.0) if block is not None else 1.0
        if reward_scale != 1.0:
            _log.info("reward_scale %s (%s)", reward_scale, where)
    return env_wrapper, float(reward_scale)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """Treat SIGTERM (Slurm's time limit, ``kill``) like Ctrl-C, so that the running trial is
    re-queued before the process exits."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, raise_keyboard_interrupt)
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
