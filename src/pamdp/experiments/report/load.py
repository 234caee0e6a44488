"""Reading sweep directories: the finished runs and their evaluation curves, and the run
directories left out (with why)."""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pamdp.envs import BENCHMARKS
from pamdp.evaluation import read_eval_csv
from pamdp.experiments.methods import HYBRID, method_display, method_id

_EVAL_COLUMNS = ("timesteps", "mean_return", "std_return", "success_rate")


class ReportError(RuntimeError):
    """A problem with the input that the user has to fix (e.g. a missing sweep directory)."""


class NoFinishedRunsError(ReportError):
    """The sweep directories hold no finished run."""


class MissingDependencyError(ReportError):
    """A library the report needs (rliable) cannot be imported."""


class ReportWarning(RuntimeWarning):
    """Something in the sweep was left out or is suspicious (skipped or duplicated runs)."""


@dataclass(frozen=True)
class SkippedRun:
    """A run directory that was not counted.

    :param path: The run directory.
    :param reason: Why it was skipped (e.g. ``status=failed``).
    """

    path: Path
    reason: str


@dataclass
class SweepData:
    """Everything read from the sweep directories.

    :param runs: One row per finished run (see :func:`load_runs`).
    :param curves: Evaluation curves in long format (see :func:`load_curves`).
    :param skipped: Run directories that were not counted.
    :param sweep_dirs: The sweep directories that were read.
    """

    runs: pd.DataFrame
    curves: pd.DataFrame
    skipped: list[SkippedRun] = field(default_factory=list)
    sweep_dirs: list[Path] = field(default_factory=list)


def env_slug(env: str) -> str:
    """Return the file-name form of an environment id (``Platform-v0`` → ``platform-v0``).

    :param env: Environment id.
    :returns: Lower-cased id, runs of characters other than letters, digits, ``.`` and ``-``
        replaced by ``-``.
    """
    slug = re.sub(r"[^a-z0-9.\-]+", "-", env.lower()).strip("-")
    return slug or "env"


def name_order(names: Iterable[str], known: Sequence[str]) -> list[str]:
    """Sort names: known ones in the given order first, then the rest alphabetically."""
    rank = {name: i for i, name in enumerate(known)}
    return sorted(set(names), key=lambda n: (rank.get(n, len(rank)), n))


def env_order(envs: Iterable[str]) -> list[str]:
    """Environments in report order: the paper's benchmarks first, then alphabetically."""
    return name_order(envs, BENCHMARKS)


def find_run_dirs(sweep_dir: Path) -> list[Path]:
    """Return every run directory (a directory holding ``summary.json``) below ``sweep_dir``.

    :param sweep_dir: A sweep directory (it may itself be a run directory).
    :returns: The run directories, sorted by path.
    :raises FileNotFoundError: If ``sweep_dir`` does not exist.
    :raises NotADirectoryError: If ``sweep_dir`` is not a directory.
    """
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.exists():
        raise FileNotFoundError(f"sweep directory does not exist: {sweep_dir}")
    if not sweep_dir.is_dir():
        raise NotADirectoryError(f"not a directory: {sweep_dir}")
    return sorted(p.parent for p in sweep_dir.rglob("summary.json") if p.is_file())


def _read_eval_csv(path: Path) -> pd.DataFrame:
    """Read ``eval.csv`` into a frame with the four contract columns (an empty one if absent).

    :raises ValueError: for a malformed row (:func:`pamdp.evaluation.read_eval_csv`).
    """
    rows = read_eval_csv(path) if path.is_file() else []
    out = pd.DataFrame(
        {c: pd.Series([row.get(c, np.nan) for row in rows], dtype=float) for c in _EVAL_COLUMNS}
    )
    return out.sort_values("timesteps", kind="stable").reset_index(drop=True)


def _as_float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _optional_name(value: Any) -> str | None:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return str(value)


def _run_identity(run_dir: Path) -> str | None:
    """What makes a run the run it is: the configuration ``pamdp train`` trained it with
    (``checkpoint.json``, which leaves out keys that do not change the numbers, such as
    ``device``), seed included; ``None`` if unknown."""
    try:
        config = json.loads((run_dir / "checkpoint.json").read_text(encoding="utf-8"))["config"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return json.dumps(config, sort_keys=True) if isinstance(config, dict) else None


def _read_run(run_dir: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    """Read one finished run; raises ``ValueError`` with the skip reason otherwise."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"unreadable summary.json ({exc})") from exc
    if not isinstance(summary, Mapping):
        raise ValueError("unreadable summary.json (not a JSON object)")
    status = summary.get("status")
    if status != "finished":
        raise ValueError(f"status={status}")
    missing = [k for k in ("algo", "env", "seed") if summary.get(k) is None]
    if missing:
        raise ValueError(f"summary.json lacks {', '.join(missing)}")
    algo = str(summary["algo"])
    discrete = _optional_name(summary.get("discrete"))
    continuous = _optional_name(summary.get("continuous"))
    if algo == HYBRID and (discrete is None or continuous is None):
        raise ValueError("hybrid run without a discrete and a continuous algorithm")
    if algo != HYBRID:
        discrete = continuous = None
    try:
        seed = int(summary["seed"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"seed is not an integer: {summary['seed']!r}") from exc
    try:
        evals = _read_eval_csv(run_dir / "eval.csv")
    except (OSError, ValueError) as exc:
        raise ValueError(f"unreadable eval.csv ({exc})") from exc

    if len(evals):
        ibest = int(evals["mean_return"].to_numpy().argmax())  # earliest among ties
        best = float(evals["mean_return"].iloc[ibest])
        final = float(evals["mean_return"].iloc[-1])
        best_success = float(evals["success_rate"].iloc[ibest])
        final_success = float(evals["success_rate"].iloc[-1])
        source = "eval.csv"
    else:
        best = _as_float(summary.get("best_mean_return"))
        final = _as_float(summary.get("final_mean_return"))
        best_success = _as_float(summary.get("best_success_rate"))
        final_success = _as_float(summary.get("final_success_rate"))
        source = "summary.json"
    record = {
        "algo": algo,
        "env": str(summary["env"]),
        "discrete": discrete,
        "continuous": continuous,
        "seed": seed,
        "method": method_id(algo, discrete, continuous),
        "label": method_display(algo, discrete, continuous),
        "kind": "pair" if algo == HYBRID else "baseline",
        "best": best,
        "final": final,
        "best_success": best_success,
        "final_success": final_success,
        "n_evals": len(evals),
        "success_in_evals": bool(np.isfinite(evals["success_rate"].to_numpy(float)).any()),
        "total_timesteps": _as_float(summary.get("total_timesteps")),
        "source": source,
        "path": str(run_dir),
    }
    return record, evals


_RUN_COLUMNS = (
    "run_id", "algo", "env", "discrete", "continuous", "seed", "method", "label", "kind",
    "best", "final", "best_success", "final_success", "n_evals", "success_in_evals",
    "total_timesteps", "source", "path",
)  # fmt: skip


_CURVE_COLUMNS = ("run_id", "timesteps", "mean_return", "success_rate")


def load_sweep(sweep_dirs: Sequence[Path | str]) -> SweepData:
    """Read every run directory below the sweep directories.

    Emits one :class:`ReportWarning` listing the skipped run directories, if any, and one for
    duplicated (method, environment, seed) combinations, which are all counted.

    :param sweep_dirs: One or more sweep directories.
    :returns: The finished runs, their curves and the skipped run directories.
    :raises FileNotFoundError: If a sweep directory does not exist.
    :raises NotADirectoryError: If a sweep directory is not a directory.
    :raises NoFinishedRunsError: If no finished run was found.
    """
    dirs = [Path(d) for d in sweep_dirs]
    if not dirs:
        raise ReportError("no sweep directory given")
    run_dirs: list[Path] = []
    for d in dirs:
        run_dirs.extend(r for r in find_run_dirs(d) if r not in run_dirs)

    records: list[dict[str, Any]] = []
    curves: list[pd.DataFrame] = []
    skipped: list[SkippedRun] = []
    counted: dict[str, Path] = {}  # run identity -> the directory counted for it
    for run_dir in run_dirs:
        try:
            record, evals = _read_run(run_dir)
        except ValueError as exc:
            skipped.append(SkippedRun(run_dir, str(exc)))
            continue
        identity = _run_identity(run_dir)
        if identity is not None and identity in counted:
            reason = f"a copy of {counted[identity]} (same configuration and seed)"
            skipped.append(SkippedRun(run_dir, reason))
            continue
        if identity is not None:
            counted[identity] = run_dir
        record["run_id"] = len(records)
        records.append(record)
        curve = evals[["timesteps", "mean_return", "success_rate"]].copy()
        curve.insert(0, "run_id", record["run_id"])
        curves.append(curve)

    if skipped:
        listing = "; ".join(f"{s.path} ({s.reason})" for s in skipped)
        warnings.warn(
            f"skipped {len(skipped)} run director{'y' if len(skipped) == 1 else 'ies'} "
            f"(not finished, or unreadable): {listing}",
            ReportWarning,
            stacklevel=2,
        )
    if not records:
        names = ", ".join(str(d) for d in dirs)
        detail = f" ({len(run_dirs)} run directories, all skipped)" if run_dirs else ""
        raise NoFinishedRunsError(f"no finished runs found in {names}{detail}")

    runs = pd.DataFrame.from_records(records, columns=list(_RUN_COLUMNS))
    runs["seed"] = runs["seed"].astype(int)
    # Seed order within a method, so aggregates do not depend on the directory layout.
    runs = runs.sort_values(["env", "kind", "method", "seed", "path"], kind="stable")
    runs = runs.reset_index(drop=True)
    dup = runs.duplicated(subset=["env", "method", "seed"], keep=False)
    if dup.any():
        combos = sorted({f"{r.label} on {r.env} seed {r.seed}" for r in runs[dup].itertuples()})
        warnings.warn(
            "several runs of one method, environment and seed, of different or unknown "
            f"configurations (all counted): {'; '.join(combos)}",
            ReportWarning,
            stacklevel=2,
        )
    curve_frame = (
        pd.concat(curves, ignore_index=True)
        if curves
        else pd.DataFrame(columns=list(_CURVE_COLUMNS))
    )
    curve_frame = curve_frame.astype(
        {"run_id": int, "timesteps": float, "mean_return": float, "success_rate": float}
    )
    return SweepData(runs=runs, curves=curve_frame, skipped=skipped, sweep_dirs=dirs)


def load_runs(sweep_dirs: Sequence[Path | str]) -> pd.DataFrame:
    """Return one row per finished run below the sweep directories.

    Columns: ``run_id``, ``algo``, ``env``, ``discrete``, ``continuous`` (``None`` for
    baselines), ``seed``, ``method`` (``dqn+sac`` or the baseline algo), ``label`` (``DQN–SAC``),
    ``kind`` (``pair``/``baseline``), ``best``, ``final``, ``best_success``, ``final_success``,
    ``n_evals``, ``success_in_evals`` (some row of ``eval.csv`` has a success rate),
    ``total_timesteps``, ``source`` (``eval.csv`` or ``summary.json``), ``path``.

    :param sweep_dirs: One or more sweep directories.
    :returns: The runs frame.
    :raises FileNotFoundError: If a sweep directory does not exist.
    :raises NoFinishedRunsError: If no finished run was found.
    """
    return load_sweep(sweep_dirs).runs


def load_curves(sweep_dirs: Sequence[Path | str]) -> pd.DataFrame:
    """Return the evaluation curves of the finished runs in long format.

    Columns: ``run_id`` (joins :func:`load_runs`), ``timesteps``, ``mean_return``,
    ``success_rate``; one row per evaluation, sorted by timesteps within a run.

    :param sweep_dirs: One or more sweep directories.
    :returns: The curves frame.
    :raises FileNotFoundError: If a sweep directory does not exist.
    :raises NoFinishedRunsError: If no finished run was found.
    """
    return load_sweep(sweep_dirs).curves
