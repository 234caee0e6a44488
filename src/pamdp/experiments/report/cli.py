"""``pamdp report``: the tables, the runs CSV, the figures and ``report.md`` of sweep
directories (what each file holds: ``docs/report.md``)."""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pamdp.experiments.report.curves import plot_learning_curves
from pamdp.experiments.report.load import (
    MissingDependencyError,
    ReportError,
    ReportWarning,
    SweepData,
    env_order,
    load_sweep,
)
from pamdp.experiments.report.tables import (
    TableSet,
    build_tables,
    md_table,
    table_latex,
    table_markdown,
)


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
    for env in env_order(runs["env"].unique()):
        parts += ["", f"## {env}"]
        for table in (t for t in tables if t.env == env):
            parts += ["", table_markdown(table)]
    if figures:
        parts += ["", "## Learning curves", ""]
        parts += [f"- `{p.name}`" for p in figures]
    if data.skipped:
        parts += ["", "## Skipped runs", ""]
        parts.append(
            md_table(["Run directory", "Reason"], [[str(s.path), s.reason] for s in data.skipped])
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
