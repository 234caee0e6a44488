"""Tests of ``benchmarks/goal_plays.py``: the fixed plays it scores and the table it prints."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from pamdp.envs.goal import GoalEnv

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "goal_plays.py"


@pytest.fixture(scope="module")
def goal_plays():
    spec = importlib.util.spec_from_file_location("goal_plays", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_band_seeds_start_in_their_band(goal_plays) -> None:
    seeds = goal_plays.band_seeds(10.0, 13.5, 4, first_seed=7)
    assert len(seeds) == 4 and seeds == sorted(set(seeds)) and seeds[0] >= 7
    env = GoalEnv()
    for seed in seeds:
        env.reset(seed=seed)
        assert 10.0 <= env.state_vector()[1] < 13.5


def test_plays_end_in_a_shot_and_cover_the_grids(goal_plays) -> None:
    kicks, shots = [0.0, 5.0], [-3.0, 0.0, 3.0]
    plays = goal_plays.plays(kicks, shots)
    assert len(plays) == 3 + 2 * 3 + 2 * 2 * 3 and len(set(plays)) == len(plays)
    assert all(play[-1][0] == goal_plays.SHOOT for play in plays)
    assert all(action == goal_plays.KICK for play in plays for action, _ in play[:-1])
    assert ((goal_plays.KICK, 5.0), (goal_plays.KICK, 0.0), (goal_plays.SHOOT, 3.0)) in plays


def test_a_play_replays_the_same_episode(goal_plays) -> None:
    play = ((goal_plays.KICK, 3.0), (goal_plays.KICK, 1.0), (goal_plays.SHOOT, -5.0))
    outcomes = [goal_plays.scores(seed, play) for seed in range(40)]
    assert outcomes == [goal_plays.scores(seed, play) for seed in range(40)]
    assert any(outcomes)  # this play scores from some starts


def test_a_shot_from_the_start_line_is_caught(goal_plays) -> None:
    assert not any(goal_plays.scores(seed, ((goal_plays.SHOOT, h),))
                   for seed in range(10) for h in (-5.0, 0.0, 5.0))


def test_the_table_has_a_row_per_band(goal_plays) -> None:
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--starts", "2", "--kick-max", "2", "--shot-step", "7",
         "--check-starts", "3"],
        capture_output=True, text=True, timeout=300, check=True,
    ).stdout.splitlines()
    assert out[0] == "Goal-v0: the best of 39 open-loop plays, 2 starts a band"
    rows = [line for line in out if line.startswith("| [")]
    assert len(rows) == len(goal_plays.BANDS)
    for row in rows:
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert all(0.0 <= float(cell) <= 1.0 for cell in cells[1:4])
        assert cells[4].endswith(("shoot -7", "shoot 0", "shoot 7"))
        assert 0.0 <= float(cells[5]) <= 1.0
