"""Statistics over seeds: ``mean ± std`` and the interquartile mean with a stratified-bootstrap
confidence interval (``rliable``), per method and metric."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pamdp.algos import ALGOS
from pamdp.envs import success_name
from pamdp.experiments.methods import baseline_names
from pamdp.experiments.report.load import MissingDependencyError, name_order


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


def has_success(env: str, runs: pd.DataFrame) -> bool:
    """Success tables for environments that name their success (:func:`pamdp.envs.success_name`,
    e.g. Goal's P(goal)) and wherever ``eval.csv`` holds success rates."""
    return success_name(env) is not None or bool(runs["success_in_evals"].any())


def success_word(env: str) -> str:
    """What the environment's success rate is called (``"success rate"`` if it does not say)."""
    return success_name(env) or "success rate"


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
    algorithms = list(ALGOS)
    disc_order = name_order(stats.loc[stats.kind == "pair", "discrete"], algorithms)
    cont_order = name_order(stats.loc[stats.kind == "pair", "continuous"], algorithms)
    base_order = name_order(stats.loc[stats.kind == "baseline", "method"], baseline_names())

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
