"""Tests of ``pamdp report`` on a synthetic sweep whose every number is checked by hand."""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from pamdp.experiments import methods, report

REPS = 400  # bootstrap replications: enough for a stable test, fast on 2 cores
N_EVALS = 20  # evaluations per run (every 1000 PAMDP steps)
DEC = 3


# ---------------------------------------------------------------------------------------------
# The synthetic sweep
# ---------------------------------------------------------------------------------------------


def _values(rng: np.random.Generator, n: int, lo: float, hi: float, dec: int) -> list[float]:
    """n distinct values rounded to ``dec`` decimals (distinct so the argmax is unambiguous)."""
    while True:
        vals = [round(float(v), dec) for v in rng.uniform(lo, hi, n)]
        if len(set(vals)) == n:
            return vals


def _curve(rng: np.random.Generator, n: int, lo: float, hi: float, dec: int) -> list[float]:
    """A noisy rising learning curve from about lo to hi, n distinct values, ``dec`` decimals."""
    while True:
        rise = lo + (hi - lo) * (1 - np.exp(-np.arange(1, n + 1) / (n / 4)))
        noisy = rise + rng.normal(0.0, 0.06 * (hi - lo), n)
        vals = [round(float(v), dec) for v in noisy]
        if len(set(vals)) == n:
            return vals


def _run_spec(algo, env, discrete, continuous, seed, returns, success, shift, status="finished"):
    timesteps = [1000 * (i + 1) + shift for i in range(len(returns))]
    return {
        "algo": algo,
        "env": env,
        "discrete": discrete,
        "continuous": continuous,
        "seed": seed,
        "status": status,
        "timesteps": timesteps,
        "returns": returns,
        "success": success,
    }


def _make_specs() -> dict[str, list[dict]]:
    rng = np.random.default_rng(20240601)
    specs: dict[str, list[dict]] = {"a": [], "b": []}
    # Sweep A: Platform-v0, 2 discrete x 2 continuous x 4 seeds, no success rates.
    for di, d in enumerate(("dqn", "ppo")):
        for ci, c in enumerate(("sac", "td3")):
            for seed in range(4):
                lo = 0.1 + 0.2 * di + 0.1 * ci
                rets = _curve(rng, N_EVALS, lo, lo + 0.5, 4)
                specs["a"].append(
                    _run_spec("hybrid", "Platform-v0", d, c, seed, rets, None, 7 * seed)
                )
    for seed in range(4):
        rets = _curve(rng, N_EVALS, 0.3, 0.9, 4)
        specs["a"].append(_run_spec("pdqn", "Platform-v0", None, None, seed, rets, None, 3 * seed))
    # MP-DQN with a single seed: the cell shows the mean with "(n=1)".
    rets = _curve(rng, N_EVALS, 0.2, 0.8, 4)
    specs["a"].append(_run_spec("mpdqn", "Platform-v0", None, None, 0, rets, None, 0))
    # Q-PAMDP: one seed with evaluations, one whose eval.csv has no rows (summary fallback).
    rets = _curve(rng, N_EVALS, 0.1, 0.5, 4)
    specs["a"].append(_run_spec("qpamdp", "Platform-v0", None, None, 0, rets, None, 5))
    specs["a"].append(_run_spec("qpamdp", "Platform-v0", None, None, 1, [], None, 0))
    # Not finished: must be skipped (their huge returns would show up in every table).
    specs["a"].append(
        _run_spec("hybrid", "Platform-v0", "dqn", "sac", 9, [99.0] * N_EVALS, None, 0, "failed")
    )
    specs["a"].append(
        _run_spec("paddpg", "Platform-v0", None, None, 0, [98.0] * 3, None, 0, "running")
    )
    # Sweep B: Goal-v0 with success rates, DQN-SAC x 8 seeds, PA-DDPG x 4, H-PPO and Hybrid SAC
    # x 2 each.
    for seed in range(8):
        rets = _curve(rng, N_EVALS, -20.0, 45.0, 2)
        succ = _values(rng, N_EVALS, 0.0, 1.0, 2)
        specs["b"].append(_run_spec("hybrid", "Goal-v0", "dqn", "sac", seed, rets, succ, 11 * seed))
    for seed in range(4):
        rets = _curve(rng, N_EVALS, -15.0, 35.0, 2)
        succ = _values(rng, N_EVALS, 0.0, 1.0, 2)
        specs["b"].append(_run_spec("paddpg", "Goal-v0", None, None, seed, rets, succ, 2 * seed))
    for seed in range(2):  # H-PPO, the baseline on SB3's PPO, is reported like the others
        rets = _curve(rng, N_EVALS, -18.0, 30.0, 2)
        succ = _values(rng, N_EVALS, 0.0, 1.0, 2)
        specs["b"].append(_run_spec("hppo", "Goal-v0", None, None, seed, rets, succ, 5 * seed))
    for seed in range(2):
        rets = _curve(rng, N_EVALS, -10.0, 40.0, 2)
        succ = _values(rng, N_EVALS, 0.0, 1.0, 2)
        specs["b"].append(_run_spec("hsac", "Goal-v0", None, None, seed, rets, succ, 5 * seed))
    return specs


SUMMARY_FALLBACK = {"best": 0.4321, "final": 0.4001}


def _write_run(run_dir: Path, spec: dict) -> None:
    run_dir.mkdir(parents=True)
    (run_dir / ".hydra").mkdir()
    (run_dir / ".hydra" / "config.yaml").write_text("ignored: true\n")
    rets, succ = spec["returns"], spec["success"]
    lines = ["timesteps,mean_return,std_return,success_rate,mean_length"]
    for i, (t, r) in enumerate(zip(spec["timesteps"], rets)):
        s = "" if succ is None else repr(succ[i])
        lines.append(f"{t},{r!r},0.5,{s},{100 + i}")
    (run_dir / "eval.csv").write_text("\n".join(lines) + "\n")
    if rets:
        best, final = max(rets), rets[-1]
    else:
        best, final = SUMMARY_FALLBACK["best"], SUMMARY_FALLBACK["final"]
    summary = {
        "algo": spec["algo"],
        "env": spec["env"],
        "discrete": spec["discrete"],
        "continuous": spec["continuous"],
        "seed": spec["seed"],
        "status": spec["status"],
        "total_timesteps": 1000 * N_EVALS,
        "best_mean_return": best,
        "final_mean_return": final,
        "best_success_rate": 0.0,
        "final_success_rate": 0.0,
        "wall_time_s": 12.5,
        "steps_per_s": 800.0,
        "versions": {"pamdp": "0.1.0"},
    }
    (run_dir / "summary.json").write_text(json.dumps(summary))


def _build_sweeps(root: Path) -> tuple[Path, Path, dict[str, list[dict]]]:
    specs = _make_specs()
    sweep_a, sweep_b = root / "sweep_a", root / "sweep_b"
    for i, spec in enumerate(specs["a"]):
        # Flat Hydra multirun layout, except the unfinished runs, which sit deeper.
        deep = sweep_a / "extra" / "deep"
        sub = sweep_a / str(i) if spec["status"] == "finished" else deep / str(i)
        _write_run(sub, spec)
    (sweep_a / "multirun.yaml").write_text("hydra: {}\n")
    for i, spec in enumerate(specs["b"]):
        _write_run(sweep_b / "2025-01-01" / "12-00-00" / str(i), spec)
    return sweep_a, sweep_b, specs


def _run_main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = report.main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("report")
    sweep_a, sweep_b, specs = _build_sweeps(root)
    out_dir = root / "out"
    code, stdout, stderr = _run_main(
        [str(sweep_a), str(sweep_b), "--out", str(out_dir), "--reps", str(REPS), "--top-k", "3"]
    )
    return {
        "root": root,
        "a": sweep_a,
        "b": sweep_b,
        "specs": specs,
        "out": out_dir,
        "code": code,
        "stdout": stdout,
        "stderr": stderr,
    }


# ---------------------------------------------------------------------------------------------
# Hand computations (from the raw values written above, independent of the module)
# ---------------------------------------------------------------------------------------------


def _per_run(spec: dict) -> dict[str, float]:
    rets = spec["returns"]
    if not rets:
        return {**SUMMARY_FALLBACK, "best_success": 0.0, "final_success": 0.0}
    i_best = rets.index(max(rets))
    succ = spec["success"]
    return {
        "best": max(rets),
        "final": rets[-1],
        "best_success": math.nan if succ is None else succ[i_best],
        "final_success": math.nan if succ is None else succ[-1],
    }


def _method(spec: dict) -> str:
    if spec["algo"] == "hybrid":
        return f"hybrid-{spec['discrete']}-{spec['continuous']}"
    return spec["algo"]


def _expected_groups(specs: dict, env: str) -> dict[str, dict[str, list[float]]]:
    groups: dict[str, dict[str, list[float]]] = {}
    for spec in specs["a"] + specs["b"]:
        if spec["env"] != env or spec["status"] != "finished":
            continue
        per = _per_run(spec)
        g = groups.setdefault(_method(spec), {k: [] for k in per})
        for k, v in per.items():
            g[k].append(v)
    return groups


def _hand_iqm(values: list[float]) -> float:
    """IQM by hand: the mean of the middle half for n divisible by 4, the mean for n < 4."""
    v = sorted(values)
    n = len(v)
    if n < 4:
        return float(np.mean(v))
    assert n % 4 == 0, "choose sizes where the IQM is unambiguous"
    q = n // 4
    return float(np.mean(v[q : n - q]))


def _check_cell(cell: str, values: list[float]) -> None:
    """The cell shows mean ± sample std (or the mean and "(n=1)") rounded to DEC decimals."""
    tol = 0.5 * 10**-DEC + 1e-9  # a value on a rounding tie may round either way
    if len(values) == 1:
        match = re.fullmatch(r"(-?\d+\.\d{3}) \(n=1\)", cell)
        assert match is not None, cell
        assert float(match.group(1)) == pytest.approx(values[0], abs=tol)
        return
    match = re.fullmatch(r"(-?\d+\.\d{3}) ± (\d+\.\d{3})", cell)
    assert match is not None, cell
    assert float(match.group(1)) == pytest.approx(np.mean(values), abs=tol)
    assert float(match.group(2)) == pytest.approx(np.std(values, ddof=1), abs=tol)


LABELS = {
    "hybrid-dqn-sac": ("DQN", "SAC"),
    "hybrid-dqn-td3": ("DQN", "TD3"),
    "hybrid-ppo-sac": ("PPO", "SAC"),
    "hybrid-ppo-td3": ("PPO", "TD3"),
    "pdqn": "P-DQN",
    "mpdqn": "MP-DQN",
    "qpamdp": "Q-PAMDP",
    "paddpg": "PA-DDPG",
    "hppo": "H-PPO",
    "hsac": "Hybrid SAC",
}


def _md_tables(text: str) -> list[list[list[str]]]:
    """Parse the pipe tables of a Markdown text into lists of rows of cells (header first)."""
    tables, current = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            current.append([c.strip() for c in line.strip().strip("|").split(" | ")])
        elif current:
            tables.append(current)
            current = []
    for t in tables:
        assert len({len(r) for r in t}) == 1, f"ragged Markdown table: {t}"
        assert set("".join(t[1])) <= set("-:|"), f"no separator row: {t[1]}"
    return [[t[0], *t[2:]] for t in tables]


# ---------------------------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------------------------


def test_main_succeeds_and_lists_files(sweep: dict) -> None:
    assert sweep["code"] == 0, sweep["stderr"]
    out: Path = sweep["out"]
    for env in ("platform-v0", "goal-v0"):
        for metric in ("best", "final", "iqm_best", "iqm_final"):
            for ext in (".md", ".csv", ".tex"):
                assert (out / f"{env}_{metric}{ext}").stat().st_size > 0
    for metric in ("success_best", "success_final"):
        for ext in (".md", ".csv", ".tex"):
            assert (out / f"goal-v0_{metric}{ext}").stat().st_size > 0
            # Platform has no success rates in this sweep: no P(goal) tables for it.
            assert not (out / f"platform-v0_{metric}{ext}").exists()
    assert (out / "report.md").read_text(encoding="utf-8") == sweep["stdout"]
    assert (out / "runs.csv").is_file()


def test_skipped_runs_reported(sweep: dict) -> None:
    skipped = {
        str(p.parent)
        for p in (sweep["a"] / "extra").rglob("summary.json")
    }
    assert len(skipped) == 2
    tables = _md_tables(sweep["stdout"].split("## Skipped runs", 1)[1])
    rows = {r[0]: r[1] for r in tables[0][1:]}
    assert set(rows) == skipped
    assert sorted(rows.values()) == ["status=failed", "status=running"]
    for path in skipped:
        assert path in sweep["stderr"]
    assert "warning" in sweep["stderr"]
    runs = pd.read_csv(sweep["out"] / "runs.csv")
    assert not any("extra" in p for p in runs["path"])
    assert (runs["best"] < 90).all()  # the failed run's 99.0 never counts


def test_load_runs_per_run_values(sweep: dict) -> None:
    with pytest.warns(report.ReportWarning, match="status=failed"):
        data = report.load_sweep([sweep["a"], sweep["b"]])
    runs = data.runs
    finished = [s for s in sweep["specs"]["a"] + sweep["specs"]["b"] if s["status"] == "finished"]
    assert len(runs) == len(finished) == 16 + 4 + 1 + 2 + 8 + 4 + 2 + 2
    assert len(data.skipped) == 2
    for spec in finished:
        sel = runs[
            (runs["env"] == spec["env"])
            & (runs["method"] == _method(spec))
            & (runs["seed"] == spec["seed"])
        ]
        assert len(sel) == 1
        row = sel.iloc[0]
        for key, value in _per_run(spec).items():
            if math.isnan(value):
                assert math.isnan(row[key]), key
            else:
                assert row[key] == pytest.approx(value, abs=1e-12), key
        assert row["source"] == ("eval.csv" if spec["returns"] else "summary.json")
        assert row["n_evals"] == len(spec["returns"])
    # Curves: the extra eval.csv column is dropped, timesteps are the ones written.
    curves = data.curves
    assert list(curves.columns) == ["run_id", "timesteps", "mean_return", "success_rate"]
    assert len(curves) == sum(len(s["returns"]) for s in finished)
    method, env, seed = runs["method"], runs["env"], runs["seed"]
    one = runs[(method == "hybrid-dqn-sac") & (env == "Goal-v0") & (seed == 3)]
    c = curves[curves["run_id"] == one["run_id"].iloc[0]]
    spec = next(
        s for s in sweep["specs"]["b"] if s["algo"] == "hybrid" and s["seed"] == 3
    )
    assert c["timesteps"].tolist() == spec["timesteps"]
    assert c["mean_return"].tolist() == spec["returns"]
    assert c["success_rate"].tolist() == spec["success"]


@pytest.mark.parametrize(
    ("env", "metric", "column"),
    [
        ("Platform-v0", "best", "best"),
        ("Platform-v0", "final", "final"),
        ("Goal-v0", "best", "best"),
        ("Goal-v0", "final", "final"),
        ("Goal-v0", "success_best", "best_success"),
        ("Goal-v0", "success_final", "final_success"),
    ],
)
def test_mean_std_tables_by_hand(sweep: dict, env: str, metric: str, column: str) -> None:
    groups = _expected_groups(sweep["specs"], env)
    stem = sweep["out"] / f"{report.env_slug(env)}_{metric}"
    # CSV: tidy and numeric, one row per method.
    csv = pd.read_csv(stem.with_suffix(".csv"))
    assert set(csv["method"]) == set(groups)
    for method, g in groups.items():
        row = csv[csv["method"] == method].iloc[0]
        values = g[column]
        assert row["n"] == len(values)
        assert row["mean"] == pytest.approx(np.mean(values), rel=1e-12)
        if len(values) > 1:
            assert row["std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)
        else:
            assert math.isnan(row["std"])
    # Markdown: every formatted cell, grid and baseline table.
    md = _md_tables(stem.with_suffix(".md").read_text(encoding="utf-8"))
    grid, baselines = (md[0], md[1]) if len(md) == 2 else (md[0], None)
    header = grid[0]
    assert header[0] == "Discrete / Continuous"
    cells = {(r[0], header[j]): r[j] for r in grid[1:] for j in range(1, len(header))}
    assert baselines is not None
    base_cells = {r[0]: r[1] for r in baselines[1:]}
    assert set(cells) == {LABELS[m] for m in groups if m.startswith("hybrid-")}
    assert set(base_cells) == {LABELS[m] for m in groups if not m.startswith("hybrid-")}
    for method, g in groups.items():
        _check_cell({**cells, **base_cells}[LABELS[method]], g[column])
    if env == "Platform-v0":
        # Row/column order: DQN before PPO, SAC before TD3; baselines P-DQN, MP-DQN, Q-PAMDP.
        assert [r[0] for r in grid[1:]] == ["DQN", "PPO"]
        assert header[1:] == ["SAC", "TD3"]
        assert [r[0] for r in baselines[1:]] == ["P-DQN", "MP-DQN", "Q-PAMDP"]
        assert base_cells["MP-DQN"].endswith("(n=1)")
    else:
        assert [r[0] for r in baselines[1:]] == ["PA-DDPG", "H-PPO", "Hybrid SAC"]
    # The same cells are in report.md (stdout).
    for cell in [*cells.values(), *base_cells.values()]:
        assert f"| {cell} |" in sweep["stdout"]


def test_rliable_iqm_matches_trim_mean_for_chosen_sizes() -> None:
    from rliable import metrics

    rng = np.random.default_rng(3)
    for n in (1, 2, 4, 8):
        v = rng.normal(size=n)
        hand = _hand_iqm(list(v))
        assert scipy.stats.trim_mean(v, 0.25) == pytest.approx(hand, rel=1e-12)
        assert metrics.aggregate_iqm(v.reshape(-1, 1)) == pytest.approx(hand, rel=1e-12)


@pytest.mark.parametrize("env", ["Platform-v0", "Goal-v0"])
@pytest.mark.parametrize(("metric", "column"), [("iqm_best", "best"), ("iqm_final", "final")])
def test_iqm_tables_by_hand(sweep: dict, env: str, metric: str, column: str) -> None:
    groups = _expected_groups(sweep["specs"], env)
    stem = sweep["out"] / f"{report.env_slug(env)}_{metric}"
    csv = pd.read_csv(stem.with_suffix(".csv"))
    md = _md_tables(stem.with_suffix(".md").read_text(encoding="utf-8"))
    header = md[0][0]
    md_cells = {(r[0], header[j]): r[j] for r in md[0][1:] for j in range(1, len(header))}
    md_cells.update({r[0]: r[1] for r in md[1][1:]})
    for method, g in groups.items():
        values = g[column]
        row = csv[csv["method"] == method].iloc[0]
        assert row["n"] == len(values)
        assert row["iqm"] == pytest.approx(_hand_iqm(values), rel=1e-12)
        # The percentile CI brackets the point estimate and stays within the data's range.
        assert row["ci_low"] <= row["iqm"] <= row["ci_high"]
        assert min(values) - 1e-12 <= row["ci_low"]
        assert row["ci_high"] <= max(values) + 1e-12
        if len(values) == 1:
            assert row["ci_low"] == row["ci_high"] == values[0]
        else:
            assert row["ci_low"] < row["ci_high"]
        # The Markdown cell shows the same three numbers, rounded to DEC decimals.
        cell = md_cells[LABELS[method]]
        match = re.fullmatch(r"(-?\d+\.\d{3}) \[(-?\d+\.\d{3}), (-?\d+\.\d{3})\]", cell)
        assert match is not None, cell
        shown = [float(x) for x in match.groups()]
        exact = [_hand_iqm(values), row["ci_low"], row["ci_high"]]
        assert shown == pytest.approx(exact, abs=0.5 * 10**-DEC + 1e-9)
        assert cell in sweep["stdout"]


def test_iqm_bootstrap_is_deterministic_and_restores_global_rng() -> None:
    scores = {"a": [1.0, 2.0, 3.0, 10.0], "b": [0.5, 0.1, 0.9, 0.3, 0.7, 0.2, 0.8, 0.4]}
    np.random.seed(123)  # noqa: NPY002
    before = np.random.get_state()  # noqa: NPY002
    first = report.iqm_with_ci(scores, reps=REPS, seed=0)
    after = np.random.get_state()  # noqa: NPY002
    assert before[0] == after[0] and np.array_equal(before[1], after[1]) and before[2] == after[2]
    assert report.iqm_with_ci(scores, reps=REPS, seed=0) == first
    # A method's CI does not depend on which other methods are in the call.
    assert report.iqm_with_ci({"b": scores["b"]}, reps=REPS, seed=0)["b"] == first["b"]
    assert first["a"][0] == pytest.approx(2.5)
    assert first["b"][0] == pytest.approx(np.mean([0.3, 0.4, 0.5, 0.7]))


def test_report_is_reproducible(sweep: dict, tmp_path: Path) -> None:
    code, _, err = _run_main(
        [str(sweep["a"]), str(sweep["b"]), "--out", str(tmp_path), "--reps", str(REPS),
         "--no-plots"]
    )  # fmt: skip
    assert code == 0, err
    for name in ("platform-v0_iqm_best.csv", "goal-v0_iqm_final.csv", "goal-v0_best.md"):
        assert (tmp_path / name).read_bytes() == (sweep["out"] / name).read_bytes()
    assert not (tmp_path / "learning_curves.png").exists()


def test_latex_tables_are_well_formed(sweep: dict) -> None:
    for tex in sorted(sweep["out"].glob("*.tex")):
        text = tex.read_text(encoding="utf-8")
        assert text.count("\\begin{table}") == text.count("\\end{table}") == 1
        assert text.count("\\begin{tabular}") == text.count("\\end{tabular}") == 1
        spec = re.search(r"\\begin\{tabular\}\{(l+c*)\}", text)
        assert spec is not None
        ncols = len(spec.group(1))
        body = text.split("\\toprule", 1)[1].split("\\bottomrule", 1)[0]
        rows = [ln.strip() for ln in body.splitlines() if ln.strip().endswith("\\\\")]
        assert rows
        for row in rows:
            cells = row[:-2].split(" & ")
            if "\\multicolumn" in row:
                assert len(cells) == 2
                assert f"\\multicolumn{{{ncols - 1}}}{{c}}" in cells[1]
            else:
                assert len(cells) == ncols, row
        # Unicode turned into LaTeX; braces balanced.
        assert "±" not in text and "–" not in text
        assert text.count("{") - text.count("\\{") == text.count("}") - text.count("\\}")
    platform_best = (sweep["out"] / "platform-v0_best.tex").read_text(encoding="utf-8")
    assert "$\\pm$" in platform_best
    assert "P-DQN & \\multicolumn{2}{c}" in platform_best
    assert "\\label{tab:platform-v0_best}" in platform_best


def test_plots_written(sweep: dict) -> None:
    png = sweep["out"] / "learning_curves.png"
    pdf = sweep["out"] / "learning_curves.pdf"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert png.stat().st_size > 20_000
    assert pdf.stat().st_size > 5_000


def test_missing_directory_exits_2(tmp_path: Path) -> None:
    missing = tmp_path / "does-not-exist"
    code, out, err = _run_main([str(missing)])
    assert code == 2
    assert out == ""
    assert "does not exist" in err and str(missing) in err
    assert "Traceback" not in err


def test_no_finished_runs_exits_2(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    code, _, err = _run_main([str(empty)])
    assert code == 2
    assert f"no finished runs found in {empty}" in err
    only_failed = tmp_path / "failed"
    _write_run(
        only_failed / "0",
        _run_spec("hybrid", "Platform-v0", "dqn", "sac", 0, [0.1], None, 0, "failed"),
    )
    code, _, err = _run_main([str(only_failed)])
    assert code == 2
    assert f"no finished runs found in {only_failed}" in err
    assert "status=failed" in err  # the skipped run is still named
    assert "Traceback" not in err
    with pytest.raises(report.NoFinishedRunsError), pytest.warns(report.ReportWarning):
        report.load_runs([only_failed])
    with pytest.raises(FileNotFoundError):
        report.load_runs([tmp_path / "nope"])


def test_default_output_directory(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    for seed in range(2):
        spec = _run_spec("pdqn", "Platform-v0", None, None, seed, [0.1, 0.5, 0.3], None, seed)
        _write_run(sweep / str(seed), spec)
    code, out, err = _run_main([str(sweep), "--no-plots", "--reps", "50"])
    assert code == 0, err
    assert (sweep / "report" / "platform-v0_best.csv").is_file()
    assert "| P-DQN | 0.500 ± 0.000 |" in out
    # Re-running does not mistake the report directory for runs.
    assert _run_main([str(sweep), "--no-plots", "--reps", "50"])[0] == 0


def test_time_window_average_hand_example() -> None:
    t = [0, 10, 20, 30, 40]
    v = [0.0, 1.0, 2.0, 3.0, 10.0]
    # Trailing windows (t - 20, t]: {0}, {0,1}, {1,2}, {2,3}, {3,10}.
    assert report.time_window_average(t, v, 20).tolist() == [0.0, 0.5, 1.5, 2.5, 6.5]
    # (t - 25, t]: {0}, {0,1}, {0,1,2}, {1,2,3}, {2,3,10}.
    assert report.time_window_average(t, v, 25) == pytest.approx([0, 0.5, 1, 2, 5])
    assert report.time_window_average(t, v, 0).tolist() == v
    assert report.time_window_average(t, v, 1e9) == pytest.approx(np.cumsum(v) / np.arange(1, 6))
    with pytest.raises(ValueError):
        report.time_window_average(t, v, -1)
    with pytest.raises(ValueError):
        report.time_window_average([0, 2, 1], [0, 0, 0], 1)


def test_learning_curve_grid_and_band_by_hand() -> None:
    runs = pd.DataFrame(
        {
            "run_id": [0, 1],
            "method": ["pdqn", "pdqn"],
            "label": ["P-DQN", "P-DQN"],
            "kind": ["baseline", "baseline"],
        }
    )
    # Run 0 evaluates at 0, 10, 20 with return = t; run 1 at 5, 15, 25 with return = t + 2.
    curves = pd.DataFrame(
        {
            "run_id": [0, 0, 0, 1, 1, 1],
            "timesteps": [0.0, 10, 20, 5, 15, 25],
            "mean_return": [0.0, 10, 20, 7, 17, 27],
            "success_rate": [np.nan] * 6,
        }
    )
    stats = report.learning_curve_stats(runs, curves, window=0, n_points=16)
    # Common grid = the range both runs cover, [5, 20]: nothing extrapolated.
    assert stats["timesteps"].tolist() == pytest.approx(np.linspace(5, 20, 16))
    # Interpolated values t and t + 2: mean t + 1, std sqrt(2), SE 1, band ±1.96.
    assert stats["mean"].to_numpy() == pytest.approx(stats["timesteps"].to_numpy() + 1)
    assert (stats["high"] - stats["mean"]).to_numpy() == pytest.approx(1.959963984540054)
    assert (stats["mean"] - stats["low"]).to_numpy() == pytest.approx(1.959963984540054)
    assert (stats["n"] == 2).all()
    # Window 15 on run 0 alone: (-15, 0] -> {0}, (-5, 10] -> {0, 10}, (5, 20] -> {10, 20}.
    smooth = report.learning_curve_stats(runs.iloc[:1], curves, window=15, n_points=3)
    assert smooth["timesteps"].tolist() == [0, 10, 20]
    assert smooth["mean"].tolist() == pytest.approx([0, 5, 15])
    assert smooth["low"].tolist() == smooth["mean"].tolist()  # one run: no band


def test_top_k_selection(sweep: dict) -> None:
    with pytest.warns(report.ReportWarning):
        runs = report.load_runs([sweep["a"]])
    groups = _expected_groups(sweep["specs"], "Platform-v0")
    pair_means = {m: np.mean(g["best"]) for m, g in groups.items() if m.startswith("hybrid-")}
    top2 = sorted(pair_means, key=lambda m: -pair_means[m])[:2]
    assert report.curves._top_methods(runs, 2) == [*top2, "pdqn", "mpdqn", "qpamdp"]


def test_display_names() -> None:
    assert methods.method_display("hybrid", "qrdqn", "crossq") == "QR-DQN–CrossQ"
    assert methods.method_display("paddpg") == "PA-DDPG"
    assert methods.method_display("hppo") == "H-PPO"
    assert methods.method_display("hybrid", "foo", "tqc") == "FOO–TQC"
    assert methods.display_name("mpdqn") == "MP-DQN"
    assert methods.method_display("hsac") == "Hybrid SAC"
    assert report.env_slug("ALE/Pong v5") == "ale-pong-v5"


def _write_config(run_dir: Path, spec: dict, **changes: Any) -> None:
    """The ``checkpoint.json`` pamdp train writes, as far as the report reads it."""
    config = {"env": {"id": spec["env"]}, "seed": spec["seed"], "lr": 1e-3, **changes}
    (run_dir / "checkpoint.json").write_text(json.dumps({"format": 1, "config": config}))


def test_a_copy_of_a_run_is_counted_once(tmp_path: Path) -> None:
    spec = _run_spec("hybrid", "Platform-v0", "dqn", "sac", 0, [0.1, 0.5], None, 0)
    for name in ("sw", "sw_copy"):
        _write_run(tmp_path / name / "run", spec)
        _write_config(tmp_path / name / "run", spec)
    with pytest.warns(report.ReportWarning, match="a copy of .*sw/run"):
        data = report.load_sweep([tmp_path / "sw", tmp_path / "sw_copy"])
    assert len(data.runs) == 1 and data.runs["path"][0] == str(tmp_path / "sw" / "run")
    assert [s.path for s in data.skipped] == [tmp_path / "sw_copy" / "run"]
    code, out, _ = _run_main([str(tmp_path / "sw"), str(tmp_path / "sw_copy")])
    assert code == 0 and "over 1 seed" in out and "over 2 seeds" not in out


def test_runs_of_one_seed_with_different_configurations_are_counted_with_a_warning(
    tmp_path: Path,
) -> None:
    spec = _run_spec("hybrid", "Platform-v0", "dqn", "sac", 0, [0.1, 0.5], None, 0)
    for name, lr in (("a", 1e-3), ("b", 3e-4)):
        _write_run(tmp_path / name, spec)
        _write_config(tmp_path / name, spec, lr=lr)
    with pytest.warns(report.ReportWarning, match="different or unknown configurations"):
        data = report.load_sweep([tmp_path])
    assert len(data.runs) == 2 and not data.skipped


@pytest.mark.parametrize(
    ("row", "reason"),
    [
        ("3000,0.2", "line 4: 2 values for 5 columns"),
        ("3000,abc,0.5,,102", "line 4: mean_return='abc' is not a number"),
        (",0.2,0.5,,102", "line 4: timesteps is '', not a number"),
        ("3000,0.2,0.5,,102,7", "line 4: 6 values for 5 columns"),
    ],
    ids=["truncated", "text", "no-timesteps", "extra-cell"],
)
def test_a_malformed_eval_csv_row_skips_the_run_with_its_reason(
    tmp_path: Path, row: str, reason: str
) -> None:
    good = _run_spec("hybrid", "Platform-v0", "dqn", "sac", 0, [0.1, 0.5], None, 0)
    bad = _run_spec("hybrid", "Platform-v0", "dqn", "sac", 1, [0.1, 0.5], None, 0)
    _write_run(tmp_path / "good", good)
    _write_run(tmp_path / "bad", bad)
    with open(tmp_path / "bad" / "eval.csv", "a") as f:
        f.write(row + "\n")
    with pytest.warns(report.ReportWarning, match=re.escape(reason)):
        data = report.load_sweep([tmp_path])
    assert list(data.runs["seed"]) == [0]
    assert [s.path for s in data.skipped] == [tmp_path / "bad"]
    assert reason in data.skipped[0].reason and "eval.csv" in data.skipped[0].reason
