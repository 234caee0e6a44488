"""A run directory of ``pamdp train`` and a sweep's bookkeeping: which files a run has,
reading and writing them, its ``summary.json``, the results table, and the markers through
which the jobs of a sweep report.

A run directory holds

- ``.hydra/`` -- the composed configuration (Hydra's own files), ``config.yaml`` -- the same
  with the preset applied;
- ``eval.csv`` -- one row per periodic evaluation (:data:`pamdp.evaluation.EVAL_COLUMNS`);
- ``monitor/`` -- SB3 ``Monitor`` CSVs of the PAMDP training episodes, one per environment copy;
- ``tb/`` -- TensorBoard logs, one run per agent and session;
- ``best_model.zip`` (best evaluation so far), ``final_model.zip`` (end of training);
- ``checkpoint.zip`` and ``checkpoint.json`` -- the state after the latest evaluation: the
  agent, the number of PAMDP steps, the wall time so far, the Python/NumPy/torch random states
  and the run's configuration (and, with ``save_replay_buffer=true``, ``replay_<role>.pkl``);
- ``summary.json`` -- the run's status and results (:func:`summarize`), read by
  ``pamdp report``.

Every file is replaced atomically (written aside, then renamed), so a killed run never leaves a
half-written file.

Jobs of a sweep may run in other processes or on other machines (joblib, Slurm, Ray), so they
report through files: the sweep writes a fresh token, and the keys it varies (which name the
jobs' directories, :func:`variant_dir`), into the sweep directory when it starts; every job
writes a marker ``.pamdp_jobs/<token>/<job number>.json`` with its run directory and outcome
(:func:`write_job_marker`), and at the end the markers of the token are collected
(:func:`sweep_jobs`). Runs of earlier sweeps in the same directory are thereby told apart
without relying on clocks, two jobs that share a run directory are both counted, and a job
refused by its run directory leaves that directory as it was. Only one sweep should run in a
sweep directory at a time.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import platform
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pamdp.checks import one_line
from pamdp.evaluation import EVAL_COLUMNS, EvalLog
from pamdp.experiments.methods import method_id
from pamdp.save_util import atomic_write_text, pamdp_version

#: The format of ``checkpoint.json`` (the run's state beside the agent's own checkpoint,
#: whose format :mod:`pamdp.save_util` checks).
CHECKPOINT_META_FORMAT = 1


class RunDirConflict(ValueError):
    """The run directory holds what this run cannot continue from: a run of another
    configuration, or a damaged checkpoint. The directory is left as it was."""


# --- the files of a run ---------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RunFiles:
    """The files of one run directory."""

    root: Path

    @property
    def summary(self) -> Path:
        return self.root / "summary.json"

    @property
    def config(self) -> Path:
        """The run's whole configuration, its preset applied (``.hydra/`` has it as given)."""
        return self.root / "config.yaml"

    @property
    def eval_csv(self) -> Path:
        return self.root / "eval.csv"

    @property
    def checkpoint(self) -> Path:
        return self.root / "checkpoint.zip"

    @property
    def checkpoint_meta(self) -> Path:
        return self.root / "checkpoint.json"

    @property
    def best_model(self) -> Path:
        return self.root / "best_model.zip"

    @property
    def final_model(self) -> Path:
        return self.root / "final_model.zip"

    @property
    def monitor(self) -> Path:
        return self.root / "monitor"

    @property
    def tensorboard(self) -> Path:
        return self.root / "tb"

    @property
    def error(self) -> Path:
        return self.root / "error.txt"

    @property
    def hydra(self) -> Path:
        """Hydra's files: the configuration as given, Hydra's own and the overrides."""
        return self.root / ".hydra"

    def replay_buffer(self, role: str) -> Path:
        return self.root / f"replay_{role}.pkl"

    def results(self) -> list[Path]:
        """The files of an earlier attempt that hold results."""
        names = (self.eval_csv, self.checkpoint, self.best_model, self.final_model)
        return [path for path in names if path.exists()]

    def holds_run(self) -> bool:
        """Whether an earlier attempt left a run here (not only Hydra's files)."""
        return bool(self.results()) or self.summary.exists() or self.checkpoint_meta.exists()

    def clear(self) -> None:
        """Remove what an earlier, unresumable attempt left (never Hydra's files)."""
        for path in (
            self.eval_csv,
            self.best_model,
            self.final_model,
            self.checkpoint,
            self.checkpoint_meta,
            self.error,
            *self.root.glob("replay_*.pkl"),
        ):
            path.unlink(missing_ok=True)
        for directory in (self.monitor, self.tensorboard):
            shutil.rmtree(directory, ignore_errors=True)


def read_json(path: Path) -> dict[str, Any] | None:
    """The JSON object in ``path``, or ``None`` if it is missing or unreadable."""
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def write_json(path: Path, value: Mapping[str, Any]) -> None:
    """Write ``value`` as strict JSON (non-finite numbers as ``null``), atomically."""
    atomic_write_text(path, json.dumps(_finite(value), indent=2, allow_nan=False) + "\n")


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


# --- checkpoint.json ------------------------------------------------------------------------
#: What ``checkpoint.json`` holds besides ``format``.
_CHECKPOINT_KEYS = {"num_timesteps": int, "wall_time_s": float, "rng": dict, "config": dict}


def read_checkpoint_meta(files: RunFiles) -> dict[str, Any] | None:
    """The run's ``checkpoint.json``, or ``None`` if there is none.

    :raises RunDirConflict: if it is unreadable or incomplete, or ``checkpoint.zip`` is
        missing: resuming is impossible, and starting over would discard the run's results.
    """
    path = files.checkpoint_meta
    if not path.exists():
        return None
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        problem = f"is unreadable ({one_line(e, with_type=False)})"
    else:
        problem = _checkpoint_meta_problem(meta)
    if problem is None and not files.checkpoint.exists():
        problem = f"vouches for {files.checkpoint.name}, which is missing"
    if problem is not None:
        raise RunDirConflict(
            f"{path} {problem}, so the run in {files.root} cannot resume; delete {files.root} "
            "to start it over (its results are lost), or choose another output directory."
        )
    return meta


def _checkpoint_meta_problem(meta: Any) -> str | None:
    if not isinstance(meta, dict):
        return f"holds a JSON {type(meta).__name__}, not an object"
    if meta.get("format") != CHECKPOINT_META_FORMAT:
        return f"has format {meta.get('format')!r}, not {CHECKPOINT_META_FORMAT}"
    for key, kind in _CHECKPOINT_KEYS.items():
        value = meta.get(key)
        valid = isinstance(value, int | float) if kind is float else isinstance(value, kind)
        if key not in meta or isinstance(value, bool) or not valid:
            return f"has no valid {key!r} (a {kind.__name__})"
    return None


# --- logs -----------------------------------------------------------------------------------
def read_eval_rows(path: Path) -> list[dict[str, float]]:
    """The rows of an ``eval.csv`` (none if it does not exist)."""
    return EvalLog(path).rows if path.exists() else []


def truncate_eval_log(path: Path, timesteps: int) -> None:
    """Drop evaluations after ``timesteps`` (written after the checkpoint the run resumes
    from), so that the resumed run's evaluations follow on in order."""
    rows = read_eval_rows(path)
    kept = [row for row in rows if row["timesteps"] <= timesteps]
    if len(kept) == len(rows):
        return
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=EVAL_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in kept:
        writer.writerow({k: int(v) if k == "timesteps" else v for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def truncate_monitor_logs(directory: Path, steps_per_env: int) -> None:
    """Drop the training episodes that ended after ``steps_per_env`` steps of their
    environment copy (they belong to the steps the resumed run discards), so that the
    ``Monitor`` CSVs add up to the steps the run trained.

    The files are cut in place: the resumed run's ``Monitor`` has them open for appending.
    """
    for path in sorted(directory.glob("*.monitor.csv")):
        data = path.read_bytes()
        lines = data.splitlines(keepends=True)
        keep = sum(len(line) for line in lines[:2])  # the JSON header and the column names
        steps = 0
        for line in lines[2:]:
            try:
                steps += int(line.decode("utf-8").split(",")[1])
            except (IndexError, ValueError):
                break  # a line cut by a kill: drop it and what follows
            if steps > steps_per_env:
                break
            keep += len(line)
        if keep < len(data):
            os.truncate(path, keep)


# --- summary.json and the results table -----------------------------------------------------
def versions() -> dict[str, str]:
    """Versions of Python and the libraries that determine a run's numbers."""
    import gymnasium as gym
    import numpy as np
    import stable_baselines3
    import torch

    return {
        "python": platform.python_version(),
        "pamdp": pamdp_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
    }


def summarize(
    cfg: DictConfig,
    status: str,
    timesteps: int,
    wall_time_s: float,
    rows: Sequence[Mapping[str, float]],
    error: str | None = None,
    *,
    uses_pair: bool = True,
) -> dict[str, Any]:
    """The ``summary.json`` of a run.

    ``total_timesteps`` is the PAMDP steps trained, ``requested_timesteps`` the budget asked
    for (turns are whole rollouts, so an on-policy agent may train up to one rollout more).
    ``best_*`` is the evaluation with the highest mean return (the earliest of ties), its
    success rate included; ``final_*`` the last evaluation. Unknown values are ``null``.

    :param uses_pair: whether the method is made of the ``discrete`` and ``continuous`` agents
        (:func:`pamdp.experiments.methods.uses_pair`); otherwise they are recorded as ``null``.
    """
    best = max(rows, key=lambda r: r["mean_return"]) if rows else {}
    final = rows[-1] if rows else {}
    summary: dict[str, Any] = {
        "algo": cfg.algo.name,
        "env": cfg.env.id,
        "discrete": cfg.discrete.name if uses_pair else None,
        "continuous": cfg.continuous.name if uses_pair else None,
        "seed": int(cfg.seed),
        "preset": cfg.get("preset") if uses_pair else None,
        "status": status,
        "total_timesteps": int(timesteps),
        "requested_timesteps": None if cfg.total_timesteps is None else int(cfg.total_timesteps),
        "best_mean_return": best.get("mean_return"),
        "final_mean_return": final.get("mean_return"),
        "best_success_rate": best.get("success_rate"),
        "final_success_rate": final.get("success_rate"),
        "wall_time_s": round(float(wall_time_s), 3),
        "steps_per_s": round(timesteps / wall_time_s, 3) if wall_time_s > 0 else None,
        "versions": versions(),
    }
    if error is not None:
        summary["error"] = error
    return summary


def format_duration(seconds: Any) -> str:
    """``1m 05s``, ``42s``, or ``—`` if unknown."""
    if not _known(seconds):
        return "—"
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes}m {secs:02d}s" if minutes else f"{secs}s"


def _known(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def _number(value: Any, digits: int = 3) -> str:
    return f"{value:.{digits}f}" if _known(value) else "—"


def format_percent(value: Any) -> str:
    """``95%``, or ``—`` if unknown."""
    return f"{100 * value:.0f}%" if _known(value) else "—"


def results_table(summaries: Sequence[Mapping[str, Any]]) -> str:
    """A Markdown table of runs' summaries (one row each)."""
    header = (
        "| method | env | seed | status | steps | wall time | steps/s | best return | "
        "final return | best success | final success |"
    )
    lines = [header, "|" + "|".join("---" for _ in range(header.count("|") - 1)) + "|"]
    for s in summaries:
        cells = [
            method_id(str(s.get("algo", "?")), s.get("discrete"), s.get("continuous")),
            str(s.get("env", "?")),
            str(s.get("seed", "?")),
            str(s.get("status", "?")),
            str(s.get("total_timesteps", "—")),
            format_duration(s.get("wall_time_s")),
            _number(s.get("steps_per_s"), 0),
            _number(s.get("best_mean_return")),
            _number(s.get("final_mean_return")),
            format_percent(s.get("best_success_rate")),
            format_percent(s.get("final_success_rate")),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# --- sweep markers --------------------------------------------------------------------------
TOKEN_FILE = ".pamdp_sweep"
MARKER_DIR = ".pamdp_jobs"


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
