"""Learning curves: the time-windowed moving average of the evaluation return against PAMDP
steps, the mean over seeds with a 95 % band, one panel per environment."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from pamdp.experiments.methods import baseline_names
from pamdp.experiments.report.load import env_order, name_order

_CURVE_POINTS = 200
_Z95 = 1.959963984540054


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
    return chosen + name_order(base, baseline_names())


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

    envs = env_order(runs["env"].unique())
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
