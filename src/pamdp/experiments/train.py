"""``pamdp train``: the Hydra app that trains one run, or with ``-m`` a sweep of runs, into
resumable run directories.

It writes the run directories :mod:`pamdp.experiments.rundir` describes (every file replaced
atomically, so a killed run never leaves a half-written file), from the configuration
:mod:`pamdp.experiments.config` checks, with the agent :mod:`pamdp.experiments.agents` builds.
Running a configuration again in the same directory skips it if
``summary.json`` says ``finished``, and otherwise continues from the checkpoint: the agent, its
step count and schedules, the random states and the evaluation log carry on (the ``Monitor``
CSVs are cut back to the episodes the checkpoint covers, and their time column carries on).
Ctrl-C ends a run with ``status: interrupted`` and one line saying where it will resume; a
damaged checkpoint, or a directory holding another configuration's run, is refused and left as
it was. A resumed run is not bit-identical to an uninterrupted one: the environments restart
their episodes from the seed, the turn that was in flight restarts, and on-policy rollouts or
(without ``save_replay_buffer``) off-policy replay buffers collected before the checkpoint are
lost; an on-policy agent that resumes mid-rollout collects whole rollouts again, so its run
can end up to one rollout past ``total_timesteps``.

New methods plug in through :data:`pamdp.experiments.methods.METHODS` and a YAML file in
``conf/algo/``. Importing this module registers with Hydra's ``ConfigStore`` the schema and
the ``discrete`` and ``continuous`` config groups, one option per algorithm of
:data:`pamdp.algos.ALGOS` (and ``auto``, the environment's default pair).
"""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import logging
import os
import random
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import torch
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from pamdp.algos import ROLES, Pair, algorithm_names
from pamdp.checks import one_line
from pamdp.experiments.agents import Agent, AgentContext, build_agent
from pamdp.experiments.callbacks import FAILED_RUNS
from pamdp.experiments.config import (
    ConfigError,
    TrainConfig,
    apply_preset,
    check_config,
    differences,
    fingerprint,
    make_env_factory,
)
from pamdp.experiments.methods import uses_pair
from pamdp.experiments.rundir import (
    CHECKPOINT_META_FORMAT,
    RunDirConflict,
    RunFiles,
    format_duration,
    format_percent,
    read_checkpoint_meta,
    read_eval_rows,
    read_json,
    read_sweep_token,
    results_table,
    summarize,
    truncate_eval_log,
    truncate_monitor_logs,
    variant_dir,
    write_job_marker,
    write_json,
)
from pamdp.presets import default_pair
from pamdp.save_util import atomic_write_text

try:
    import fcntl
except ImportError:  # Windows: run directories are not locked
    fcntl = None

log = logging.getLogger(__name__)


ConfigStore.instance().store(name="train_schema", node=TrainConfig)
# The `discrete` and `continuous` groups: one option per algorithm of the registry that can
# play the role (SB3's defaults: kwargs {}), and `auto`, the half of the environment's default
# pair (`default_pair` in its preset file).
for _role in ROLES:
    for _name in [*algorithm_names(_role), "auto"]:
        _agent = f"${{pamdp_default_pair:{_role}}}" if _name == "auto" else _name
        ConfigStore.instance().store(group=_role, name=_name, node={"name": _agent, "kwargs": {}})
if not OmegaConf.has_resolver("pamdp_variant"):
    OmegaConf.register_new_resolver(
        "pamdp_variant",
        lambda *, _root_: variant_dir(_root_.hydra.sweep.dir, _root_.hydra.overrides.task),
    )
if not OmegaConf.has_resolver("pamdp_default_pair"):
    OmegaConf.register_new_resolver(
        "pamdp_default_pair",
        lambda role, *, _root_: Pair.parse(default_pair(_root_.env.id)).half(role),
    )


# --- random states --------------------------------------------------------------------------
# SB3 seeds (and draws from) the legacy global NumPy state, so that is the state to keep.
def _rng_state() -> dict[str, Any]:
    name, keys, pos, has_gauss, cached = np.random.get_state()  # noqa: NPY002
    version, internal, gauss = random.getstate()
    return {
        "python": [version, list(internal), gauss],
        "numpy": [name, keys.tolist(), int(pos), int(has_gauss), float(cached)],
        "torch": base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode("ascii"),
    }


def _set_rng_state(state: Mapping[str, Any]) -> None:
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    name, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((name, np.asarray(keys, np.uint32), pos, has_gauss, cached))  # noqa: NPY002
    raw = bytearray(base64.b64decode(state["torch"]))
    torch.set_rng_state(torch.frombuffer(raw, dtype=torch.uint8).clone())


def _replay_models(agent: Agent) -> dict[str, Any]:
    models = getattr(agent, "models", {})
    return {r: m for r, m in models.items() if getattr(m, "replay_buffer", None) is not None}


def _save_replay_buffers(agent: Agent, files: RunFiles) -> None:
    for role, model in _replay_models(agent).items():
        target = files.replay_buffer(role)
        tmp = target.with_name(f".{target.stem}.tmp.pkl")
        model.save_replay_buffer(tmp)
        os.replace(tmp, target)


def _load_replay_buffers(agent: Agent, files: RunFiles) -> None:
    for role, model in _replay_models(agent).items():
        if files.replay_buffer(role).exists():
            model.load_replay_buffer(files.replay_buffer(role))


# --- one run --------------------------------------------------------------------------------
@dataclasses.dataclass
class RunOutcome:
    """How a call of :func:`train_run` ended: ``finished`` (trained to the end now) or
    ``skipped`` (it had finished before), with the run's summary and, for a resumed run, the
    step it resumed from."""

    status: str
    summary: dict[str, Any]
    resumed_from: int | None = None


class _Session:
    """One invocation's training of a run: the agent, the clock, and what each evaluation
    writes (checkpoint, ``checkpoint.json``, a ``running`` summary)."""

    def __init__(
        self, cfg: DictConfig, files: RunFiles, agent: Agent, config: dict, wall_before: float
    ) -> None:
        self.cfg, self.files, self.agent, self.config = cfg, files, agent, config
        self.wall_before = wall_before
        self.started = time.perf_counter()

    def wall_time(self) -> float:
        return self.wall_before + time.perf_counter() - self.started

    def write_summary(self, status: str) -> dict[str, Any]:
        rows = read_eval_rows(self.files.eval_csv)
        summary = summarize(
            self.cfg,
            status,
            self.agent.num_timesteps,
            self.wall_time(),
            rows,
            uses_pair=uses_pair(self.cfg.algo.name),
        )
        write_json(self.files.summary, summary)
        return summary

    def on_evaluation(self, agent: Agent, timesteps: int, evaluation: Any) -> None:
        log.info(
            "step %d: mean return %.3f, success %s (%s)",
            timesteps,
            evaluation.mean_return,
            format_percent(evaluation.success_rate),
            format_duration(self.wall_time()),
        )
        agent.save(self.files.checkpoint)
        if self.cfg.save_replay_buffer:
            _save_replay_buffers(agent, self.files)
        # Written last: it vouches for the files before it.
        meta = {
            "format": CHECKPOINT_META_FORMAT,
            "num_timesteps": int(timesteps),
            "wall_time_s": self.wall_time(),
            "rng": _rng_state(),
            "config": self.config,
        }
        write_json(self.files.checkpoint_meta, meta)
        self.write_summary("running")


def train_run(
    cfg: DictConfig, run_dir: str | Path, on_accept: Callable[[], None] | None = None
) -> RunOutcome:
    """Train the run described by ``cfg`` in ``run_dir``, resuming or skipping as needed.

    Nothing is written to ``run_dir`` before the run is *accepted*: its configuration is
    valid, the directory is new, holds a finished run (skipped) or one of this configuration
    to resume, and the agent is built. A refused run leaves the directory as it was.

    :param on_accept: called once the run is accepted, before anything is written (``pamdp
        train`` writes Hydra's files then).
    :raises ConfigError: for an invalid value.
    :raises RunDirConflict: if ``run_dir`` holds a run of another configuration, or a run
        that cannot resume (a damaged ``checkpoint.json``, a missing ``checkpoint.zip``).
    :raises Exception: whatever building or training the agent raises (e.g. ``TypeError`` for
        an SB3 keyword argument that does not exist).
    """
    cfg = apply_preset(cfg)
    check_config(cfg)
    files = RunFiles(Path(run_dir))
    with _exclusive(files.root):
        return _train_run(cfg, files, on_accept)


@contextlib.contextmanager
def _exclusive(directory: Path) -> Iterator[None]:
    """Hold ``directory`` for this process (an advisory ``flock`` on the directory itself,
    released when the process ends, however it ends; nothing is written into it).

    :raises RunDirConflict: if another process holds it: two jobs of a sweep that share a run
        directory, or a run started twice.
    """
    directory.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunDirConflict(
                f"{directory} is in use by another pamdp train process (a run started twice, "
                "or two jobs of a sweep that share a run directory); wait for it to end, or "
                "choose another output directory."
            ) from None
        yield
    finally:
        os.close(fd)


def _train_run(
    cfg: DictConfig, files: RunFiles, on_accept: Callable[[], None] | None
) -> RunOutcome:
    config = fingerprint(cfg)
    meta = read_checkpoint_meta(files)
    changes = differences(meta["config"], config) if meta is not None else []
    if changes:
        raise RunDirConflict(
            f"{files.root} holds a run of another configuration ({'; '.join(changes[:3])}); "
            "choose another output directory (hydra.run.dir=... or name=...) or delete it."
        )
    previous = read_json(files.summary)
    if previous is not None and previous.get("status") == "finished":
        return RunOutcome("skipped", previous)
    resume = meta is not None
    if not resume and previous is None and files.results():
        raise RunDirConflict(
            f"{files.root} holds results ({', '.join(p.name for p in files.results())}) but "
            f"no readable {files.summary.name} or {files.checkpoint_meta.name}, so it cannot "
            f"resume; delete {files.root} to start over, or choose another output directory."
        )
    env = make_env_factory(cfg)
    torch.set_num_threads(cfg.torch_threads)
    if not resume and files.holds_run():
        files.clear()  # an earlier attempt that never reached a checkpoint
    context = AgentContext(
        cfg,
        env,
        files.checkpoint if resume else None,
        tensorboard_log=str(files.tensorboard),
        monitor_dir=str(files.monitor),
    )
    agent = build_agent(context)
    if on_accept is not None:
        on_accept()
    atomic_write_text(files.config, OmegaConf.to_yaml(cfg))
    try:
        resumed_from = None
        if resume:
            resumed_from = agent.num_timesteps
            _set_rng_state(meta["rng"])
            _load_replay_buffers(agent, files)
            truncate_eval_log(files.eval_csv, resumed_from)
            truncate_monitor_logs(files.monitor, resumed_from // cfg.n_envs)
        session = _Session(cfg, files, agent, config, float(meta["wall_time_s"]) if resume else 0.0)
        session.write_summary("running")
        log.info(
            "%s %s on %s (seed %d) %s %d PAMDP steps in %s",
            "resuming" if resume else "training",
            cfg.algo.label,
            cfg.env.id,
            cfg.seed,
            f"at step {resumed_from} of" if resume else "for",
            cfg.total_timesteps,
            files.root,
        )
        remaining = cfg.total_timesteps - agent.num_timesteps
        if remaining > 0:
            agent.learn(
                remaining,
                eval_env=env,
                eval_freq=cfg.eval_freq,
                n_eval_episodes=cfg.n_eval_episodes,
                eval_log_path=str(files.root),
                callback=session.on_evaluation,
            )
        agent.save(files.final_model)
        if agent.num_timesteps != cfg.total_timesteps:
            log.info(
                "trained %d PAMDP steps for total_timesteps=%d: turns are whole rollouts "
                "(summary.json: total_timesteps, requested_timesteps)",
                agent.num_timesteps,
                cfg.total_timesteps,
            )
        return RunOutcome("finished", session.write_summary("finished"), resumed_from)
    finally:
        agent.close()


# --- results table --------------------------------------------------------------------------


# --- the Hydra task -------------------------------------------------------------------------


def _stopped_summary(
    cfg: DictConfig, files: RunFiles, status: str, error: str | None = None
) -> dict[str, Any]:
    """The summary of a run that stopped before its end: as far as its checkpoint goes."""
    try:
        meta = read_checkpoint_meta(files) or {}
    except RunDirConflict:
        meta = {}
    try:
        rows = read_eval_rows(files.eval_csv)
    except ValueError:  # a malformed eval.csv: the error says so
        rows = []
    return summarize(
        cfg,
        status,
        int(meta.get("num_timesteps", 0)),
        float(meta.get("wall_time_s", 0.0)),
        rows,
        error=error,
        uses_pair=uses_pair(cfg.algo.name),
    )


def _write_hydra_files(cfg: DictConfig, files: RunFiles) -> None:
    """What Hydra would write to ``.hydra/`` (``hydra.output_subdir`` is ``null`` in
    ``conf/train.yaml``, so that a refused run does not overwrite another run's)."""
    files.hydra.mkdir(parents=True, exist_ok=True)
    atomic_write_text(files.hydra / "config.yaml", OmegaConf.to_yaml(cfg))
    atomic_write_text(files.hydra / "hydra.yaml", OmegaConf.to_yaml(HydraConfig.instance().cfg))
    overrides = HydraConfig.get().overrides.task
    atomic_write_text(files.hydra / "overrides.yaml", OmegaConf.to_yaml(overrides))


def run_task(cfg: DictConfig) -> dict[str, Any] | None:
    """Hydra's task function: one run, which never raises (a failure is recorded in the run's
    ``summary.json``, the sweep's job marker and :data:`FAILED_RUNS`) so that one failing job of
    a sweep does not stop the others. A run refused because its directory holds another run
    (:func:`train_run`) is recorded only in the sweep's marker and :data:`FAILED_RUNS`."""
    hydra_cfg = HydraConfig.get()
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    run_dir = Path(hydra_cfg.runtime.output_dir)
    files = RunFiles(run_dir)
    sweep_dir = Path(hydra_cfg.sweep.dir)
    token = read_sweep_token(sweep_dir) if multirun else None
    accepted = False

    def accept() -> None:
        nonlocal accepted
        accepted = True
        _write_hydra_files(cfg, files)

    try:
        outcome = train_run(cfg, run_dir, on_accept=accept)
    except KeyboardInterrupt:
        message = "interrupted before training started"
        if accepted:
            summary = _stopped_summary(cfg, files, "interrupted")
            write_json(files.summary, summary)
            message = (
                f"interrupted at step {summary['total_timesteps']}; run the same command to "
                "resume"
            )
        print(f"pamdp train: {message}" + (f" ({run_dir})" if multirun else "."), file=sys.stderr)
        if multirun:
            raise  # the launcher stops the sweep
        raise SystemExit(130) from None
    except Exception as e:
        message = one_line(e, with_type=not isinstance(e, ConfigError | RunDirConflict))
        if accepted or not (isinstance(e, RunDirConflict) or files.holds_run()):
            summary = _stopped_summary(cfg, files, "failed", message)
            if not accepted:
                accept()
            atomic_write_text(files.error, traceback.format_exc())
            write_json(files.summary, summary)
        else:  # refused: the directory belongs to another run, leave it as it is
            summary = None
        if multirun:  # SweepSummary reports the failures at the end of the sweep
            write_job_marker(sweep_dir, token, hydra_cfg.job.num, run_dir, "failed", message)
        else:
            FAILED_RUNS.append(f"{run_dir}: {message}")
        # Not logged: the job's log file may be the refused run's.
        print(f"pamdp train: error: {message}" + (f" ({run_dir})" if multirun else ""),
              file=sys.stderr)
        return summary
    if multirun:
        write_job_marker(sweep_dir, token, hydra_cfg.job.num, run_dir, outcome.status, None)
    if outcome.status == "skipped":
        log.info("skipped %s: it has finished already (summary.json)", run_dir)
    elif outcome.resumed_from is not None:
        log.info("resumed %s at step %d and finished", run_dir, outcome.resumed_from)
    if not multirun:
        if outcome.status == "skipped":
            print(f"Skipped: {run_dir} has finished already.")
        print(results_table([outcome.summary]))
        print(f"Run directory: {run_dir}")
    return outcome.summary


#: The YAML configuration (package data). An absolute path, so that Hydra reads it from the
#: files and ``conf/`` needs no ``__init__.py``.
CONFIG_DIR = Path(__file__).resolve().parent / "conf"
_app = hydra.main(config_path=str(CONFIG_DIR), config_name="train", version_base="1.3")(run_task)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pamdp train`` with the Hydra command line ``argv`` (default: ``sys.argv[1:]``).

    :return: 0, or 1 if a run failed (Hydra itself exits with 1 on configuration errors).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    FAILED_RUNS.clear()
    saved = sys.argv
    sys.argv = [saved[0] if saved else "pamdp", *argv]
    try:
        _app()
    finally:
        sys.argv = saved
    return 1 if FAILED_RUNS else 0


if __name__ == "__main__":
    sys.exit(main())
