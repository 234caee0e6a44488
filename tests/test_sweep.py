"""Tests of ``pamdp train -m``: the joblib, submitit and Ray launchers, a failing job among
finished ones, and a re-run that only trains what is missing."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from helpers import pamdp_cli

#: Tiny bandit runs of DQN and (unless a test sweeps it) SAC: a couple of seconds each.
TINY = [
    "env=bandit",
    "discrete=dqn",
    "total_timesteps=200",
    "eval_freq=100",
    "n_eval_episodes=3",
    "torch_threads=1",
]


def pamdp_multirun(
    *args: str, sweep_dir: Path, timeout: float = 300
) -> subprocess.CompletedProcess:
    return pamdp_cli(
        "train", "-m", *TINY, *args, f"hydra.sweep.dir={sweep_dir}",
        cwd=sweep_dir.parent, timeout=timeout,
    )


def summaries(sweep_dir: Path) -> dict[str, dict]:
    """Run directory (relative to the sweep) -> its summary.json."""
    return {
        str(p.parent.relative_to(sweep_dir)): json.loads(p.read_text())
        for p in sweep_dir.rglob("summary.json")
    }


@pytest.mark.slow
def test_a_failing_job_does_not_stop_the_others_and_a_rerun_skips_finished_ones(
    tmp_path: Path,
) -> None:
    sweep_dir = tmp_path / "sweep"
    # PPO has no buffer_size: the hybrid-dqn-ppo job fails, hybrid-dqn-sac trains.
    args = ["continuous=sac,ppo", "+continuous.kwargs.buffer_size=500"]
    first = pamdp_multirun(*args, sweep_dir=sweep_dir)
    assert first.returncode == 1, first.stderr
    runs = summaries(sweep_dir)
    sac = "PamdpBandit-v0/hybrid-dqn-sac/seed0"
    ppo = "PamdpBandit-v0/hybrid-dqn-ppo/seed0"
    assert set(runs) == {sac, ppo}
    assert runs[sac]["status"] == "finished" and runs[sac]["total_timesteps"] == 200
    assert runs[ppo]["status"] == "failed"
    assert "buffer_size" in runs[ppo]["error"]
    assert "Failed runs" in first.stderr
    assert f"{sweep_dir / ppo}: TypeError" in first.stderr and "buffer_size" in first.stderr
    assert "2 runs, 1 trained, 0 skipped (finished before), 1 failed." in first.stdout
    assert "| hybrid-dqn-sac | PamdpBandit-v0 | 0 | finished | 200 |" in first.stdout

    # The re-run (after, say, an interruption) leaves the finished run alone.
    finished = sweep_dir / sac / "eval.csv"
    stamp = finished.stat().st_mtime_ns
    second = pamdp_multirun(*args, sweep_dir=sweep_dir)
    assert second.returncode == 1
    assert "2 runs, 0 trained, 1 skipped (finished before), 1 failed." in second.stdout
    assert finished.stat().st_mtime_ns == stamp
    assert summaries(sweep_dir)[sac] == runs[sac]


@pytest.mark.slow
def test_submitit_local_runs_the_grid_and_its_rerun_trains_only_missing_runs(
    tmp_path: Path,
) -> None:
    sweep_dir = tmp_path / "sweep"
    launcher = ["hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10"]
    first = pamdp_multirun(*launcher, "continuous=sac", "seed=0,1", sweep_dir=sweep_dir)
    assert first.returncode == 0, first.stderr
    runs = summaries(sweep_dir)
    assert sorted(runs) == [f"PamdpBandit-v0/hybrid-dqn-sac/seed{s}" for s in (0, 1)]
    assert {r["status"] for r in runs.values()} == {"finished"}
    assert (sweep_dir / ".submitit").is_dir()

    # Interrupted before seed 2 ran: the re-run with the whole grid trains seed 2 only.
    stamps = {p: p.stat().st_mtime_ns for p in sweep_dir.rglob("eval.csv")}
    second = pamdp_multirun(*launcher, "continuous=sac", "seed=0,1,2", sweep_dir=sweep_dir)
    assert second.returncode == 0, second.stderr
    assert "3 runs, 1 trained, 2 skipped (finished before), 0 failed." in second.stdout
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert summaries(sweep_dir)["PamdpBandit-v0/hybrid-dqn-sac/seed2"]["status"] == "finished"


@pytest.mark.slow
def test_ray_launcher_on_a_local_ray_instance(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    result = pamdp_multirun(
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        "+hydra.launcher.ray.init.include_dashboard=false",
        "continuous=sac",
        "seed=0,1",
        sweep_dir=sweep_dir,
    )
    assert result.returncode == 0, result.stderr
    runs = summaries(sweep_dir)
    assert sorted(runs) == [f"PamdpBandit-v0/hybrid-dqn-sac/seed{s}" for s in (0, 1)]
    assert {r["status"] for r in runs.values()} == {"finished"}
    assert "2 runs, 2 trained, 0 skipped (finished before), 0 failed." in result.stdout


@pytest.mark.slow
@pytest.mark.parametrize("n_jobs", [1, 2])
def test_a_job_refused_by_its_run_directory_leaves_it_alone_and_is_counted(
    tmp_path: Path, n_jobs: int
) -> None:
    """Two jobs forced into one directory: one trains, the other is refused (by the other
    configuration, or with simultaneous jobs possibly by the lock) and changes nothing."""
    sweep_dir = tmp_path / "sweep"
    shared = ["continuous=sac", "seed=0,1", "hydra.sweep.subdir=shared",
              f"hydra.launcher.n_jobs={n_jobs}"]
    result = pamdp_multirun(*shared, sweep_dir=sweep_dir)
    assert result.returncode == 1
    assert "2 runs, 1 trained, 0 skipped (finished before), 1 failed." in result.stdout
    refusals = ("there, ", "is in use by another pamdp train process")
    assert any(r in result.stderr for r in refusals), result.stderr
    run_dir = sweep_dir / "shared"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished"
    assert f"seed: {summary['seed']}" in (run_dir / ".hydra" / "config.yaml").read_text()
    assert not (run_dir / "error.txt").exists()


@pytest.mark.slow
def test_every_configuration_of_a_sweep_gets_its_own_directory(tmp_path: Path) -> None:
    """Sweeping an SB3 keyword: each value its own run directory, its own error, and the
    summary counts what happened (simultaneous jobs)."""
    sweep_dir = tmp_path / "sweep"
    result = pamdp_cli(
        "train", "-m", "env=bandit", "discrete=ppo", "continuous=ppo", "total_timesteps=256",
        "eval_freq=128", "n_eval_episodes=3", "torch_threads=1",
        "+discrete.kwargs.n_steps=64,-4", "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={sweep_dir}", cwd=tmp_path, timeout=300,
    )
    assert result.returncode == 1
    runs = summaries(sweep_dir)
    good = "PamdpBandit-v0/hybrid-ppo-ppo/discrete.kwargs.n_steps=64/seed0"
    bad = "PamdpBandit-v0/hybrid-ppo-ppo/discrete.kwargs.n_steps=-4/seed0"
    assert set(runs) == {good, bad}
    assert runs[good]["status"] == "finished"
    assert runs[bad]["status"] == "failed" and "n_steps=-4" in runs[bad]["error"]
    assert "2 runs, 1 trained, 0 skipped (finished before), 1 failed." in result.stdout


@pytest.mark.slow
def test_a_run_directory_is_held_by_one_process_at_a_time(tmp_path: Path) -> None:
    from pamdp.experiments import rundir, train

    with train._exclusive(tmp_path / "run"):
        with pytest.raises(rundir.RunDirConflict, match="is in use by another pamdp train"):
            with train._exclusive(tmp_path / "run"):
                pass
    with train._exclusive(tmp_path / "run"):  # released
        pass
    assert list((tmp_path / "run").iterdir()) == []
