"""The benchmark results records (benchmarks/records.py) that the docs' results page renders."""

from __future__ import annotations

import copy
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("records", ROOT / "benchmarks" / "records.py")
records = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(records)


def _record() -> dict:
    runs = [
        {"seed": 0, "best_return": 1.0, "best_success": 1.0, "final_return": 0.9,
         "final_success": 0.95, "wall_seconds": 60.0},
        {"seed": 3, "best_return": 0.5, "best_success": 0.0, "final_return": 0.5,
         "final_success": None, "wall_seconds": None},
    ]
    return records.make_record("hybrid-ppo-sac", "Platform-v0", {"steps": 1000}, runs,
                               "python benchmarks/learning.py --seeds 2", 125.0, title="T")


def test_make_record_fills_seeds_date_and_commit():
    record = _record()
    assert record["seeds"] == [0, 3]
    assert record["date"].count("-") == 2
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                          capture_output=True, text=True).stdout.strip()
    assert record["commit"] is None or record["commit"].startswith(head)


def test_make_record_turns_nan_into_null():
    runs = [{"seed": 0, "best_return": float("nan"), "final_return": 1.0}]
    record = records.make_record("pdqn", "Goal-v0", {"episodes": 5}, runs, "cmd", None)
    assert record["runs"][0]["best_return"] is None
    assert record["runs"][0]["best_success"] is None
    assert json.loads(json.dumps(record)) == record


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda r: r.pop("commit"), "missing keys ['commit']"),
        (lambda r: r.update(colour="red"), "unknown keys ['colour']"),
        (lambda r: r.update(budget={"minutes": 5}), "'budget'"),
        (lambda r: r.update(budget={"steps": 1.5}), "'budget'"),
        (lambda r: r.update(seeds=[0, 1]), "'seeds'"),
        (lambda r: r.update(runs=[]), "'runs'"),
        (lambda r: r["runs"][1].pop("wall_seconds"), "runs[1]"),
        (lambda r: r["runs"][0].update(final_return="high"), "runs[0].final_return"),
        (lambda r: r.update(env=""), "'env'"),
    ],
)
def test_check_record_names_what_is_wrong(change, named):
    record = copy.deepcopy(_record())
    change(record)
    with pytest.raises(ValueError, match="here") as error:
        records.check_record(record, "here")
    assert named in str(error.value)


def test_load_records_names_the_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps([_record(), {"method": "x"}]))
    with pytest.raises(ValueError, match=r"bad.json, record 1: missing keys"):
        records.load_records(path)
    path.write_text(json.dumps(_record()))
    with pytest.raises(ValueError, match="a JSON list of records"):
        records.load_records(path)
    path.write_text("{")
    with pytest.raises(ValueError, match="not JSON"):
        records.load_records(path)


def test_write_then_load_round_trips(tmp_path):
    path = tmp_path / "sub" / "r.json"
    records.write_records(path, [_record()])
    assert records.load_records(path) == [_record()]


def test_render_shows_every_seed_mean_std_and_unmeasured_cells():
    record = _record()
    record["transcribed"] = "from somewhere"
    page = records.render([record])
    assert "| 0 | 1.000 | 1.00 | 0.900 | 0.950 | 1.0 |" in page
    assert "| 3 | 0.500 | 0.00 | 0.500 | — | — |" in page
    assert "| mean ± std | 0.750 ± 0.354 | 0.50 ± 0.71 | 0.700 ± 0.283 | 0.950 | |" in page
    assert "transcribed from somewhere" in page
    assert "python benchmarks/learning.py --seeds 2" in page
    assert "2.1 min for the whole command" in page
    # overview: one row per record, the success count over the runs that measured it
    assert "| Platform-v0 | hybrid-ppo-sac | 1,000 PAMDP steps | 2 |" in page
    assert "| 1 of 2 |" in page


def _candidate(change: str, finals: dict[int, float]) -> dict:
    runs = [{"seed": seed, "best_return": None, "best_success": None, "final_return": None,
             "final_success": final, "wall_seconds": None} for seed, final in finals.items()]
    return records.make_record("hybrid-dqn-sac", "Goal-v0", {"steps": 100}, runs, "pamdp train",
                               None, change=change, hypothesis=f"why {change}")


def test_candidates_render_one_row_each_with_every_seed_any_of_them_ran():
    table = records.render_candidates([
        _candidate("`a=1`", {327: 0.8, 328: 0.75}), _record(), _candidate("b", {327: 0.7004})])
    assert table.splitlines() == [
        "| change | why it might help | 327 | 328 |", "|---|---|---:|---:|",
        "| `a=1` | why `a=1` | 0.800 | 0.750 |", "| b | why b | 0.700 | — |"]
    with pytest.raises(ValueError, match="no record names a change"):
        records.render_candidates([_record()])
    half = _candidate("c", {327: 0.7})
    del half["hypothesis"]
    with pytest.raises(ValueError, match="here: a candidate's record needs both"):
        records.check_record(half, "here")
    with pytest.raises(ValueError, match="needs both"):
        records.check_record({**_candidate("c", {327: 0.7}), "hypothesis": ""}, "here")


def test_the_docs_hook_puts_a_results_files_candidates_where_a_page_names_it():
    spec = importlib.util.spec_from_file_location("results_hook", ROOT / "docs" / "hooks" /
                                                  "results.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)

    presets = SimpleNamespace(file=SimpleNamespace(src_path="guide/presets.md"))
    page = hook.on_page_markdown(
        "before\n\n<!-- candidates: goal-candidates-dev.json -->\n\nafter", presets, None, None)
    committed = records.load_records(ROOT / "docs" / "results" / "goal-candidates-dev.json")
    assert records.render_candidates(committed) in page
    assert page.startswith("before") and page.endswith("after") and "<!--" not in page
    quoted = "write `<!-- candidates: goal-candidates-dev.json -->` on a line of its own"
    assert hook.on_page_markdown(quoted, presets, None, None) == quoted
    with pytest.raises(ValueError, match=r"guide/presets\.md: .*missing\.json.* names no"):
        hook.on_page_markdown("<!-- candidates: missing.json -->", presets, None, None)


def test_the_committed_records_are_valid():
    paths = sorted((ROOT / "docs" / "results").glob("*.json"))
    assert paths
    for path in paths:
        for record in records.load_records(path):
            assert record["command"]


def _run_benchmark(script: str, args: list[str], out: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args,
                    "--json", str(out)], cwd=ROOT, env=env, check=True, capture_output=True,
                   timeout=300)
    (record,) = records.load_records(out)
    return record


@pytest.mark.slow
def test_learning_benchmark_writes_a_record(tmp_path):
    record = _run_benchmark("learning.py", [
        "--env", "PamdpBandit-v0", "--pair", "dqn-sac", "--seeds", "1", "--first-seed", "2",
        "--jobs", "1", "--steps", "300", "--eval-freq", "150", "--eval-episodes", "2",
        "--final-episodes", "2"], tmp_path / "learning.json")
    assert (record["method"], record["env"], record["budget"]) == (
        "hybrid-dqn-sac", "PamdpBandit-v0", {"steps": 300})
    assert record["seeds"] == [2]
    (run,) = record["runs"]
    assert isinstance(run["best_return"], float) and isinstance(run["final_return"], float)
    assert run["best_success"] is None  # the bandit has no success
    assert run["wall_seconds"] > 0
    assert record["command"].startswith("python benchmarks/learning.py --env PamdpBandit-v0")


@pytest.mark.slow
def test_last_gap_benchmark_writes_a_record_of_its_evaluations(tmp_path):
    record = _run_benchmark("last_gap.py", [
        "--pairs", "dqn-sac", "--seeds", "1", "--first-seed", "4", "--total-timesteps", "512",
        "--eval-freq", "256", "--eval-episodes", "3"], tmp_path / "last_gap.json")
    assert (record["method"], record["env"], record["budget"], record["seeds"]) == (
        "hybrid-dqn-sac", "LastGap-v0", {"steps": 512}, [4])
    (run,) = record["runs"]
    assert 0.0 <= run["final_success"] <= run["best_success"] <= 1.0
    assert 0.0 < run["final_return"] <= 1.0 and run["wall_seconds"] > 0
    assert record["command"].startswith(
        "python benchmarks/last_gap.py --pairs dqn-sac --seeds 1 --first-seed 4 ")


@pytest.mark.slow
def test_baselines_benchmark_writes_a_record(tmp_path):
    record = _run_benchmark("baselines.py", [
        "--algos", "pdqn", "--envs", "PamdpBandit-v0", "--seed-list", "1", "--timesteps", "200",
        "--eval-episodes", "2", "--eval-freq", "100", "--out", str(tmp_path / "runs.jsonl")],
        tmp_path / "baselines.json")
    assert (record["method"], record["env"], record["budget"], record["seeds"]) == (
        "pdqn", "PamdpBandit-v0", {"steps": 200}, [1])
    (run,) = record["runs"]
    row = json.loads((tmp_path / "runs.jsonl").read_text().splitlines()[0])
    assert run["final_return"] == pytest.approx(row["mean_return"])
    assert run["best_return"] == pytest.approx(row["best_periodic_return"])


@pytest.mark.slow
def test_a_learning_study_with_a_journal_resumes_without_training_again(tmp_path):
    journal = tmp_path / "study.jsonl"
    args = ["--env", "PamdpBandit-v0", "--pair", "dqn-sac", "--seeds", "2", "--first-seed", "5",
            "--jobs", "1", "--steps", "200", "--eval-freq", "100", "--eval-episodes", "2",
            "--final-episodes", "2", "--journal", str(journal)]
    first = _run_benchmark("learning.py", args, tmp_path / "first.json")
    lines = journal.read_text().splitlines()
    assert sorted(json.loads(line)["seed"] for line in lines) == [5, 6]
    journal.write_text(lines[0] + "\n" + '{"seed": 6, "cut sho')  # a run cut short
    second = _run_benchmark("learning.py", args, tmp_path / "second.json")
    kept = json.loads(lines[0])["seed"]
    for a, b in zip(first["runs"], second["runs"]):
        if a["seed"] == kept:
            assert a == b  # read back, not trained again
        else:
            assert a["final_return"] == b["final_return"]  # trained again: same seed, same run
    other = _run_benchmark("learning.py", [*args[:-2], "--steps", "100", "--journal",
                                           str(journal)], tmp_path / "other.json")
    assert other["budget"] == {"steps": 100}  # other settings are never read from the journal


def _raced(method: str, final_success: list[float], date: str, reference: str,
           wall_per_10k_s: float) -> dict:
    runs = [{"seed": 200 + i, "best_return": 1.0, "best_success": 1.0, "final_return": 1.0,
             "final_success": s, "wall_seconds": 100.0} for i, s in enumerate(final_success)]
    record = records.make_record(method, "Platform-v0", {"steps": 60000}, runs, f"race {date}",
                                 600.0, race={"reference": reference, "solved_runs": 1,
                                              "first_solved_steps": 30000.0,
                                              "first_solved_wall_s": None,
                                              "wall_per_10k_s": wall_per_10k_s})
    record["date"] = date
    return record


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda race: race.pop("reference"), "'race' must have exactly the keys"),
        (lambda race: race.update(reference=""), "race.reference"),
        (lambda race: race.update(solved_runs=3), "race.solved_runs must be an int from 0 to 2"),
        (lambda race: race.update(wall_per_10k_s="slow"), "race.wall_per_10k_s"),
    ],
)
def test_a_race_record_names_what_is_wrong(change, named):
    record = _raced("hsac", [1.0, 0.5], "2026-12-18", "hsac", 50.0)
    change(record["race"])
    with pytest.raises(ValueError, match=named.replace("(", r"\(").replace(")", r"\)")):
        records.check_record(record, "race.json")


def test_the_race_page_takes_ratios_to_the_reference_of_the_latest_race():
    old_pair = _raced("hybrid-ppo-sac", [1.0, 0.5], "2026-12-18", "hybrid-ppo-sac", 60.0)
    peer = _raced("hsac", [1.0, 1.0], "2026-12-18", "hybrid-ppo-sac", 45.0)
    new_pair = _raced("hybrid-dqn-sac", [0.8, 0.8], "2026-12-20", "hybrid-dqn-sac", 30.0)
    page = records.render_race([old_pair, peer, new_pair, _record()],
                               figure=lambda env: f"assets/race_{env}.png")
    assert "ratio to hybrid-dqn-sac (success / return / wall)" in page
    # success 1.0 / 0.8, return 1.0 / 1.0, wall 45 / 30
    assert ("| hsac | 60,000 PAMDP steps | 200–201 | 1.000 | 1.000 | 1 of 2 | 30,000, — s | "
            "45 s | 1.25 / 1.00 / 1.50 |") in page
    assert "| hybrid-ppo-sac | 60,000 PAMDP steps | 200–201 | 0.750 |" in page
    assert "| hybrid-dqn-sac |" in page and "0.800 | 1.000 | 1 of 2" in page
    assert page.count("| hybrid-ppo-sac |") == 1  # a record without `race` is not raced
    assert "race 2026-12-18" in page and "race 2026-12-20" in page
    assert "![Platform-v0: mean evaluation return" in page and "assets/race_Platform-v0.png" in page


def test_the_race_page_shows_a_method_raced_twice_at_its_latest_race():
    before = _raced("hybrid-ppo-ppo", [0.5, 0.5], "2026-12-20", "hybrid-ppo-ppo", 20.0)
    peer = _raced("hppo", [1.0, 1.0], "2026-12-20", "hybrid-ppo-ppo", 10.0)
    after = _raced("hybrid-ppo-ppo", [1.0, 0.9], "2026-12-20", "hybrid-ppo-ppo", 30.0)
    page = records.render_race([before, peer, after])
    assert page.count("| hybrid-ppo-ppo |") == 1 and "| 0.950 |" in page
    assert "| 0.500 |" not in page  # the earlier race is on the results page only
    # H-PPO's success 1.0 against the latest race's 0.95
    assert "| hppo |" in page and "1.05 / " in page


def test_the_committed_races_render():
    raced = [r for path in sorted((ROOT / "docs" / "results").glob("*.json"))
             for r in records.load_records(path) if "race" in r]
    assert raced
    page = records.render_race(raced)
    assert all(f"## {r['env']}" in page for r in raced)
