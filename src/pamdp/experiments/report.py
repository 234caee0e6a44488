"""``pamdp report``: turn a sweep's run directories into the paper's tables and figures.

Input
-----
A *sweep directory* holds run directories at any depth (Hydra's multirun layout ``SWEEP/0/``,
``SWEEP/1/``, ... or nested deeper). A *run directory* is any directory that contains a
``summary.json``; next to it the trainer writes ``eval.csv`` (header
``timesteps,mean_return,std_return,success_rate``, further columns ignored, one row per periodic
evaluation, timesteps counted in PAMDP steps). Only runs whose ``summary.json`` says
``"status": "finished"`` are counted; every other run directory (``running``, ``failed``, an
unreadable ``summary.json`` or ``eval.csv``, an ``eval.csv`` with a malformed row) is *skipped*:
it is listed with its path and reason in the report and announced with a :class:`ReportWarning`
(a :class:`RuntimeWarning`). A run is identified by its configuration and seed (the ``config``
of its ``checkpoint.json``): a copy of a run already counted (the same sweep given twice, a
copied directory) is skipped too; runs of one method, environment and seed whose
configurations differ or are unknown are all counted, with a warning.

Per-run metrics
---------------
``eval.csv`` is the source of truth; ``summary.json`` is used only when ``eval.csv`` is missing or
has no rows.

* **best** -- the maximum over evaluations of the mean evaluation return (the paper's metric).
* **final** -- the mean evaluation return of the last evaluation.
* **best_success** -- the success rate (for Goal: P(goal), the fraction of evaluation episodes that
  scored) *of the evaluation with the best mean return* (the earliest one if several tie).
* **final_success** -- the success rate of the last evaluation.

Tables
------
For every environment and every metric there is one table set (Markdown, CSV and LaTeX):

* **best**, **final**, and -- for Goal environments (id starting with ``Goal``; labelled P(goal))
  and any other environment whose ``eval.csv`` files have success rates -- **success_best**,
  **success_final**: the cell is ``mean ± std`` over seeds, with the
  *sample* standard deviation (``ddof=1``). A cell backed by a single seed shows the mean followed
  by ``(n=1)`` instead of a spread, since the sample std is undefined for one value.
* **iqm_best**, **iqm_final**: the interquartile mean (IQM) over seeds with a 95 % percentile
  stratified-bootstrap confidence interval, ``IQM [low, high]``, computed with ``rliable``
  (:func:`rliable.library.get_interval_estimates` with :func:`rliable.metrics.aggregate_iqm`; the
  score matrix of one method is ``(n_seeds, 1)``, a single task). Following Agarwal et al. (2021),
  the IQM is the 25 %-trimmed mean (:func:`scipy.stats.trim_mean` with ``0.25``), which trims
  ``floor(n / 4)`` values from each end -- so for fewer than 4 seeds it equals the plain mean.
  The bootstrap is deterministic: every method is resampled from the same fixed seed (``--seed``);
  ``rliable`` draws its resampling indices from NumPy's *global* random state, so that state is
  seeded for the call and restored afterwards.

Layout: rows are the discrete algorithm, columns the continuous algorithm of a hybrid pair (``—``
marks a pair that was not run). Baselines (P-DQN, MP-DQN, Q-PAMDP, PA-DDPG and any other non-hybrid
``algo``) have no such pair: in Markdown they form a separate two-column table (``Baseline``,
value) right below the grid; in LaTeX they are extra rows after a ``\\midrule``, labelled by the
algorithm, with the value spanning all continuous columns (``\\multicolumn``). The CSV is tidy and
numeric (one row per method: ``kind``, ``method``, ``discrete``, ``continuous``, ``n``, ``mean``,
``std`` and, for IQM tables, ``iqm``, ``ci_low``, ``ci_high``).

Learning curves
---------------
One panel per environment: the time-windowed moving average of the mean evaluation return against
PAMDP timesteps. The moving average at an evaluation at timestep ``t`` is the mean of the
evaluations with timesteps in the trailing window ``(t - W, t]`` (so ``W = 0`` means no smoothing);
the default ``W`` is 5 % of the largest evaluation timestep in that environment. Seeds of one method
are put on a common grid of 200 timesteps spanning the range covered by *all* of its seeds
(linear interpolation of each seed's moving average; nothing is extrapolated beyond a run's first
or last evaluation), and the curve is the mean over seeds with a 95 % normal-approximation
confidence band, ``mean ± 1.96 · SE`` with ``SE = std(ddof=1) / sqrt(n)`` (no band for one seed;
with few seeds this band is optimistic). Shown are the top-k hybrid pairs by mean best return
(``--top-k``, default 3) and all baselines.

Output files (in ``--out``, default ``FIRST_SWEEP_DIR/report/``)
-----------------------------------------------------------------
* ``report.md`` -- every table plus the skipped runs (also printed to stdout);
* ``runs.csv`` -- one row per counted run (its per-run metrics and path);
* ``{env}_{metric}.md``, ``.csv``, ``.tex`` -- ``{env}`` is the environment id lower-cased with
  every run of other characters than letters, digits, ``.`` and ``-`` replaced by ``-``
  (``Platform-v0`` → ``platform-v0``), ``{metric}`` one of ``best``, ``final``, ``iqm_best``,
  ``iqm_final``, ``success_best``, ``success_final``;
* ``learning_curves.png`` and ``learning_curves.pdf`` (unless ``--no-plots``).

Command line
------------
``pamdp report SWEEP_DIR [SWEEP_DIR ...] [--out DIR] [--top-k 3] [--window W] [--no-plots]
[--reps 10000] [--seed 0] [--decimals 3]`` prints ``report.md`` to stdout, warnings to stderr, and
exits with 0, with 2 on an input error (a sweep directory that does not exist, no finished run)
and with 1 when rliable cannot be imported. ``--reps`` is the number of bootstrap replications
(about 0.12 ms each per method and IQM table on one core).

Reference
---------
R. Agarwal, M. Schwarzer, P. S. Castro, A. Courville and M. G. Bellemare. *Deep Reinforcement
Learning at the Edge of the Statistical Precipice.* NeurIPS 2021 (IQM and stratified bootstrap
confidence intervals; the ``rliable`` library).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "BASELINE_ALGOS",
    "DISPLAY_NAMES",
    "METRICS",
    "Metric",
    "MissingDependencyError",
    "NoFinishedRunsError",
    "ReportError",
    "ReportResult",
    "ReportWarning",
    "SkippedRun",
    "SweepData",
    "TableSet",
    "build_report",
    "build_tables",
    "display_name",
    "env_slug",
    "find_run_dirs",
    "iqm_with_ci",
    "learning_curve_stats",
    "load_curves",
    "load_runs",
    "load_sweep",
    "main",
    "method_label",
    "plot_learning_curves",
    "time_window_average",
]

#: Display names of algorithms; an unknown name is shown upper-cased.
DISPLAY_NAMES: dict[str, str] = {
    "dqn": "DQN",
    "qrdqn": "QR-DQN",
    "ppo": "PPO",
    "a2c": "A2C",
    "sac": "SAC",
    "td3": "TD3",
    "ddpg": "DDPG",
    "tqc": "TQC",
    "crossq": "CrossQ",
    "pdqn": "P-DQN",
    "mpdqn": "MP-DQN",
    "qpamdp": "Q-PAMDP",
    "paddpg": "PA-DDPG",
}

#: The baselines in the order they are listed; any other non-``hybrid`` algo follows them.
BASELINE_ALGOS: tuple[str, ...] = ("pdqn", "mpdqn", "qpamdp", "paddpg")

_HYBRID = "hybrid"
_MISSING_CELL = "—"
_EVAL_COLUMNS = ("timesteps", "mean_return", "std_return", "success_rate")
_ENV_ORDER = ("Platform-v0", "Goal-v0")
_CURVE_POINTS = 200
_Z95 = 1.959963984540054


class ReportError(RuntimeError):
    """A problem with the input that the user has to fix (e.g. a missing sweep directory)."""


class NoFinishedRunsError(ReportError):
    """The sweep directories hold no finished run."""


class MissingDependencyError(ReportError):
    """A library the report needs (rliable) cannot be imported."""


class ReportWarning(RuntimeWarning):
    """Something in the sweep was left out or is suspicious (skipped or duplicated runs)."""


@dataclass(frozen=True)
class Metric:
    """One reported metric.

    :param key: Short name used in file names (``best``, ``iqm_final``, ...).
    :param column: The column of the runs frame it aggregates.
    :param title: Human-readable title.
    :param iqm: ``True`` for IQM with bootstrap CI cells, ``False`` for ``mean ± std`` cells.
    :param success: ``True`` for success-rate metrics (only reported where success rates exist).
    """

    key: str
    column: str
    title: str
    iqm: bool = False
    success: bool = False


#: All metrics, in report order.
METRICS: tuple[Metric, ...] = (
    Metric("best", "best", "Best return"),
    Metric("final", "final", "Final return"),
    Metric("iqm_best", "best", "IQM of best return", iqm=True),
    Metric("iqm_final", "final", "IQM of final return", iqm=True),
    Metric("success_best", "best_success", "{success} of the best evaluation", success=True),
    Metric("success_final", "final_success", "Final {success}", success=True),
)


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


# --------------------------------------------------------------------------------------------
# Names
# --------------------------------------------------------------------------------------------


def display_name(name: str) -> str:
    """Return the display name of an algorithm (``dqn`` → ``DQN``, ``pdqn`` → ``P-DQN``).

    :param name: Algorithm name as written in ``summary.json``.
    :returns: The display name; unknown names are upper-cased.
    """
    return DISPLAY_NAMES.get(name.lower(), name.upper())


def method_label(algo: str, discrete: str | None = None, continuous: str | None = None) -> str:
    """Return the display label of a method: ``DQN–SAC`` for a hybrid pair, ``P-DQN`` otherwise.

    :param algo: ``hybrid`` or a baseline name.
    :param discrete: Discrete algorithm of a hybrid pair.
    :param continuous: Continuous algorithm of a hybrid pair.
    :returns: The label (the pair is joined by an en dash).
    """
    if algo == _HYBRID:
        return f"{display_name(str(discrete))}–{display_name(str(continuous))}"
    return display_name(algo)


def env_slug(env: str) -> str:
    """Return the file-name form of an environment id (``Platform-v0`` → ``platform-v0``).

    :param env: Environment id.
    :returns: Lower-cased id, runs of characters other than letters, digits, ``.`` and ``-``
        replaced by ``-``.
    """
    slug = re.sub(r"[^a-z0-9.\-]+", "-", env.lower()).strip("-")
    return slug or "env"


def _name_order(names: Iterable[str], known: Sequence[str]) -> list[str]:
    """Sort names: known ones in the given order first, then the rest alphabetically."""
    rank = {name: i for i, name in enumerate(known)}
    return sorted(set(names), key=lambda n: (rank.get(n, len(rank)), n))


def _env_order(envs: Iterable[str]) -> list[str]:
    return _name_order(envs, _ENV_ORDER)


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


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
    from pamdp.evaluation import read_eval_csv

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
    if algo == _HYBRID and (discrete is None or continuous is None):
        raise ValueError("hybrid run without a discrete and a continuous algorithm")
    if algo != _HYBRID:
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
        "method": f"{discrete}+{continuous}" if algo == _HYBRID else algo,
        "label": method_label(algo, discrete, continuous),
        "kind": "pair" if algo == _HYBRID else "baseline",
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


# --------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------


def _import_rliable() -> tuple[Any, Any]:
    try:
        from rliable import library, metrics
    except Exception as exc:  # arch/pandas incompatibilities surface as TypeError etc.
        raise MissingDependencyError(
            f"rliable cannot be imported ({type(exc).__name__}: {exc}); rliable 1.2 needs "
            "arch<8, and arch 7 does not import with pandas>=3: install pandas<3"
        ) from exc
    return library, metrics


def iqm_with_ci(
    scores: Mapping[str, Sequence[float] | np.ndarray],
    *,
    reps: int = 10_000,
    seed: int = 0,
    confidence: float = 0.95,
) -> dict[str, tuple[float, float, float]]:
    """Interquartile mean and stratified-bootstrap confidence interval per method, via rliable.

    Each method's scores form a ``(n_seeds, 1)`` score matrix (one task). NaN scores are dropped.
    Every method is bootstrapped from the same fixed seed, so the result for a method depends only
    on its own scores, ``reps``, ``seed`` and ``confidence``. rliable's stratified bootstrap draws
    its indices from NumPy's global random state: it is seeded for the call and restored after.

    :param scores: Method name → per-seed scores.
    :param reps: Number of bootstrap replications.
    :param seed: Seed of the bootstrap.
    :param confidence: Coverage of the (percentile) interval.
    :returns: Method name → ``(iqm, ci_low, ci_high)``; NaNs for a method without scores.
    :raises MissingDependencyError: If rliable cannot be imported.
    """
    library, metrics = _import_rliable()

    def aggregate(matrix: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(matrix)])

    out: dict[str, tuple[float, float, float]] = {}
    for name, values in scores.items():
        arr = np.asarray(values, dtype=float)
        arr = arr[~np.isnan(arr)]
        if arr.size == 0:
            out[name] = (math.nan, math.nan, math.nan)
            continue
        matrix = arr.reshape(-1, 1)
        state = np.random.get_state()  # noqa: NPY002 -- rliable uses the global RNG
        try:
            np.random.seed(seed)  # noqa: NPY002
            point, interval = library.get_interval_estimates(
                {name: matrix},
                aggregate,
                reps=reps,
                confidence_interval_size=confidence,
            )
        finally:
            np.random.set_state(state)  # noqa: NPY002
        ci = np.asarray(interval[name], dtype=float).ravel()
        out[name] = (float(np.asarray(point[name]).ravel()[0]), float(ci[0]), float(ci[1]))
    return out


def _has_success(env: str, runs: pd.DataFrame) -> bool:
    """Success tables for Goal environments and wherever ``eval.csv`` holds success rates."""
    return env.lower().startswith("goal") or bool(runs["success_in_evals"].any())


def _success_word(env: str) -> str:
    return "P(goal)" if env.lower().startswith("goal") else "success rate"


def metric_stats(
    runs: pd.DataFrame, metric: Metric, *, reps: int = 10_000, seed: int = 0
) -> pd.DataFrame:
    """Aggregate one metric over seeds for every method of the given runs (one environment).

    :param runs: Runs frame (as from :func:`load_runs`) restricted to one environment.
    :param metric: The metric.
    :param reps: Bootstrap replications (IQM metrics only).
    :param seed: Bootstrap seed (IQM metrics only).
    :returns: Tidy frame, one row per method: ``kind``, ``method``, ``label``, ``discrete``,
        ``continuous``, ``n``, ``mean``, ``std`` (sample, NaN for ``n < 2``) and for IQM metrics
        ``iqm``, ``ci_low``, ``ci_high``. Pairs first (by discrete, then continuous), then
        baselines.
    """
    rows: list[dict[str, Any]] = []
    for method, group in runs.groupby("method", sort=False):
        first = group.iloc[0]
        values = group[metric.column].to_numpy(float)
        values = values[~np.isnan(values)]
        n = int(values.size)
        rows.append(
            {
                "kind": first["kind"],
                "method": method,
                "label": first["label"],
                "discrete": first["discrete"] if first["kind"] == "pair" else None,
                "continuous": first["continuous"] if first["kind"] == "pair" else None,
                "n": n,
                "mean": float(values.mean()) if n else math.nan,
                "std": float(values.std(ddof=1)) if n > 1 else math.nan,
                "_values": values,
            }
        )
    stats = pd.DataFrame(rows)
    if stats.empty:
        return stats
    disc_order = _name_order(
        stats.loc[stats.kind == "pair", "discrete"], list(DISPLAY_NAMES)
    )
    cont_order = _name_order(
        stats.loc[stats.kind == "pair", "continuous"], list(DISPLAY_NAMES)
    )
    base_order = _name_order(stats.loc[stats.kind == "baseline", "method"], BASELINE_ALGOS)

    def sort_key(row: pd.Series) -> tuple[int, int, int]:
        if row["kind"] == "pair":
            return (0, disc_order.index(row["discrete"]), cont_order.index(row["continuous"]))
        return (1, base_order.index(row["method"]), 0)

    stats = stats.iloc[sorted(range(len(stats)), key=lambda i: sort_key(stats.iloc[i]))]
    stats = stats.reset_index(drop=True)
    if metric.iqm:
        est = iqm_with_ci(dict(zip(stats["method"], stats["_values"])), reps=reps, seed=seed)
        stats["iqm"] = [est[m][0] for m in stats["method"]]
        stats["ci_low"] = [est[m][1] for m in stats["method"]]
        stats["ci_high"] = [est[m][2] for m in stats["method"]]
    return stats.drop(columns="_values")


# --------------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------------


@dataclass
class TableSet:
    """One metric of one environment: a pair grid plus the baselines.

    :param env: Environment id.
    :param metric: The metric.
    :param title: Table title.
    :param caption: One-sentence description of the cells.
    :param grid: Formatted cells; index = discrete display names, columns = continuous ones.
    :param baselines: Formatted cells indexed by baseline display name.
    :param stats: The numeric tidy frame (see :func:`metric_stats`), written as CSV.
    """

    env: str
    metric: Metric
    title: str
    caption: str
    grid: pd.DataFrame
    baselines: pd.Series
    stats: pd.DataFrame

    @property
    def stem(self) -> str:
        """File stem, e.g. ``platform-v0_best``."""
        return f"{env_slug(self.env)}_{self.metric.key}"


def _format_cell(row: pd.Series, metric: Metric, decimals: int) -> str:
    if row["n"] == 0:
        return _MISSING_CELL
    if metric.iqm:
        return (
            f"{row['iqm']:.{decimals}f} [{row['ci_low']:.{decimals}f}, "
            f"{row['ci_high']:.{decimals}f}]"
        )
    if row["n"] == 1:
        return f"{row['mean']:.{decimals}f} (n=1)"
    return f"{row['mean']:.{decimals}f} ± {row['std']:.{decimals}f}"


def _seed_phrase(stats: pd.DataFrame) -> str:
    counts = sorted(set(int(n) for n in stats["n"] if n > 0))
    if not counts:
        return "no seeds"
    if len(counts) == 1:
        return f"{counts[0]} seed{'s' if counts[0] != 1 else ''}"
    return f"{counts[0]}–{counts[-1]} seeds (n per cell in the CSV)"


def _caption(env: str, metric: Metric, stats: pd.DataFrame, reps: int) -> str:
    what = {
        "best": "the maximum over evaluations of the mean evaluation return",
        "final": "the mean evaluation return of the last evaluation",
        "best_success": f"the {_success_word(env)} of the evaluation with the best mean return",
        "final_success": f"the {_success_word(env)} of the last evaluation",
    }[metric.column]
    seeds = _seed_phrase(stats)
    if metric.iqm:
        return (
            f"{env}: interquartile mean over {seeds} of {what}, with 95 % stratified-bootstrap "
            f"confidence interval [low, high] ({reps} replications; Agarwal et al. 2021)."
        )
    return f"{env}: {what}, mean ± sample std (ddof=1) over {seeds}."


def build_tables(
    runs: pd.DataFrame, *, reps: int = 10_000, seed: int = 0, decimals: int = 3
) -> list[TableSet]:
    """Build every table set: per environment, every applicable metric of :data:`METRICS`.

    Success-rate tables are built for Goal environments (id starting with ``Goal``) and for any
    other environment where some run's ``eval.csv`` has a success rate.

    :param runs: Runs frame from :func:`load_runs`.
    :param reps: Bootstrap replications for IQM tables.
    :param seed: Bootstrap seed.
    :param decimals: Decimals shown in the formatted cells.
    :returns: The table sets, environment by environment, in :data:`METRICS` order.
    """
    tables: list[TableSet] = []
    for env in _env_order(runs["env"].unique()):
        env_runs = runs[runs["env"] == env]
        for metric in METRICS:
            if metric.success and not _has_success(env, env_runs):
                continue
            stats = metric_stats(env_runs, metric, reps=reps, seed=seed)
            cells = stats.apply(_format_cell, axis=1, args=(metric, decimals))
            pairs = stats["kind"] == "pair"
            disc = [display_name(d) for d in dict.fromkeys(stats.loc[pairs, "discrete"])]
            cont = _name_order(stats.loc[pairs, "continuous"], list(DISPLAY_NAMES))
            cont = [display_name(c) for c in cont]
            grid = pd.DataFrame(_MISSING_CELL, index=disc, columns=cont, dtype=object)
            for i in stats.index[pairs]:
                d = display_name(stats.at[i, "discrete"])
                c = display_name(stats.at[i, "continuous"])
                grid.at[d, c] = cells[i]
            baselines = pd.Series(
                list(cells[~pairs]), index=list(stats.loc[~pairs, "label"]), dtype=object
            )
            title = metric.title.format(success=_success_word(env))
            title = title[0].upper() + title[1:]
            tables.append(
                TableSet(
                    env=env,
                    metric=metric,
                    title=title,
                    caption=_caption(env, metric, stats, reps),
                    grid=grid,
                    baselines=baselines,
                    stats=stats,
                )
            )
    return tables


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|")


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(_md_escape(h) for h in header) + " |"]
    lines.append("| " + " | ".join(["---"] + [":-:"] * (len(header) - 1)) + " |")
    lines.extend("| " + " | ".join(_md_escape(c) for c in row) + " |" for row in rows)
    return "\n".join(lines)


def table_markdown(table: TableSet, heading_level: int = 3) -> str:
    """Render a table set as Markdown: heading, caption, pair grid, baselines table.

    :param table: The table set.
    :param heading_level: Level of its ``#`` heading.
    :returns: Markdown text (ends without a newline).
    """
    parts = [f"{'#' * heading_level} {table.env} — {table.title}", "", table.caption]
    if not table.grid.empty:
        header = ["Discrete / Continuous", *table.grid.columns]
        rows = [[d, *table.grid.loc[d]] for d in table.grid.index]
        parts += ["", _md_table(header, rows)]
    if len(table.baselines):
        rows = [[name, cell] for name, cell in table.baselines.items()]
        parts += ["", _md_table(["Baseline", table.title], rows)]
    return "\n".join(parts)


_LATEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}
_LATEX_UNICODE = {"±": r"$\pm$", "–": "--", "—": "---", "→": r"$\rightarrow$"}


def _latex(text: str) -> str:
    out = "".join(_LATEX_SPECIAL.get(ch, ch) for ch in str(text))
    for uni, tex in _LATEX_UNICODE.items():
        out = out.replace(uni, tex)
    return out


def table_latex(table: TableSet) -> str:
    """Render a table set as a LaTeX ``table`` float (needs ``\\usepackage{booktabs}``).

    Pairs form the grid; baselines follow a ``\\midrule``, labelled by the algorithm, their value
    spanning all continuous columns.

    :param table: The table set.
    :returns: LaTeX source ending with a newline.
    """
    ncont = max(len(table.grid.columns), 1)
    lines = [
        "% Generated by `pamdp report`; needs \\usepackage{booktabs}.",
        "\\begin{table}[t]",
        "  \\centering",
        f"  \\caption{{{_latex(table.caption)}}}",
        f"  \\label{{tab:{table.stem}}}",
        f"  \\begin{{tabular}}{{l{'c' * ncont}}}",
        "    \\toprule",
    ]
    if len(table.grid.columns):
        cols = " & ".join(_latex(c) for c in table.grid.columns)
        lines.append(f"    Discrete / Continuous & {cols} \\\\")
    else:
        lines.append(f"    Method & {_latex(table.title)} \\\\")
    lines.append("    \\midrule")
    for d in table.grid.index:
        cells = " & ".join(_latex(c) for c in table.grid.loc[d])
        lines.append(f"    {_latex(d)} & {cells} \\\\")
    if len(table.baselines):
        if len(table.grid.index):
            lines.append("    \\midrule")
        for name, cell in table.baselines.items():
            lines.append(
                f"    {_latex(name)} & \\multicolumn{{{ncont}}}{{c}}{{{_latex(cell)}}} \\\\"
            )
    lines += ["    \\bottomrule", "  \\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Learning curves
# --------------------------------------------------------------------------------------------


def time_window_average(
    timesteps: Sequence[float] | np.ndarray, values: Sequence[float] | np.ndarray, window: float
) -> np.ndarray:
    """Trailing moving average over a window measured in timesteps.

    The result at the ``i``-th point is the mean of the values whose timestep lies in
    ``(timesteps[i] - window, timesteps[i]]``; ``window = 0`` returns the values unchanged.

    :param timesteps: Non-decreasing timesteps.
    :param values: Values at those timesteps.
    :param window: Window length in timesteps (``>= 0``).
    :returns: The moving average, one value per input point.
    :raises ValueError: On a negative window, mismatched lengths or decreasing timesteps.
    """
    t = np.asarray(timesteps, dtype=float)
    v = np.asarray(values, dtype=float)
    if window < 0:
        raise ValueError(f"window must be >= 0, got {window}")
    if t.shape != v.shape or t.ndim != 1:
        raise ValueError("timesteps and values must be 1-D and of equal length")
    if np.any(np.diff(t) < 0):
        raise ValueError("timesteps must be non-decreasing")
    csum = np.concatenate([[0.0], np.cumsum(v)])
    hi = np.searchsorted(t, t, side="right")
    # (t - window, t], widened to hold the evaluation(s) at t itself when window == 0.
    lo = np.minimum(np.searchsorted(t, t - window, side="right"), np.searchsorted(t, t, "left"))
    return (csum[hi] - csum[lo]) / (hi - lo)


def _default_window(env_curves: pd.DataFrame) -> float:
    tmax = float(env_curves["timesteps"].max()) if len(env_curves) else 0.0
    return 0.05 * max(tmax, 0.0)


def learning_curve_stats(
    runs: pd.DataFrame,
    curves: pd.DataFrame,
    *,
    window: float,
    n_points: int = _CURVE_POINTS,
) -> pd.DataFrame:
    """Mean smoothed learning curve and 95 % band of every method, on a common grid per method.

    Each run's curve is smoothed with :func:`time_window_average`, then interpolated onto
    ``n_points`` timesteps spanning the range that *all* runs of the method cover (no
    extrapolation). The band is ``mean ± 1.96 · std(ddof=1) / sqrt(n)`` (equal to the mean for
    one run). Methods whose runs have no evaluations, or whose runs' ranges do not overlap, are
    left out.

    :param runs: Runs frame (:func:`load_runs`), typically one environment.
    :param curves: Curves frame (:func:`load_curves`).
    :param window: Moving-average window in timesteps.
    :param n_points: Grid size per method.
    :returns: Long frame: ``method``, ``label``, ``kind``, ``timesteps``, ``mean``, ``low``,
        ``high``, ``n``.
    """
    frames: list[pd.DataFrame] = []
    by_run = {rid: g for rid, g in curves.groupby("run_id")}
    for method, group in runs.groupby("method", sort=False):
        smoothed = []
        for rid in group["run_id"]:
            c = by_run.get(rid)
            if c is None or c.empty:
                continue
            t = c["timesteps"].to_numpy(float)
            smoothed.append((t, time_window_average(t, c["mean_return"].to_numpy(float), window)))
        if not smoothed:
            continue
        lo = max(t[0] for t, _ in smoothed)
        hi = min(t[-1] for t, _ in smoothed)
        if lo > hi:
            continue
        grid = np.linspace(lo, hi, n_points) if hi > lo else np.array([lo])
        ys = np.vstack([np.interp(grid, t, y) for t, y in smoothed])
        n = ys.shape[0]
        mean = ys.mean(axis=0)
        half = _Z95 * ys.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.zeros_like(mean)
        frames.append(
            pd.DataFrame(
                {
                    "method": method,
                    "label": group["label"].iloc[0],
                    "kind": group["kind"].iloc[0],
                    "timesteps": grid,
                    "mean": mean,
                    "low": mean - half,
                    "high": mean + half,
                    "n": n,
                }
            )
        )
    columns = ["method", "label", "kind", "timesteps", "mean", "low", "high", "n"]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns)


def _top_methods(env_runs: pd.DataFrame, top_k: int) -> list[str]:
    """Top-k pairs by mean best return (ties by label), then all baselines in standard order."""
    pairs = env_runs[env_runs["kind"] == "pair"]
    means = pairs.groupby("method").agg(best=("best", "mean"), label=("label", "first"))
    means = means.assign(neg=-means["best"]).sort_values(["neg", "label"])
    chosen = list(means.index[: max(top_k, 0)])
    base = env_runs.loc[env_runs["kind"] == "baseline", "method"]
    return chosen + _name_order(base, BASELINE_ALGOS)


def _format_steps(x: float, _pos: object = None) -> str:
    if abs(x) >= 1e6:
        return f"{x / 1e6:.3g}M"
    if abs(x) >= 1e3:
        return f"{x / 1e3:.3g}k"
    return f"{x:.3g}"


def plot_learning_curves(
    runs: pd.DataFrame,
    curves: pd.DataFrame,
    out_paths: Sequence[Path | str],
    *,
    top_k: int = 3,
    window: float | None = None,
) -> list[Path]:
    """Plot one panel per environment and save the figure to every path (PNG, PDF, ...).

    Shown per panel: the top-k hybrid pairs by mean best return and all baselines, as the mean
    over seeds of the time-windowed moving average (see :func:`learning_curve_stats`) with a 95 %
    band. A method keeps its colour in every panel; baselines are dashed.

    :param runs: Runs frame (:func:`load_runs`).
    :param curves: Curves frame (:func:`load_curves`).
    :param out_paths: Files to write; the format follows the suffix.
    :param top_k: Number of hybrid pairs per panel.
    :param window: Moving-average window in timesteps; ``None`` = 5 % of the environment's
        largest evaluation timestep.
    :returns: The written paths.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    envs = _env_order(runs["env"].unique())
    panels: list[tuple[str, pd.DataFrame, float]] = []
    shown: list[str] = []
    for env in envs:
        env_runs = runs[runs["env"] == env]
        chosen = _top_methods(env_runs, top_k)
        env_curves = curves[curves["run_id"].isin(env_runs["run_id"])]
        w = _default_window(env_curves) if window is None else float(window)
        stats = learning_curve_stats(
            env_runs[env_runs["method"].isin(chosen)], env_curves, window=w
        )
        order = [m for m in chosen if m in set(stats["method"])]
        shown.extend(m for m in order if m not in shown)
        panels.append((env, stats.assign(_o=stats["method"].map(order.index)), w))

    palette = [
        "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
        "#882255", "#117733", "#999933", "#6699CC", "#AA4499",
    ]  # Okabe-Ito first: colour-blind safe
    colours = {m: palette[i % len(palette)] for i, m in enumerate(shown)}

    ncols = len(panels)
    fig = Figure(figsize=(4.8 * ncols, 4.4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    for ax, (env, stats, w) in zip(axes, panels):
        for method, s in sorted(stats.groupby("method"), key=lambda kv: kv[1]["_o"].iloc[0]):
            label = f"{s['label'].iloc[0]} (n={int(s['n'].iloc[0])})"
            style = "--" if s["kind"].iloc[0] == "baseline" else "-"
            x = s["timesteps"].to_numpy(float)
            colour = colours[method]
            mean = s["mean"].to_numpy(float)
            low, high = s["low"].to_numpy(float), s["high"].to_numpy(float)
            if len(x) == 1:
                yerr = np.vstack([mean - low, high - mean])
                ax.errorbar(x, mean, yerr=yerr, fmt="o", color=colour, label=label, capsize=3)
                continue
            ax.plot(x, mean, style, color=colour, lw=1.8, label=label)
            ax.fill_between(x, low, high, color=colour, alpha=0.2, lw=0)
        ax.set_title(env, fontsize=12)
        ax.set_xlabel("PAMDP timesteps", fontsize=10)
        ax.set_ylabel("Mean evaluation return", fontsize=10)
        ax.xaxis.set_major_formatter(FuncFormatter(_format_steps))
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.tick_params(labelsize=9)
        ax.grid(True, alpha=0.3, lw=0.6)
        ax.spines[["top", "right"]].set_visible(False)
        if stats.empty:
            ax.text(0.5, 0.5, "no evaluations", ha="center", va="center", transform=ax.transAxes)
        else:
            # Below the panel: never hides a curve, whatever their shapes.
            ax.legend(
                fontsize=8,
                title=f"mean ± 95 % CI over seeds; moving-average window {_format_steps(w)} steps",
                title_fontsize=8,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.2),
                ncols=2,
                frameon=False,
            )
    written = []
    for path in out_paths:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=200)
        written.append(path)
    return written


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


@dataclass
class ReportResult:
    """What :func:`build_report` produced.

    :param markdown: The full Markdown report (as in ``report.md``).
    :param files: Every written file.
    :param tables: The table sets.
    :param data: The loaded sweep data.
    """

    markdown: str
    files: list[Path]
    tables: list[TableSet]
    data: SweepData


def _report_markdown(data: SweepData, tables: list[TableSet], figures: list[Path]) -> str:
    runs = data.runs
    parts = [
        "# pamdp report",
        "",
        "Sweep directories: " + ", ".join(f"`{d}`" for d in data.sweep_dirs),
        "",
        f"Counted {len(runs)} finished run{'s' if len(runs) != 1 else ''}; "
        f"skipped {len(data.skipped)}.",
    ]
    for env in _env_order(runs["env"].unique()):
        parts += ["", f"## {env}"]
        for table in (t for t in tables if t.env == env):
            parts += ["", table_markdown(table)]
    if figures:
        parts += ["", "## Learning curves", ""]
        parts += [f"- `{p.name}`" for p in figures]
    if data.skipped:
        parts += ["", "## Skipped runs", ""]
        parts.append(
            _md_table(["Run directory", "Reason"], [[str(s.path), s.reason] for s in data.skipped])
        )
    return "\n".join(parts) + "\n"


def build_report(
    sweep_dirs: Sequence[Path | str],
    out_dir: Path | str | None = None,
    *,
    top_k: int = 3,
    window: float | None = None,
    plots: bool = True,
    reps: int = 10_000,
    seed: int = 0,
    decimals: int = 3,
) -> ReportResult:
    """Load the sweeps and write every table, the runs CSV, the figures and ``report.md``.

    :param sweep_dirs: One or more sweep directories.
    :param out_dir: Output directory; default ``sweep_dirs[0] / "report"``.
    :param top_k: Hybrid pairs per learning-curve panel.
    :param window: Moving-average window in timesteps (``None``: 5 % of the max timesteps).
    :param plots: Write ``learning_curves.png`` and ``.pdf``.
    :param reps: Bootstrap replications for the IQM CIs.
    :param seed: Bootstrap seed.
    :param decimals: Decimals in the formatted cells.
    :returns: The report.
    :raises FileNotFoundError: If a sweep directory does not exist.
    :raises NoFinishedRunsError: If no finished run was found.
    :raises MissingDependencyError: If rliable cannot be imported.
    """
    data = load_sweep(sweep_dirs)
    out = Path(out_dir) if out_dir is not None else Path(sweep_dirs[0]) / "report"
    out.mkdir(parents=True, exist_ok=True)
    tables = build_tables(data.runs, reps=reps, seed=seed, decimals=decimals)
    files: list[Path] = []
    for table in tables:
        base = out / table.stem
        md, csv, tex = base.with_suffix(".md"), base.with_suffix(".csv"), base.with_suffix(".tex")
        md.write_text(table_markdown(table, heading_level=2) + "\n", encoding="utf-8")
        table.stats.to_csv(csv, index=False)
        tex.write_text(table_latex(table), encoding="utf-8")
        files += [md, csv, tex]
    runs_csv = out / "runs.csv"
    data.runs.to_csv(runs_csv, index=False)
    files.append(runs_csv)
    figures: list[Path] = []
    if plots:
        figures = plot_learning_curves(
            data.runs,
            data.curves,
            [out / "learning_curves.png", out / "learning_curves.pdf"],
            top_k=top_k,
            window=window,
        )
        files += figures
    markdown = _report_markdown(data, tables, figures)
    report_md = out / "report.md"
    report_md.write_text(markdown, encoding="utf-8")
    files.append(report_md)
    return ReportResult(markdown=markdown, files=files, tables=tables, data=data)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pamdp report",
        description=(
            "Turn sweep directories (run directories with summary.json and eval.csv) into "
            "Markdown/CSV/LaTeX tables and learning-curve figures."
        ),
    )
    parser.add_argument("sweep_dirs", nargs="+", type=Path, metavar="SWEEP_DIR")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: SWEEP_DIR/report)"
    )
    parser.add_argument(
        "--top-k", type=int, default=3, help="hybrid pairs per learning-curve panel (default 3)"
    )
    parser.add_argument(
        "--window",
        type=float,
        default=None,
        help="moving-average window in PAMDP timesteps (default: 5%% of the max timesteps)",
    )
    parser.add_argument("--no-plots", action="store_true", help="do not draw learning curves")
    parser.add_argument(
        "--reps", type=int, default=10_000, help="bootstrap replications (default 10000)"
    )
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    parser.add_argument(
        "--decimals", type=int, default=3, help="decimals in table cells (default 3)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Command line: ``pamdp report SWEEP_DIR [SWEEP_DIR ...] [--out DIR] [--top-k 3] ...``.

    Prints the Markdown report to stdout, warnings and the list of written files to stderr.

    :param argv: Arguments after ``report`` (default ``sys.argv[1:]``).
    :returns: 0 on success, 2 on a usage or input error (missing directory, no finished runs),
        1 if a required library (rliable) cannot be imported.
    """
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already reported by argparse
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if args.window is not None and args.window < 0:
        print("pamdp report: error: --window must be >= 0", file=sys.stderr)
        return 2
    if args.reps < 1:
        print("pamdp report: error: --reps must be >= 1", file=sys.stderr)
        return 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ReportWarning)
        try:
            result = build_report(
                args.sweep_dirs,
                args.out,
                top_k=args.top_k,
                window=args.window,
                plots=not args.no_plots,
                reps=args.reps,
                seed=args.seed,
                decimals=args.decimals,
            )
        except MissingDependencyError as exc:
            _print_warnings(caught)
            print(f"pamdp report: error: {exc}", file=sys.stderr)
            return 1
        except (FileNotFoundError, NotADirectoryError, ReportError) as exc:
            _print_warnings(caught)
            print(f"pamdp report: error: {exc}", file=sys.stderr)
            return 2
    _print_warnings(caught)
    sys.stdout.write(result.markdown)
    out_dir = result.files[-1].parent if result.files else None
    print(f"pamdp report: wrote {len(result.files)} files to {out_dir}", file=sys.stderr)
    return 0


def _print_warnings(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        if issubclass(w.category, ReportWarning):
            print(f"pamdp report: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
