"""benchmarks/race.py: a tiny race on the bandit, the JSON it writes, and its resumption."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RACE = ROOT / "benchmarks" / "race.py"
TINY = ["--envs", "PamdpBandit-v0", "--methods", "hybrid-dqn-sac", "mpdqn", "--seeds", "2",
        "--first-seed", "3", "--total-timesteps", "200", "--eval-freq", "100",
        "--n-eval-episodes", "3"]


def race(out: Path, *args: str) -> subprocess.CompletedProcess:
    """The tiny race, writing its results records too."""
    return subprocess.run(
        [sys.executable, str(RACE), *TINY, "--out", str(out), "--records",
         str(out / "records.json"), *args, "--", "torch_threads=1"],
        capture_output=True, text=True, timeout=900, check=False,
    )


@pytest.mark.slow
def test_a_tiny_race_reports_every_method_and_resumes(tmp_path: Path) -> None:
    result = race(tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert not (tmp_path / "race.lock").exists()  # the folder is free for the next race
    report = json.loads((tmp_path / "race.json").read_text())
    assert report["kind"] == "race" and report["command"].startswith("python benchmarks/race.py")
    runs = {(r["method"], r["seed"]): r for r in report["runs"]}
    assert set(runs) == {(m, s) for m in ("hybrid-dqn-sac", "mpdqn") for s in (3, 4)}
    for run in runs.values():
        assert run["status"] == "finished" and run["steps"] >= 200
        assert [t for t, _, _ in run["curve"]] == [0, 100, 200]
        assert (Path(run["run_dir"]) / "summary.json").exists()
    rows = {row["method"]: row for row in report["summary"]}
    assert rows["hybrid-dqn-sac"]["final_return_ratio"] == pytest.approx(1.0)
    mean = sum(runs[("mpdqn", s)]["final_return"] for s in (3, 4)) / 2
    assert rows["mpdqn"]["final_return"] == pytest.approx(mean)
    assert rows["mpdqn"]["final_return_ratio"] == pytest.approx(
        mean / rows["hybrid-dqn-sac"]["final_return"])
    assert "| PamdpBandit-v0 | hybrid-dqn-sac | 2 |" in result.stdout
    assert (tmp_path / "race_PamdpBandit-v0.png").stat().st_size > 0
    sys.path.insert(0, str(RACE.parent))
    try:
        from records import load_records
    finally:
        sys.path.remove(str(RACE.parent))
    made = load_records(tmp_path / "records.json")  # what the docs build checks
    assert [(r["method"], r["seeds"]) for r in made] == [("hybrid-dqn-sac", [3, 4]),
                                                          ("mpdqn", [3, 4])]
    assert made[1]["runs"][0]["final_return"] == runs[("mpdqn", 3)]["final_return"]
    assert made[1]["race"]["reference"] == "hybrid-dqn-sac"  # what the Race page renders
    assert made[1]["race"]["wall_per_10k_s"] == pytest.approx(rows["mpdqn"]["wall_per_10k_s"])

    again = race(tmp_path)  # finished runs are skipped, the same figures come back
    assert again.returncode == 0, again.stdout + again.stderr
    assert json.loads((tmp_path / "race.json").read_text())["summary"] == report["summary"]
    # the records' wall time is the race's over both invocations, not the second's few seconds
    wall = json.loads((tmp_path / "race-wall.json").read_text())["seconds"]
    assert load_records(tmp_path / "records.json")[0]["wall_seconds"] == pytest.approx(wall)
    assert wall > made[0]["wall_seconds"] >= sum(r["wall_time_s"] for r in runs.values()) / 2

    # the kept models, played on episodes that no evaluation saw: the same figures every time
    held_out = [sys.executable, str(ROOT / "benchmarks" / "held_out.py"),
                runs[("mpdqn", 3)]["run_dir"], runs[("hybrid-dqn-sac", 4)]["run_dir"],
                "--episodes", "4"]
    first, second = (subprocess.run([*held_out, "--json", str(tmp_path / f"held-out-{i}.json")],
                                    capture_output=True, text=True, timeout=300, check=True)
                     for i in (1, 2))
    assert first.stdout == second.stdout
    rows = json.loads((tmp_path / "held-out-1.json").read_text())["runs"]
    assert [(r["seed"], r["final_return"]) for r in rows] == [
        (3, runs[("mpdqn", 3)]["final_return"]), (4, runs[("hybrid-dqn-sac", 4)]["final_return"])]
    for row in rows:
        for model in ("best_model_held_out", "final_model_held_out"):
            assert 0.0 <= row[model]["mean_return"] <= 3.0  # three rewards in [0, 1]

    # the pair played with each half greedy or sampled; MP-DQN has no halves and is skipped
    gap = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "greedy_gap.py"), runs[("mpdqn", 3)]["run_dir"],
         runs[("hybrid-dqn-sac", 4)]["run_dir"], "--episodes", "3", "--json",
         str(tmp_path / "gap.json")], capture_output=True, text=True, timeout=300, check=True)
    assert "not a pair (mpdqn), skipped" in gap.stderr
    (row,) = json.loads((tmp_path / "gap.json").read_text())["runs"]
    assert row["seed"] == 4 and len(row) == 6


def test_the_queue_alternates_methods_so_that_they_share_the_load() -> None:
    sys.path.insert(0, str(RACE.parent))
    try:
        import race as module
    finally:
        sys.path.remove(str(RACE.parent))
    runs = module.queue(["A-v0", "B-v0"], ["hybrid", "hppo"], range(100, 102))
    assert [(r.seed, r.env, r.method) for r in runs[:4]] == [
        (100, "A-v0", "hybrid"), (100, "A-v0", "hppo"), (100, "B-v0", "hybrid"),
        (100, "B-v0", "hppo")]
    assert len(runs) == 8 and len({r.key for r in runs}) == 8


def test_a_damaged_wall_time_file_is_named(tmp_path: Path) -> None:
    (tmp_path / "race-wall.json").write_text("{}")
    result = race(tmp_path)
    assert result.returncode != 0 and "race-wall.json is not a race's wall time" in result.stderr
    assert not (tmp_path / "race.json").exists()  # refused before anything ran


def test_an_unknown_domain_is_refused_before_anything_runs(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, str(RACE), "--envs", "Nowhere-v0", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert result.returncode != 0 and "no env config group has id 'Nowhere-v0'" in result.stderr
    assert not any(tmp_path.iterdir())


def test_a_second_race_on_one_folder_is_refused_and_names_the_holder(tmp_path: Path) -> None:
    import os

    from pamdp.experiments.processes import worker_identity

    lock = tmp_path / "race.lock"
    holder = {**worker_identity(), "command": ["race.py"]}
    lock.write_text(json.dumps(holder))
    result = race(tmp_path)
    assert result.returncode != 0
    assert "another race holds" in result.stderr and str(os.getpid()) in result.stderr
    assert json.loads(lock.read_text()) == holder  # the holder's lock is left alone
    assert not (tmp_path / "race.json").exists() and not (tmp_path / "PamdpBandit-v0").exists()


def test_a_lock_left_by_a_dead_race_is_taken_over_and_released(tmp_path: Path) -> None:
    from pamdp.experiments.processes import worker_identity

    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    lock = tmp_path / "race.lock"
    lock.write_text(json.dumps({**worker_identity(), "pid": gone.pid, "start": None,
                                "command": []}))
    (tmp_path / "race-wall.json").write_text("{}")  # stops the race right after the lock
    result = race(tmp_path)
    assert "race-wall.json is not a race's wall time" in result.stderr, result.stderr
    assert "another race holds" not in result.stderr
    assert not lock.exists()  # released on the way out
