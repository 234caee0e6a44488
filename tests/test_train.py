"""Tests of ``pamdp train`` (single runs): artifacts, the summary contract, determinism,
resume after a kill, skipping finished runs, and one-line configuration errors."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from omegaconf import OmegaConf

from helpers import pamdp_cli
from pamdp import HybridPolicy, cli
from pamdp.evaluation import EVAL_COLUMNS
from pamdp.experiments import config, methods, rundir, train

SUMMARY_KEYS = {
    "algo",
    "env",
    "discrete",
    "continuous",
    "seed",
    "preset",
    "status",
    "total_timesteps",
    "requested_timesteps",
    "best_mean_return",
    "final_mean_return",
    "best_success_rate",
    "final_success_rate",
    "wall_time_s",
    "steps_per_s",
    "versions",
}
VERSION_KEYS = {"python", "pamdp", "stable_baselines3", "torch", "gymnasium", "numpy"}
#: A few hundred bandit steps of DQN-SAC: a couple of seconds.
TINY = [
    "env=bandit",
    "discrete=dqn",
    "continuous=sac",
    "total_timesteps=300",
    "eval_freq=100",
    "n_eval_episodes=5",
    "torch_threads=1",
]


def pamdp_train(*args: str, cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess:
    """``pamdp train ARGS`` in a fresh process."""
    return pamdp_cli("train", *args, cwd=cwd, timeout=timeout)


def eval_rows(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "eval.csv", newline="") as f:
        return list(csv.DictReader(f))


def wait_for_checkpoint(process: subprocess.Popen, run_dir: Path, steps: int) -> None:
    """Wait (up to 2 minutes) until the run's checkpoint covers ``steps`` PAMDP steps."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        meta = rundir.read_json(run_dir / "checkpoint.json")
        if meta is not None and meta["num_timesteps"] >= steps:
            return
        time.sleep(0.05)
    pytest.fail(f"no checkpoint after {steps} steps")


def snapshot(directory: Path) -> dict[str, bytes | None]:
    """Every file (its bytes) and directory (``None``) under ``directory``."""
    return {
        str(p.relative_to(directory)): p.read_bytes() if p.is_file() else None
        for p in sorted(directory.rglob("*"))
    }


def numbers(rows: list[dict[str, str]]) -> list[list[str]]:
    """The evaluation results of each row, without the wall time."""
    return [[row[c] for c in EVAL_COLUMNS if c != "wall_time_s"] for row in rows]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    root = tmp_path_factory.mktemp("tiny")
    result = pamdp_train(*TINY, f"hydra.run.dir={root / 'run'}", cwd=root)
    assert result.returncode == 0, result.stderr
    return root / "run", result


@pytest.mark.slow
def test_a_run_writes_every_artifact(tiny_run: tuple[Path, subprocess.CompletedProcess]) -> None:
    run_dir, result = tiny_run
    for name in (
        "best_model.zip",
        "final_model.zip",
        "checkpoint.zip",
        "checkpoint.json",
        "eval.csv",
        "summary.json",
        "config.yaml",
        ".hydra/config.yaml",
        ".hydra/overrides.yaml",
    ):
        assert (run_dir / name).is_file(), name
    assert list((run_dir / "monitor").glob("*.monitor.csv"))
    assert {p.name.split("_")[0] for p in (run_dir / "tb").iterdir()} == {"discrete", "continuous"}
    assert list((run_dir / "tb").rglob("events.out.tfevents.*"))
    assert not list(run_dir.glob(".*.tmp*")), "a temporary file was left behind"

    rows = eval_rows(run_dir)
    assert list(rows[0]) == list(EVAL_COLUMNS)
    assert [int(r["timesteps"]) for r in rows] == [0, 100, 200, 300]

    meta = json.loads((run_dir / "checkpoint.json").read_text())
    assert meta["num_timesteps"] == 300
    assert meta["config"]["total_timesteps"] == 300
    assert set(meta["rng"]) == {"python", "numpy", "torch"}

    # config.yaml is the whole configuration the run trained with, its preset applied.
    resolved = OmegaConf.load(run_dir / "config.yaml")
    assert resolved.preset == "tuned" and resolved.total_timesteps == 300
    assert resolved.partner_exploration == "discrete"  # from PamdpBandit-v0.yaml's default
    assert OmegaConf.load(run_dir / ".hydra" / "config.yaml").partner_exploration is None
    assert meta["config"]["partner_exploration"] == "discrete"

    summary = json.loads((run_dir / "summary.json").read_text())
    assert set(summary) == SUMMARY_KEYS
    assert set(summary["versions"]) == VERSION_KEYS
    returns = [float(r["mean_return"]) for r in rows]
    assert summary == {
        **summary,
        "algo": "hybrid",
        "env": "PamdpBandit-v0",
        "discrete": "dqn",
        "continuous": "sac",
        "seed": 0,
        "preset": "tuned",
        "status": "finished",
        "total_timesteps": 300,
        "requested_timesteps": 300,
        "best_mean_return": pytest.approx(max(returns)),
        "final_mean_return": pytest.approx(returns[-1]),
        "best_success_rate": None,
        "final_success_rate": None,  # the bandit reports none
    }
    assert summary["wall_time_s"] > 0
    assert summary["steps_per_s"] == pytest.approx(300 / summary["wall_time_s"], rel=1e-3)

    table = [line for line in result.stdout.splitlines() if line.startswith("|")]
    assert table[0].startswith("| method | env | seed |")
    row = "| hybrid-dqn-sac | PamdpBandit-v0 | 0 | finished | 300 |"
    assert any(line.startswith(row) for line in table)

    agent = HybridPolicy.load(run_dir / "final_model.zip")
    k, params = agent.predict([0.1, -0.2, 0.0])[0]
    assert 0 <= k < 3 and len(params) == 3


@pytest.mark.slow
def test_same_config_and_seed_give_the_same_numbers(
    tiny_run: tuple[Path, subprocess.CompletedProcess], tmp_path: Path
) -> None:
    run_dir, _ = tiny_run
    again = pamdp_train(*TINY, f"hydra.run.dir={tmp_path / 'again'}", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert numbers(eval_rows(tmp_path / "again")) == numbers(eval_rows(run_dir))


@pytest.mark.slow
def test_a_finished_run_is_skipped(tiny_run: tuple[Path, subprocess.CompletedProcess]) -> None:
    run_dir, _ = tiny_run
    before = {
        p: p.stat().st_mtime_ns
        for p in (run_dir / "summary.json", run_dir / "eval.csv", run_dir / "final_model.zip")
    }
    result = pamdp_train(*TINY, f"hydra.run.dir={run_dir}", cwd=run_dir.parent)
    assert result.returncode == 0, result.stderr
    assert "Skipped" in result.stdout
    assert "| hybrid-dqn-sac | PamdpBandit-v0 | 0 | finished | 300 |" in result.stdout
    assert {p: p.stat().st_mtime_ns for p in before} == before


@pytest.mark.slow
@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("total_timesteps=600", "another configuration (total_timesteps: 300 there, 600 here)"),
        ("env=goal", "env.id: 'PamdpBandit-v0' there, 'Goal-v0' here"),
        ("total_timesteps=-5", "total_timesteps must be a positive integer"),
    ],
)
def test_a_refused_run_leaves_the_directory_byte_for_byte(
    tiny_run: tuple[Path, subprocess.CompletedProcess], override: str, expected: str
) -> None:
    run_dir, _ = tiny_run
    before = snapshot(run_dir)
    result = pamdp_train(*TINY, override, f"hydra.run.dir={run_dir}", cwd=run_dir.parent)
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], result.stderr
    assert snapshot(run_dir) == before, "the refused run changed the directory"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda d: (d / "checkpoint.json").write_text('{"format": 1, "num_ti'),
         "checkpoint.json is unreadable"),
        (lambda d: (d / "checkpoint.json").write_text("[1, 2]"), "holds a JSON list"),
        (lambda d: (d / "checkpoint.json").write_text('{"format": 1}'),
         "has no valid 'num_timesteps'"),
        (lambda d: (d / "checkpoint.zip").unlink(), "checkpoint.zip, which is missing"),
        (lambda d: [(d / n).unlink() for n in ("checkpoint.json", "summary.json")],
         "no readable summary.json or checkpoint.json"),
    ],
    ids=["truncated", "list", "incomplete", "no-zip", "no-meta-no-summary"],
)
def test_a_damaged_run_is_refused_not_restarted(
    tiny_run: tuple[Path, subprocess.CompletedProcess],
    tmp_path: Path,
    damage: Any,
    expected: str,
) -> None:
    """An interrupted run whose checkpoint cannot be resumed from keeps its results."""
    run_dir = tmp_path / "run"
    shutil.copytree(tiny_run[0], run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    (run_dir / "summary.json").write_text(json.dumps({**summary, "status": "running"}))
    damage(run_dir)
    before = snapshot(run_dir)
    result = pamdp_train(*TINY, f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert expected in lines[0] and f"delete {run_dir}" in lines[0]
    assert snapshot(run_dir) == before


def test_the_summary_tells_trained_from_requested_steps() -> None:
    """PPO's turns are whole rollouts: 3000 requested steps can train 3072."""
    cfg = OmegaConf.create(
        {"algo": {"name": "hybrid"}, "env": {"id": "Platform-v0"}, "discrete": {"name": "ppo"},
         "continuous": {"name": "ppo"}, "seed": 0, "preset": "tuned", "total_timesteps": 3000}
    )
    summary = rundir.summarize(cfg, "finished", 3072, 10.0, [])
    assert summary["total_timesteps"] == 3072 and summary["requested_timesteps"] == 3000


@pytest.mark.slow
def test_a_killed_run_resumes_from_its_checkpoint(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    args = [
        "env=bandit",
        "discrete=dqn",
        "continuous=sac",
        "total_timesteps=1500",
        "eval_freq=250",
        "n_eval_episodes=5",
        "torch_threads=1",
        f"hydra.run.dir={run_dir}",
    ]
    process = subprocess.Popen(
        [sys.executable, "-m", "pamdp.cli", "train", *args],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        wait_for_checkpoint(process, run_dir, 250)
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    stopped = rundir.read_json(run_dir / "summary.json")
    assert stopped is not None and stopped["status"] == "running"
    done = rundir.read_json(run_dir / "checkpoint.json")["num_timesteps"]
    assert done < 1500
    kept = [r for r in eval_rows(run_dir) if int(r["timesteps"]) <= done]

    result = pamdp_train(*args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"resumed {run_dir} at step" in result.stdout + result.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["total_timesteps"] == 1500
    rows = eval_rows(run_dir)
    assert rows[: len(kept)] == kept, "evaluations before the checkpoint are kept"
    steps = [int(r["timesteps"]) for r in rows]
    assert steps == sorted(set(steps)) and steps[-1] == 1500
    assert summary["wall_time_s"] >= stopped["wall_time_s"]
    # The Monitor log holds the episodes of the steps the run kept, in time order: the bandit's
    # 3-step episodes add up to the 1500 steps trained, less the two episodes cut by the resume.
    episodes = monitor_rows(run_dir)
    assert 1500 - 6 <= sum(int(e["l"]) for e in episodes) <= 1500
    times = [float(e["t"]) for e in episodes]
    assert times == sorted(times), "the time column goes backwards"


def monitor_rows(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "monitor" / "0.monitor.csv", newline="") as f:
        assert f.readline().startswith("#{")
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_resuming_drops_the_episodes_of_the_discarded_steps_from_the_monitor_log(
    tmp_path: Path,
) -> None:
    log = tmp_path / "0.monitor.csv"
    episodes = "".join(f"1.0,3,{0.1 * i:.1f}\n" for i in range(1, 11))
    log.write_text('#{"t_start": 0, "env_id": "x"}\nr,l,t\n' + episodes + "1.0,3,1.")
    with open(log, "a") as appending:  # the resumed Monitor has it open already
        rundir.truncate_monitor_logs(tmp_path, 10)
        appending.write("2.0,3,1.2\n")
    rows = log.read_text().splitlines()[2:]
    assert rows == ["1.0,3,0.1", "1.0,3,0.2", "1.0,3,0.3", "2.0,3,1.2"]


@pytest.mark.slow
def test_ctrl_c_ends_with_one_line_and_an_interrupted_run_that_resumes(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    # Long enough that a loaded machine cannot finish the run before the signal arrives.
    args = [*TINY, "total_timesteps=4000", "eval_freq=250", f"hydra.run.dir={run_dir}"]
    process = subprocess.Popen(
        [sys.executable, "-m", "pamdp.cli", "train", *args],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # A test run started in the background (`cmd &`) inherits an ignored SIGINT, and Python
        # then keeps ignoring it: give the run the terminal's default, as for a user's Ctrl-C.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        wait_for_checkpoint(process, run_dir, 250)
        os.kill(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    done = rundir.read_json(run_dir / "checkpoint.json")["num_timesteps"]
    assert process.returncode == 130
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert lines == [
        f"pamdp train: interrupted at step {done}; run the same command to resume."
    ], stderr
    summary = rundir.read_json(run_dir / "summary.json")
    assert summary["status"] == "interrupted" and summary["total_timesteps"] == done
    result = pamdp_train(*args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert rundir.read_json(run_dir / "summary.json")["status"] == "finished"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("total_timesteps=-5", "pamdp train: error: total_timesteps must be a positive integer"),
        ("+not_a_key=1", "pamdp train: error: Unknown key not_a_key"),
        ("+discrete.kwargs.not_an_arg=1", "unexpected keyword argument 'not_an_arg'"),
        ("+discrete.kwargs.learning_rate=abc", "Invalid arguments for the discrete agent DQN"),
    ],
)
def test_bad_values_give_a_one_line_error(override: str, expected: str, tmp_path: Path) -> None:
    result = pamdp_train(*TINY, override, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("pamdp train: error: ") and expected in lines[0]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("not_a_key=1", "Could not override 'not_a_key'"),
        ("algo=nope", "Could not find 'algo/nope'"),
        ("discrete=sac", "Could not find 'discrete/sac'"),
        ("seed=abc", "Value 'abc' of type 'str' could not be converted to Integer"),
    ],
)
def test_hydra_rejects_unknown_keys_and_choices(
    override: str, expected: str, tmp_path: Path
) -> None:
    result = pamdp_train(*TINY, override, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert result.returncode == 1
    assert expected in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "run").exists()


def test_cli_help_version_and_unknown_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("pamdp ")
    assert cli.main(["--help"]) == 0
    assert "train" in capsys.readouterr().out
    assert cli.main(["fly"]) == 2
    assert "unknown command 'fly'" in capsys.readouterr().err


def test_the_schema_and_the_yaml_agree() -> None:
    """Every top-level key of the schema has a default in conf/train.yaml (and no other)."""
    from omegaconf import OmegaConf

    primary = OmegaConf.load(train.CONFIG_DIR / "train.yaml")
    keys = {k for k in primary if k not in ("defaults", "hydra")}
    nested = {"env", "algo", "discrete", "continuous"}
    schema = {f.name for f in dataclasses.fields(config.TrainConfig)} - nested
    assert keys == schema
    for algo in (train.CONFIG_DIR / "algo").glob("*.yaml"):
        assert OmegaConf.load(algo).name in methods.METHODS, algo.name


@pytest.mark.parametrize("experiment", ["quick", "paper_platform", "paper_goal"])
def test_the_experiments_compose(experiment: str) -> None:
    from hydra import compose, initialize_config_dir
    from omegaconf import open_dict

    with initialize_config_dir(str(train.CONFIG_DIR), version_base="1.3"):
        cfg = compose("train", overrides=[f"+experiment={experiment}"], return_hydra_config=True)
    grid = cfg.hydra.sweeper.params
    with open_dict(cfg):
        del cfg["hydra"]  # the task function never sees it
    cfg = config.apply_preset(cfg)
    config.check_config(cfg)
    assert cfg.name == experiment
    if experiment.startswith("paper_"):
        assert cfg.preset == "paper" and cfg.partner_exploration == "both"
        assert cfg.turn_steps == 2048 and dict(cfg.continuous.kwargs) == {}
        assert cfg.total_timesteps == 1_000_000
        assert cfg.env.id == {"paper_platform": "Platform-v0", "paper_goal": "Goal-v0"}[experiment]
        assert dict(grid) == {
            "discrete": "dqn,ppo,a2c",
            "continuous": "sac,td3,ddpg,ppo,a2c",
            "seed": "range(50)",
        }


def test_the_agent_groups_are_the_registry() -> None:
    """``discrete=NAME`` / ``continuous=NAME`` offer exactly the registry's algorithms of that
    role (SB3's defaults), plus ``auto``, the environment's default pair."""
    from hydra import compose, initialize_config_dir
    from hydra.core.config_store import ConfigStore

    from pamdp.algos import algorithm_names

    store = ConfigStore.instance().repo
    for role in ("discrete", "continuous"):
        options = {name.removesuffix(".yaml") for name in store[role]}
        assert options == {*algorithm_names(role), "auto"}
        assert not list((train.CONFIG_DIR / role).glob("*.yaml")), "one source of options"
    with initialize_config_dir(str(train.CONFIG_DIR), version_base="1.3"):
        for role in ("discrete", "continuous"):
            for name in algorithm_names(role):
                cfg = compose("train", overrides=[f"{role}={name}"])
                assert cfg[role].name == name and dict(cfg[role].kwargs) == {}
        goal = compose("train", overrides=["env=goal"])
        assert (goal.discrete.name, goal.continuous.name) == ("dqn", "sac")


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["pdqn", "mpdqn", "paddpg", "qpamdp", "hppo", "hsac"])
def test_baselines_run_through_the_same_runner(algo, tmp_path):
    run_dir = tmp_path / "run"
    args = [f"algo={algo}", "env=bandit", "total_timesteps=300", "eval_freq=150",
            "n_eval_episodes=3", f"hydra.run.dir={run_dir}"]
    if algo == "hppo":  # whole rollouts of SB3's PPO within the small budget
        args += ["+algo.kwargs.n_steps=100", "+algo.kwargs.batch_size=50"]
    result = pamdp_train(*args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["algo"] == algo and summary["status"] == "finished"
    assert summary["discrete"] is None and summary["continuous"] is None
    assert summary["total_timesteps"] >= 300
    assert eval_rows(run_dir)[0]["timesteps"] == "0"
    assert (run_dir / "best_model.zip").exists() and (run_dir / "final_model.zip").exists()
    again = pamdp_train(*args, cwd=tmp_path)
    assert again.returncode == 0 and "Skipped" in again.stdout + again.stderr


@pytest.mark.slow
def test_a_bad_baseline_keyword_is_a_one_line_error(tmp_path):
    result = pamdp_train("algo=pdqn", "env=bandit", "+algo.kwargs.no_such_option=1",
                         f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert result.returncode != 0
    assert "no_such_option" in result.stderr and "Traceback" not in result.stderr
