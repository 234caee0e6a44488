"""The report's tables: per environment and metric, a grid of the hybrid pairs (discrete
algorithm × continuous algorithm) and the baselines, as Markdown, CSV and LaTeX."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from pamdp.algos import ALGOS
from pamdp.experiments.methods import display_name
from pamdp.experiments.report.load import env_order, env_slug, name_order
from pamdp.experiments.report.stats import (
    METRICS,
    Metric,
    has_success,
    metric_stats,
    success_word,
)

_MISSING_CELL = "—"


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
        "best_success": f"the {success_word(env)} of the evaluation with the best mean return",
        "final_success": f"the {success_word(env)} of the last evaluation",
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

    Success-rate tables are built for environments that name their success (Goal's P(goal),
    :func:`pamdp.envs.success_name`) and wherever some run's ``eval.csv`` has a success rate.

    :param runs: Runs frame from :func:`load_runs`.
    :param reps: Bootstrap replications for IQM tables.
    :param seed: Bootstrap seed.
    :param decimals: Decimals shown in the formatted cells.
    :returns: The table sets, environment by environment, in :data:`METRICS` order.
    """
    tables: list[TableSet] = []
    for env in env_order(runs["env"].unique()):
        env_runs = runs[runs["env"] == env]
        for metric in METRICS:
            if metric.success and not has_success(env, env_runs):
                continue
            stats = metric_stats(env_runs, metric, reps=reps, seed=seed)
            cells = stats.apply(_format_cell, axis=1, args=(metric, decimals))
            pairs = stats["kind"] == "pair"
            disc = [display_name(d) for d in dict.fromkeys(stats.loc[pairs, "discrete"])]
            cont = name_order(stats.loc[pairs, "continuous"], list(ALGOS))
            cont = [display_name(c) for c in cont]
            grid = pd.DataFrame(_MISSING_CELL, index=disc, columns=cont, dtype=object)
            for i in stats.index[pairs]:
                d = display_name(stats.at[i, "discrete"])
                c = display_name(stats.at[i, "continuous"])
                grid.at[d, c] = cells[i]
            baselines = pd.Series(
                list(cells[~pairs]), index=list(stats.loc[~pairs, "label"]), dtype=object
            )
            title = metric.title.format(success=success_word(env))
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


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table: a header, then one line per row (``|`` in cells escaped)."""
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
        parts += ["", md_table(header, rows)]
    if len(table.baselines):
        rows = [[name, cell] for name, cell in table.baselines.items()]
        parts += ["", md_table(["Baseline", table.title], rows)]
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
