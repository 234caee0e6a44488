"""``pamdp report``: turn a sweep's run directories into the paper's tables and figures.

What it reads, which runs it counts, the metrics, the statistics, the table layout, the curves
and the files it writes are described in ``docs/report.md``.

- :mod:`~pamdp.experiments.report.load`: the finished runs and their curves;
- :mod:`~pamdp.experiments.report.stats`: the metrics, ``mean ± std`` and IQM with CIs;
- :mod:`~pamdp.experiments.report.tables`: Markdown, CSV and LaTeX tables;
- :mod:`~pamdp.experiments.report.curves`: the learning-curve figure;
- :mod:`~pamdp.experiments.report.cli`: :func:`build_report` and the command line.

Reference: R. Agarwal, M. Schwarzer, P. S. Castro, A. Courville and M. G. Bellemare. *Deep
Reinforcement Learning at the Edge of the Statistical Precipice.* NeurIPS 2021 (IQM and
stratified bootstrap confidence intervals; the ``rliable`` library).
"""

from pamdp.experiments.report.cli import ReportResult, build_report, main
from pamdp.experiments.report.curves import (
    learning_curve_stats,
    plot_learning_curves,
    time_window_average,
)
from pamdp.experiments.report.load import (
    MissingDependencyError,
    NoFinishedRunsError,
    ReportError,
    ReportWarning,
    SkippedRun,
    SweepData,
    env_slug,
    find_run_dirs,
    load_curves,
    load_runs,
    load_sweep,
)
from pamdp.experiments.report.stats import METRICS, Metric, iqm_with_ci
from pamdp.experiments.report.tables import TableSet, build_tables

__all__ = [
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
    "env_slug",
    "find_run_dirs",
    "iqm_with_ci",
    "learning_curve_stats",
    "load_curves",
    "load_runs",
    "load_sweep",
    "main",
    "plot_learning_curves",
    "time_window_average",
]
