"""The Hydra callback that reports a multirun at its end: the runs' results and which runs
failed (the bookkeeping it reads is :mod:`pamdp.experiments.rundir`'s)."""

from __future__ import annotations

import json
import sys
import uuid
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from pamdp.experiments.rundir import (
    TOKEN_FILE,
    read_json,
    results_table,
    sweep_jobs,
    swept_keys,
)
from pamdp.save_util import atomic_write_text

#: Above this many runs the end-of-sweep table is left to ``pamdp report``.
MAX_TABLE_ROWS = 50
#: Runs that failed in this process: single runs (``pamdp train``) and, at the end of a
#: multirun, the failed jobs of the sweep. ``pamdp train`` exits with 1 if there are any.
FAILED_RUNS: list[str] = []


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
