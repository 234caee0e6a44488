"""Tests of ``pamdp enjoy``: replaying a run's models, and recording (or refusing to)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from omegaconf import OmegaConf

from helpers import pamdp_cli
from pamdp import HybridPolicy
from pamdp.experiments import enjoy
from pamdp.hybrid.views import with_action


def trained_run(root: Path, *overrides: str) -> Path:
    run_dir = root / "run"
    result = pamdp_cli(
        "train", "discrete=dqn", "continuous=sac", "eval_freq=100", "n_eval_episodes=3",
        "torch_threads=1", *overrides, f"hydra.run.dir={run_dir}", cwd=root,
    )
    assert result.returncode == 0, result.stderr
    return run_dir


@pytest.fixture(scope="module")
def bandit_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return trained_run(tmp_path_factory.mktemp("bandit"), "env=bandit", "total_timesteps=200")


@pytest.mark.slow
def test_enjoy_prints_the_returns(bandit_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert enjoy.main([str(bandit_run), "--episodes", "3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("PamdpBandit-v0, best_model.zip, 3 episodes:")
    assert out.count("  episode ") == 3 and "mean return " in out


@pytest.mark.slow
def test_the_same_seed_replays_the_same_episodes(
    bandit_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    outputs = []
    for _ in range(2):
        assert enjoy.main([str(bandit_run), "--model", "final", "--episodes", "2"]) == 0
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1] and "final_model.zip" in outputs[0]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--record", "out.gif"], "PamdpBandit-v0 cannot render in 'rgb_array' mode"),
        (["--record", "out.avi"], "the file must end in .gif or .mp4"),
        (["--model", "nowhere.zip"], "No model at nowhere.zip"),
    ],
)
def test_clear_errors(
    bandit_run: Path,
    args: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert enjoy.main([str(bandit_run), *args]) == 1
    err = capsys.readouterr().err
    assert err.startswith("pamdp enjoy: error: ") and message in err
    assert not list(tmp_path.iterdir()), "nothing is written on an error"


@pytest.mark.slow
def test_mp4_without_ffmpeg_suggests_a_gif(
    bandit_run: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    if importlib.util.find_spec("imageio_ffmpeg") is not None:
        pytest.skip("imageio-ffmpeg is installed")
    out = tmp_path / "out.mp4"
    assert enjoy.main([str(bandit_run), "--record", str(out)]) == 1
    err = capsys.readouterr().err
    assert "needs imageio-ffmpeg" in err and str(out.with_suffix(".gif")) in err


def test_a_baseline_run_replays_the_same_episodes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = trained_run(tmp_path, "algo=hsac", "env=bandit", "total_timesteps=200")
    outputs = []
    for _ in range(2):
        assert enjoy.main([str(run_dir), "--model", "final", "--episodes", "2"]) == 0
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1]
    assert outputs[0].startswith("PamdpBandit-v0, final_model.zip, 2 episodes:")


def test_a_directory_that_is_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert enjoy.main([str(tmp_path)]) == 1
    assert "is not a pamdp train run directory" in capsys.readouterr().err


@pytest.mark.slow
def test_recording_a_platform_run_writes_a_gif(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import imageio.v3 as iio

    run_dir = trained_run(tmp_path, "env=platform", "total_timesteps=200")
    gif = tmp_path / "platform.gif"
    assert enjoy.main([str(run_dir), "--episodes", "1", "--record", str(gif)]) == 0
    out = capsys.readouterr().out
    frames = iio.imread(gif)
    assert f"Recorded {len(frames)} frames to {gif}" in out
    assert len(frames) >= 2 and frames.shape[-1] in (3, 4)
    assert np.ptp(frames) > 0


def test_enjoy_replays_a_baseline_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A baseline's run (here H-PPO, an SB3 PPO inside) is restored from its checkpoint."""
    run_dir = trained_run(
        tmp_path, "algo=hppo", "env=bandit", "total_timesteps=200", "+algo.kwargs.n_steps=100",
        "+algo.kwargs.batch_size=50",
    )
    assert enjoy.main([str(run_dir), "--model", "final", "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("PamdpBandit-v0, final_model.zip, 2 episodes:")
    assert out.count("  episode ") == 2


def test_the_environment_is_wrapped_as_the_run_was() -> None:
    wrapper = "pamdp.wrappers.goal_features:scaled_goal_features"
    cfg = OmegaConf.create({"env": {"id": "Goal-v0", "kwargs": {}, "wrapper": wrapper}})
    env = enjoy.make_env(cfg, "rgb_array")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (17,) and np.all(np.abs(obs) <= 1)  # the scaled features, not the raw 14
    assert env.render().ndim == 3
    cfg.env.wrapper = None
    assert enjoy.make_env(cfg, None).reset(seed=0)[0].shape == (14,)


@pytest.mark.slow
def test_goal_starts_splits_the_held_out_episodes_by_where_they_start(tmp_path: Path) -> None:
    """benchmarks/goal_starts.py plays the same held-out episodes as held_out.py: its P(goal)
    is held_out.py's, and every band of y0 gets episodes."""
    import json
    import subprocess
    import sys

    run = trained_run(tmp_path, "env=goal", "total_timesteps=300")
    root = Path(__file__).resolve().parents[1] / "benchmarks"
    options = ["--episodes", "60", "--first-seed", "5"]
    starts = subprocess.run(
        [sys.executable, str(root / "goal_starts.py"), str(run), *options],
        capture_output=True, text=True, timeout=300, check=True,
    ).stdout.splitlines()
    subprocess.run(
        [sys.executable, str(root / "held_out.py"), str(run), *options,
         "--json", str(tmp_path / "held.json")],
        capture_output=True, text=True, timeout=300, check=True,
    )
    held = json.loads((tmp_path / "held.json").read_text())["runs"][0]["final_model_held_out"]
    cells = [cell.strip() for cell in starts[2].strip("|").split("|")]
    assert cells[0] == str(run)
    assert float(cells[1]) == pytest.approx(held["success_rate"], abs=5e-4)
    assert len(cells) == 8 and "—" not in cells  # six bands of y0, each with episodes


def _benchmark(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    monkeypatch.syspath_prepend(str(path.parent))  # as when run: it imports its siblings
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_goal_first_kick_forces_the_kick_it_names_and_prints_its_grid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """benchmarks/goal_first_kick.py: the parameters it forces execute a kick to exactly the
    x of its grid through the run's parameter prior, and it prints one row per x."""
    run = trained_run(tmp_path, "env=goal", "total_timesteps=300")  # the block: with a prior
    first_kick = _benchmark("goal_first_kick", monkeypatch)
    cfg, _, agent = enjoy.load_agent(run, "final")
    env = enjoy.make_env(cfg, None)
    assert first_kick.prior_layer(env) is not None
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for x in (0.5, 3.0, 6.0):
            forced = agent.layout.action(0, agent.layout.to_env(
                first_kick.agent_parameters(agent, env, obs, x)))
            assert first_kick.executed_kick(agent, env, forced) == pytest.approx(x, abs=1e-3)
    for continuation in ("greedy", "exploring"):
        first_kick.main([str(run), "--episodes", "4", "--continuation", continuation])
        out = capsys.readouterr().out
        assert "4 starts with 10 <= y0 < 15" in out and f"P(goal), then {continuation}" in out
        rows = [line for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
        assert [float(row.split("|")[1]) for row in rows] == list(first_kick.GRID)
        assert "| its own (x " in out
    first_kick.main([str(run), "--episodes", "3", "--band", "-15", "-10", "--grid", "2", "8"])
    out = capsys.readouterr().out
    assert "3 starts with -15 <= y0 < -10" in out
    counts = re.search(r"a shot at once (\d+) .*one kick (\d+) .*two kicks (\d+) "
                       r".*three or more (\d+) ", out)
    assert counts is not None and sum(map(int, counts.groups())) == 3
    rows = [line for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [float(row.split("|")[1]) for row in rows] == [2.0, 8.0]
    for band in (["5", "-5"], ["20", "30"]):
        with pytest.raises(SystemExit):
            first_kick.main([str(run), "--band", *band])
        assert "--band needs -15 <= LOW < HIGH <= 15" in capsys.readouterr().err


@pytest.mark.slow
def test_critic_opinion_plays_what_the_critic_values_most(
    bandit_run: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """benchmarks/critic_opinion.py: the critic's choice is the k its values rank first, the
    critic's parameters the candidate they rank first, and the rows repeat exactly."""
    opinion = _benchmark("critic_opinion", monkeypatch)
    agent, env = opinion.load_pair(bandit_run, "final")
    assert opinion.has_opinion(agent)
    obs, _ = env.reset(seed=0)
    trained = agent.predict(obs, deterministic=True)[0]
    n_actions = agent.layout.n_actions
    for preferred in range(n_actions):
        monkeypatch.setattr(opinion, "critic_values",
                            lambda model, seen, normalized, p=preferred: -np.abs(
                                np.arange(len(seen)) - p).astype(float))
        k, parameters = opinion.act(agent, obs, "critic's choice", 4)
        assert k == preferred
        # with it, the actor's greedy parameters for k
        seen = agent._observation_for("continuous", with_action(obs[None], np.array([k]),
                                                                n_actions))
        greedy = agent.models["continuous"].predict(seen, deterministic=True)[0]
        greedy = agent.layout.to_env(greedy)[0]
        assert np.allclose(np.concatenate(parameters), np.concatenate(
            agent.layout.action(k, greedy)[1]), atol=1e-5)
    # the first candidate is the actor's mean: ranked first, it is what predict plays
    monkeypatch.setattr(opinion, "critic_values",
                        lambda model, seen, normalized: -np.arange(len(seen), dtype=float))
    k, parameters = opinion.act(agent, obs, "critic's parameters", 4)
    assert k == trained[0]
    assert np.allclose(np.concatenate(parameters), np.concatenate(trained[1]), atol=1e-5)
    # ranked last, a draw of the policy: other parameters (it samples)
    monkeypatch.setattr(opinion, "critic_values",
                        lambda model, seen, normalized: np.arange(len(seen), dtype=float))
    k, parameters = opinion.act(agent, obs, "critic's parameters", 4)
    assert k == trained[0]
    assert not np.allclose(np.concatenate(parameters), np.concatenate(trained[1]))
    monkeypatch.undo()  # the module's own critic_values again

    for _ in range(2):
        opinion.main([str(bandit_run), "--episodes", "3", "--samples", "2"])
    first, second = (out.splitlines() for out in
                     capsys.readouterr().out.split("Success over ")[1:])
    assert first == second and first[-1].startswith(f"| {bandit_run} | ")
    assert len(first[-1].strip("|").split("|")) == 2 + len(opinion.WAYS)
    with pytest.raises(SystemExit):
        opinion.main([str(bandit_run), "--samples", "0"])
    assert "--samples must be at least 1, got 0" in capsys.readouterr().err
    for continuous, include_action in (("td3", True), ("sac", False)):  # no opinion to ask
        pair = HybridPolicy("PamdpBandit-v0", "dqn", continuous, include_action=include_action)
        assert not opinion.has_opinion(pair)
        pair.close()
