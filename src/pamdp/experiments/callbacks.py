"""Sweep bookkeeping: which runs a multirun launched, and the report at its end.

Jobs of a sweep may run in other processes or on other machines (joblib, Slurm, Ray), so
they report through files: :class:`SweepSummary` writes a fresh token, and the keys the sweep
varies (which name the jobs' directories, :func:`variant_dir`), into the sweep directory when
the multirun starts, every job writes a marker ``.pamdp_jobs/<token>/<job number>.json``
with its run directory and outcome, and at the end the callback collects the markers of the
token. Runs of earlier sweeps in the same directory are thereby told apart without relying on
clocks, two jobs that share a run directory are both counted, and a job refused by its run
directory leaves that directory as it was. Only one sweep should run in a sweep directory at a
time.
"""

from __future__ import annotations

import json
import sys
import uuid
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from pamdp.save_util import atomic_write_text

TOKEN_FILE = ".pamdp_sweep"
MARKER_DIR = ".pamdp_jobs"
#: Above this many runs the end-of-sweep table is left to ``pamdp report``.
MAX_TABLE_ROWS = 50


#: Keys already in the run directory's path (``<env id>/<algo label>/seed<seed>``) or in the
#: sweep directory's (``name``), and keys that do not change a run's numbers.
PATH_KEYS = frozenset(
    {"env", "env.id", "algo", "algo.name", "algo.label", "discrete", "discrete.name",
     "continuous", "continuous.name", "seed", "name", "experiment",
     "device", "torch_threads", "verbose", "save_replay_buffer"}
)  # fmt: skip


def _sweep_file(sweep_dir: Path) -> dict[str, Any]:
    try:
        value = json.loads((sweep_dir / TOKEN_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def read_sweep_token(sweep_dir: Path) -> str | None:
    """The token of the multirun currently writing to ``sweep_dir``, if any."""
    token = _sweep_file(sweep_dir).get("token")
    return token if isinstance(token, str) else None


def swept_keys(task_overrides: list[str], sweeper_params: Any) -> list[str]:
    """The keys a multirun gives several values (on the command line or in
    ``hydra.sweeper.params``), without ``+``/``++`` prefixes."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    given = list(task_overrides) + [f"{k}={v}" for k, v in (sweeper_params or {}).items()]
    overrides = OverridesParser.create().parse_overrides(given)
    return sorted({o.key_or_group for o in overrides if o.is_sweep_override()})


def variant_dir(sweep_dir: str, job_overrides: list[str]) -> str:
    """The part of a sweep job's directory that tells apart the configurations of the
    sweep beyond environment, method and seed: ``key=value,...`` of the job's overrides of
    the keys the sweep varies (other than :data:`PATH_KEYS`), followed by ``/``; empty when
    it varies only those. The ``${pamdp_variant:}`` of ``hydra.sweep.subdir``."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    swept = set(_sweep_file(Path(sweep_dir)).get("swept", [])) - PATH_KEYS
    if not swept:
        return ""
    parts = []
    for override in OverridesParser.create().parse_overrides(list(job_overrides)):
        if override.key_or_group in swept:
            value = override.get_value_element_as_str().replace("/", "_")
            parts.append(f"{override.key_or_group}={value}")
    return ",".join(sorted(parts)) + "/" if parts else ""


def write_job_marker(
    sweep_dir: Path, token: str | None, job: int, run_dir: Path, status: str, error: str | None
) -> None:
    """Record how job number ``job`` of the sweep ``token`` ended (``finished``, ``skipped`` or
    ``failed``) and where it ran."""
    folder = sweep_dir / MARKER_DIR / str(token)
    folder.mkdir(parents=True, exist_ok=True)
    marker = {"sweep": token, "run_dir": str(run_dir), "status": status, "error": error}
    atomic_write_text(folder / f"{job}.json", json.dumps(marker) + "\n")


def sweep_jobs(sweep_dir: Path, token: str) -> list[tuple[Path, dict[str, Any]]]:
    """``(run directory, marker)`` of every job of the sweep with ``token``, sorted by path."""
    jobs = []
    for path in (sweep_dir / MARKER_DIR / token).glob("*.json"):
        try:
            marker = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(marker, dict) and marker.get("sweep") == token:
            jobs.append((Path(marker["run_dir"]), marker))
    return sorted(jobs, key=lambda job: str(job[0]))


class SweepSummary(Callback):
    """At the end of a multirun, print the runs' results and which runs failed; a failure
    makes ``pamdp train`` exit with status 1."""

    def __init__(self) -> None:
        self.token: str | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        self.token = uuid.uuid4().hex
        swept = swept_keys(config.hydra.overrides.task, config.hydra.sweeper.get("params"))
        sweep_file = {"token": self.token, "swept": swept}
        atomic_write_text(sweep_dir / TOKEN_FILE, json.dumps(sweep_file) + "\n")

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from pamdp.experiments.train import FAILED_RUNS, read_json, results_table

        if self.token is None:
            return
        sweep_dir = Path(config.hydra.sweep.dir)
        jobs = sweep_jobs(sweep_dir, self.token)
        statuses = [m.get("status") for _, m in jobs]
        failed = [(run_dir, m) for run_dir, m in jobs if m.get("status") == "failed"]
        # A job refused by its run directory left it alone: that summary is another run's.
        summaries = [
            summary
            for (run_dir, m) in jobs
            if (summary := read_json(run_dir / "summary.json")) is not None
            and (m.get("status") != "failed" or summary.get("status") == "failed")
        ]
        if summaries and len(jobs) <= MAX_TABLE_ROWS:
            print(results_table(summaries))
        print(
            f"Sweep {sweep_dir}: {len(jobs)} runs, {statuses.count('finished')} trained, "
            f"{statuses.count('skipped')} skipped (finished before), {len(failed)} failed."
        )
        if len(jobs) > MAX_TABLE_ROWS:
            print(f"Tables: pamdp report {sweep_dir}")
        if failed:
            print("Failed runs (re-run the same command to retry them):", file=sys.stderr)
            for run_dir, marker in failed:
                print(f"  {run_dir}: {marker.get('error')}", file=sys.stderr)
                FAILED_RUNS.append(f"{run_dir}: {marker.get('error')}")
