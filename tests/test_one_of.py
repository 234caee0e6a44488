"""Gymnasium ``OneOf`` action spaces: the adapter, the explanations, and every entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env

import pamdp
from one_of_envs import ONE_OF_IDS, OneOfVersion
from pamdp.base import make_env
from pamdp.baselines import make_baseline
from pamdp.wrappers.adapters import one_of_action

TESTS = Path(__file__).resolve().parent
BOX = spaces.Box(0.0, 1.0, (1,), np.float32)


def one_of_id(env_id: str) -> str:
    """The id under which ``gym.make`` finds the OneOf version (importing its module)."""
    return f"one_of_envs:{ONE_OF_IDS[env_id]}"


def transitions(env: gym.Env, actions: list[Any], seeds: list[int]) -> list[tuple]:
    """Every reset and step of playing ``actions`` in episodes started with ``seeds``."""
    out, actions = [], iter(actions)
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        out.append((obs.tobytes(), info))
        while True:
            obs, reward, terminated, truncated, info = env.step(next(actions))
            out.append((obs.tobytes(), reward, terminated, truncated, info))
            if terminated or truncated:
                break
    return out


@pytest.mark.parametrize("env_id", list(ONE_OF_IDS))
def test_the_adapted_one_of_env_has_the_originals_space_and_transitions(env_id: str) -> None:
    original = gym.make(env_id)
    raw = gym.make(one_of_id(env_id))
    assert isinstance(raw.action_space, spaces.OneOf)
    adapted = pamdp.OneOfParameters(raw)
    assert adapted.action_space == original.action_space
    space = original.action_space
    space.seed(0)
    actions = [space.sample() for _ in range(3_000)]
    seeds = [1, 2, 3, 4]
    assert transitions(adapted, actions, seeds) == transitions(original, actions, seeds)


def test_the_adapter_passes_k_and_the_chosen_parameters_only() -> None:
    raw = OneOfVersion(pamdp.envs.moving.MovingEnv())
    adapted = pamdp.OneOfParameters(raw)
    nested = (1, (np.array([0.3], np.float32), np.array([-0.5], np.float32), np.zeros(0)))
    k, value = adapted.action(nested)
    assert (k, value.tolist(), value.dtype) == (1, [-0.5], np.float32)
    assert raw.action_space.contains((np.int64(k), value))


def test_a_discrete_1_subspace_is_an_action_without_parameters() -> None:
    space = spaces.OneOf((BOX, spaces.Discrete(1, start=4)))
    layout = pamdp.check_pamdp_action_space(pamdp.OneOfParameters.pamdp_space(space))
    assert layout.sizes == (1, 0)
    assert one_of_action(space, (1, (np.zeros(1), np.zeros(0)))) == (1, 4)


@pytest.mark.parametrize(
    ("action", "error", "match"),
    [
        ((True, (np.zeros(1), np.zeros(2))), TypeError, "k must be an int.*bool"),
        ((2, (np.zeros(1), np.zeros(2))), ValueError, "k must be in"),
        ((1, (np.zeros(1), np.zeros(3))), ValueError, r"action 1 must fit Box.*got shape \(3,\)"),
    ],
)
def test_one_of_action_refuses_bad_actions(action: Any, error: type, match: str) -> None:
    space = spaces.OneOf((BOX, spaces.Box(-1.0, 1.0, (2,), np.float32)))
    with pytest.raises(error, match=match):
        one_of_action(space, action)


def test_check_pamdp_action_space_explains_one_of_spaces() -> None:
    with pytest.raises(TypeError, match=r"OneOf\(.*Gymnasium's way.*pamdp\.OneOfParameters"):
        pamdp.check_pamdp_action_space(spaces.OneOf((BOX, BOX)))
    bad = spaces.OneOf((BOX, spaces.Dict({"a": BOX})))
    with pytest.raises(TypeError, match=r"subspace 1 of OneOf\(.*\) is Dict\("):
        pamdp.check_pamdp_action_space(bad)
    with pytest.raises(TypeError, match=r"subspace 0 of .* is Discrete\(3\)"):
        pamdp.check_pamdp_action_space(spaces.OneOf((spaces.Discrete(3), BOX)))
    unbounded = pamdp.OneOfParameters.pamdp_space(spaces.OneOf((spaces.Box(0, np.inf, (1,)),)))
    with pytest.raises(TypeError, match="unbounded limits"):
        pamdp.check_pamdp_action_space(unbounded)


def test_one_of_parameters_refuses_other_spaces() -> None:
    with pytest.raises(TypeError, match=r"OneOfParameters expects a gymnasium\.spaces\.OneOf"):
        pamdp.OneOfParameters(gym.make("Platform-v0"))
    with pytest.raises(TypeError, match=r"subspace 0 of OneOf\(MultiBinary"):
        pamdp.OneOfParameters(_with_action_space(spaces.OneOf((spaces.MultiBinary(2),))))


def _with_action_space(space: spaces.Space) -> gym.Env:
    env = gym.make("PamdpBandit-v0")
    env.action_space = space
    return env


def test_as_pamdp_env_wraps_one_of_envs_only() -> None:
    nested = gym.make("Platform-v0")
    assert pamdp.as_pamdp_env(nested) is nested
    wrapped = pamdp.as_pamdp_env(gym.make(one_of_id("Platform-v0")))
    assert isinstance(wrapped, pamdp.OneOfParameters)
    assert isinstance(make_env(one_of_id("Moving-v0")), pamdp.OneOfParameters)
    assert isinstance(make_env(lambda: gym.make(one_of_id("Moving-v0"))), pamdp.OneOfParameters)


def test_pamdp_to_mdp_accepts_a_one_of_env() -> None:
    pairs = []
    for env in (gym.make("Moving-v0"), gym.make(one_of_id("Moving-v0"))):
        decomposed = pamdp.PamdpToMdp(env, gamma=0.99)
        obs, _ = decomposed.reset(seed=5)
        steps = [obs.tobytes()]
        for k, theta in [(0, [0.8]), (1, [0.3]), (2, np.zeros(0)), (0, [0.2])]:
            obs, reward, *_ = decomposed.step(k)
            steps.append((obs.tobytes(), reward))
            obs, reward, *_ = decomposed.step(np.asarray(theta, np.float32))
            steps.append((obs.tobytes(), reward))
        pairs.append(steps)
    assert pairs[0] == pairs[1]


def test_make_views_accepts_a_vec_env_of_one_of_envs() -> None:
    runs = []
    for env_id in ("Platform-v0", one_of_id("Platform-v0")):
        venv = make_vec_env(env_id, 2, seed=3)
        assert isinstance(venv.action_space, spaces.OneOf) is env_id.startswith("one_of")
        discrete_view, _ = pamdp.make_views(venv)
        discrete_view.partner = lambda obs: np.full((len(obs), 3), 0.2)
        frames = [discrete_view.reset().tobytes()]
        for ks in ([0, 1], [2, 0], [1, 1], [0, 2]) * 5:
            obs, rewards, dones, _ = discrete_view.step(np.array(ks))
            frames.append((obs.tobytes(), rewards.tolist(), dones.tolist()))
        runs.append(frames)
    assert runs[0] == runs[1]


FAST = {"learning_starts": 50, "buffer_size": 5_000}


@pytest.mark.slow
@pytest.mark.parametrize("how", ["id", "instance", "factory"])
def test_hybrid_policy_trains_on_a_one_of_env(how: str) -> None:
    env_id = one_of_id("PamdpBandit-v0")
    env = {"id": env_id, "instance": gym.make(env_id), "factory": lambda: gym.make(env_id)}[how]
    agent = pamdp.HybridPolicy(env, ("dqn", FAST), ("sac", FAST), turn_steps=30, seed=0)
    assert agent.action_space == gym.make("PamdpBandit-v0").action_space
    agent.learn(120)
    evaluation = agent.evaluate_episodes(env_id, n_episodes=3, seed=0)
    assert evaluation.returns.shape == (3,) and np.isfinite(evaluation.returns).all()


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["pdqn", "mpdqn", "paddpg", "qpamdp", "hsac"])
def test_the_baselines_train_on_a_one_of_env(algo: str) -> None:
    env_id = one_of_id("PamdpBandit-v0")
    agent = make_baseline(algo, env_id, seed=0)
    assert agent.layout == pamdp.check_pamdp_action_space(gym.make("PamdpBandit-v0").action_space)
    agent.learn(total_timesteps=30)
    k, parameters = agent.predict(gym.make("PamdpBandit-v0").reset(seed=0)[0])[0]
    assert gym.make("PamdpBandit-v0").action_space.contains((k, parameters))
    assert np.isfinite(agent.evaluate_episodes(env_id, n_episodes=2, seed=0).returns).all()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "how"), [("hybrid", "env.id"), ("mpdqn", "env.id"), ("hybrid", "env.wrapper")]
)
def test_pamdp_train_runs_a_one_of_env(algo: str, how: str, tmp_path: Path) -> None:
    """The runner's environment has a OneOf action space: named ``module:EnvId`` (the module,
    imported first, registers it) or made by a wrapper around a registered environment."""
    run_dir = tmp_path / "run"
    env_args = {
        "env.id": ["env=bandit", "env.id=one_of_envs:OneOfBandit-v0"],
        "env.wrapper": ["env=bandit", "env.wrapper=one_of_envs:OneOfVersion"],
    }[how]
    args = [f"algo={algo}", *env_args, "preset=none", "total_timesteps=300", "eval_freq=150",
            "n_eval_episodes=3", "torch_threads=1", f"hydra.run.dir={run_dir}"]  # fmt: skip
    if algo == "hybrid":
        args += ["discrete=dqn", "continuous=sac"]
    path = os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])
    result = subprocess.run(
        [sys.executable, "-m", "pamdp.cli", "train", *args],
        cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False,
        env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["total_timesteps"] >= 300
    expected = "one_of_envs:OneOfBandit-v0" if how == "env.id" else "PamdpBandit-v0"
    assert summary["env"] == expected
