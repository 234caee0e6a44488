"""The contract every pamdp agent keeps (:class:`pamdp.base.PamdpAgent`), checked on two hybrid
pairs and the baselines: save/load, damaged checkpoints, bad observations, non-finite
models, same seed same run, and the evaluation log."""

from __future__ import annotations

import re
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

import pamdp
from helpers import BANDIT, FAST, small_baseline
from pamdp.base import PamdpAgent
from pamdp.baselines import QPAMDP, load_baseline
from pamdp.evaluation import EVAL_COLUMNS


def _nan_hybrid(agent: pamdp.HybridPolicy) -> None:
    """The continuous agent returns NaN for action 0 (which has a parameter), the one the
    discrete agent now always picks."""
    agent.discrete_model.predict = lambda obs, **kw: (np.zeros(len(obs), np.int64), None)
    agent.continuous_model.predict = lambda obs, **kw: (np.full((len(obs), 2), np.nan), None)


def _nan_baseline(agent: Any) -> None:
    if isinstance(agent, QPAMDP):
        agent.weights[:] = np.nan
        return
    net = agent.actor if hasattr(agent, "actor") else agent.parameter_net
    with torch.no_grad():
        for p in net.parameters():
            p.fill_(float("nan"))


def _nan_sb3_policy(agent: Any) -> None:
    """A baseline built on an SB3 model (H-PPO): every weight of its policy NaN."""
    with torch.no_grad():
        for p in agent.model.policy.parameters():
            p.fill_(float("nan"))


@dataclass(frozen=True)
class AgentKind:
    """How to make one kind of agent for the contract tests.

    :param make: ``make(seed)`` -> a new agent on the bandit.
    :param break_model: makes the agent's model produce NaN.
    :param exact_budget: ``learn(n)`` trains exactly ``n`` PAMDP steps (on-policy rollouts and
        Q-PAMDP's whole episodes and eNAC updates may overshoot).
    :param nan_on_learn, nan_on_predict: what the error says when the model turns non-finite.
    :param checkpoint_kind: the kind of checkpoint messages name.
    """

    make: Callable[[int], PamdpAgent]
    break_model: Callable[[Any], None]
    exact_budget: bool = True
    checkpoint_kind: str = "baseline"
    nan_on_learn: str = "non-finite"
    nan_on_predict: str = "non-finite"


PAIRS = {"dqn-sac": (FAST["dqn"], FAST["sac"]), "ppo-td3": (FAST["ppo"], FAST["td3"])}
#: Budgets below are multiples of DQN's train_freq (4), so that the dqn-sac turns add up exactly.
KINDS = {
    "hybrid-dqn-sac": AgentKind(
        lambda seed: pamdp.HybridPolicy(BANDIT, *PAIRS["dqn-sac"], turn_steps=48, seed=seed),
        _nan_hybrid,
        nan_on_learn="continuous partner produced non-finite",
        nan_on_predict="the continuous agent produced non-finite parameters",
        checkpoint_kind="HybridPolicy",
    ),
    "hybrid-ppo-td3": AgentKind(
        lambda seed: pamdp.HybridPolicy(BANDIT, *PAIRS["ppo-td3"], turn_steps=64, seed=seed),
        _nan_hybrid,
        exact_budget=False,
        nan_on_learn="continuous partner produced non-finite",
        nan_on_predict="the continuous agent produced non-finite parameters",
        checkpoint_kind="HybridPolicy",
    ),
    **{
        algo: AgentKind(
            lambda seed, algo=algo: small_baseline(algo, seed), _nan_baseline, algo != "qpamdp"
        )
        for algo in ("pdqn", "mpdqn", "paddpg", "qpamdp", "hsac")
    },
    "hppo": AgentKind(lambda seed: small_baseline("hppo", seed), _nan_sb3_policy),
}


@pytest.fixture(params=list(KINDS))
def kind(request: pytest.FixtureRequest) -> AgentKind:
    return KINDS[request.param]


def observations(n: int = 16) -> np.ndarray:
    return np.random.default_rng(0).uniform(-1, 1, (n, 3)).astype(np.float32)


def assert_same_actions(actual: Any, expected: Any) -> None:
    assert len(actual) == len(expected)
    for (k1, p1), (k2, p2) in zip(actual, expected):
        assert k1 == k2
        for a, b in zip(p1, p2):
            np.testing.assert_array_equal(a, b)


# --- save and load -------------------------------------------------------------------------
def test_save_load_round_trip_gives_identical_predictions(kind: AgentKind, tmp_path: Path):
    agent = kind.make(0)
    agent.learn(total_timesteps=128)
    obs = observations()
    agent.save(tmp_path / "agent")  # the .zip suffix is added
    assert [p.name for p in tmp_path.iterdir()] == ["agent.zip"]
    for env in (None, BANDIT):
        loaded = type(agent).load(tmp_path / "agent.zip", env)
        assert type(loaded) is type(agent) and loaded.num_timesteps == agent.num_timesteps
        assert_same_actions(loaded.predict(obs)[0], agent.predict(obs)[0])
    single = agent.predict(obs[0])[0]
    assert isinstance(single[0], int) and len(single[1]) == 3
    assert gym.make(BANDIT).action_space.contains(single)
    loaded.learn(total_timesteps=20)  # the one loaded with an environment trains on
    if kind.exact_budget:
        assert loaded.num_timesteps == agent.num_timesteps + 20
    else:
        assert loaded.num_timesteps >= agent.num_timesteps + 20


def test_any_baseline_checkpoint_loads_through_load_baseline(tmp_path: Path):
    for algo in ("pdqn", "mpdqn", "paddpg", "qpamdp", "hppo", "hsac"):
        agent = small_baseline(algo)
        agent.save(tmp_path / algo)
        loaded = load_baseline(str(tmp_path / f"{algo}.zip"), BANDIT)
        assert type(loaded) is type(agent)
        assert_same_actions(loaded.predict(observations())[0], agent.predict(observations())[0])


def test_dotted_names_are_separate_checkpoints(kind: AgentKind, tmp_path: Path):
    """``save`` appends ``.zip`` rather than replacing a suffix, so versions do not collide."""
    first, second = kind.make(0), kind.make(1)
    second.learn(total_timesteps=128)
    first.save(tmp_path / "run_lr1e-3.seed0")
    second.save(tmp_path / "run_lr1e-3.seed1")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run_lr1e-3.seed0.zip", "run_lr1e-3.seed1.zip"]
    obs = observations()
    for name, agent in (("run_lr1e-3.seed0", first), ("run_lr1e-3.seed1", second)):
        for path in (tmp_path / name, tmp_path / f"{name}.zip"):
            loaded = type(agent).load(path)
            assert loaded.num_timesteps == agent.num_timesteps
            assert_same_actions(loaded.predict(obs)[0], agent.predict(obs)[0])


def test_damaged_and_foreign_checkpoints_are_refused_naming_the_file(
    kind: AgentKind, tmp_path: Path
):
    agent = kind.make(0)
    good = tmp_path / "good.zip"
    agent.save(good)
    saved = good.read_bytes()
    load = type(agent).load

    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(ValueError, match=r"garbage\.zip is corrupted or not a pamdp checkpoint"):
        load(garbage)

    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(ValueError, match=r"truncated\.zip is corrupted"):
        load(truncated)

    foreign = tmp_path / "foreign.zip"
    with zipfile.ZipFile(foreign, "w") as archive:
        archive.writestr("something.txt", "hello")
    foreign_kind = rf"foreign\.zip is not a pamdp {kind.checkpoint_kind} checkpoint \(missing"
    with pytest.raises(ValueError, match=foreign_kind):
        load(foreign)

    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(broken, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            dst.writestr(name, data if name.endswith(".json") else data[:100])
    with pytest.raises(ValueError, match=r"broken\.zip"):
        load(broken, BANDIT)

    with pytest.raises(ValueError, match=r"missing\.zip does not exist"):
        load(tmp_path / "missing.zip")
    with pytest.raises(ValueError, match="was trained on actions"):
        load(good, "Platform-v0")
    assert good.read_bytes() == saved, "a failed load must not touch the checkpoint"
    assert load(good).num_timesteps == 0


# --- bad input and non-finite models --------------------------------------------------------
@pytest.mark.parametrize(
    ("observation", "message"),
    [
        ([0.1, np.nan, 0.0], "non-finite value (nan at entry 1)"),
        ([[0.1, 0.2, 0.0], [0.0, np.inf, 0.0]], "non-finite value (inf at row 1, entry 1)"),
        (np.zeros((0, 3)), "the batch of observations is empty"),
        ([0.1, 0.2], "expected an observation of shape (3,) or a batch (n, 3), got shape (2,)"),
        ("abc", "not an array of numbers"),
    ],
    ids=["nan", "inf-in-batch", "empty", "shape", "text"],
)
@pytest.mark.parametrize("loaded", [False, True], ids=["new", "loaded"])
def test_predict_refuses_bad_observations_clearly(
    kind: AgentKind, observation: Any, message: str, loaded: bool, tmp_path: Path
):
    agent = kind.make(0)
    if loaded:
        agent.save(tmp_path / "agent")
        agent = type(agent).load(tmp_path / "agent")
    with pytest.raises(ValueError, match=re.escape(message)):
        agent.predict(observation)


def test_a_non_finite_model_stops_predict_and_learn_with_a_clear_error(kind: AgentKind):
    agent = kind.make(0)
    kind.break_model(agent)
    with pytest.raises(ValueError, match=kind.nan_on_predict):
        agent.predict([0.1, -0.2, 0.0])
    with pytest.raises(ValueError, match=kind.nan_on_learn):
        agent.learn(total_timesteps=100)


# --- determinism and the evaluation log ----------------------------------------------------
def test_same_seed_gives_the_same_run(kind: AgentKind):
    def run(seed: int) -> tuple[list, list]:
        agent = kind.make(seed)
        agent.learn(total_timesteps=250, eval_env=BANDIT, eval_freq=100, n_eval_episodes=5)
        curve = [(t, e.returns.tolist()) for t, e in agent.eval_history]
        actions = [(k, np.concatenate(p).tolist()) for k, p in agent.predict(observations(5))[0]]
        return curve, actions

    first = run(7)
    assert run(7) == first
    assert run(8)[0] != first[0]


def test_evaluations_write_eval_csv_and_the_best_model_and_a_callback_stops(
    kind: AgentKind, tmp_path: Path
):
    agent = kind.make(0)
    agent.learn(
        total_timesteps=90, eval_env=BANDIT, eval_freq=30, n_eval_episodes=3,
        eval_log_path=str(tmp_path),
    )
    lines = (tmp_path / "eval.csv").read_text().splitlines()
    assert lines[0].split(",") == list(EVAL_COLUMNS)
    logged = [int(line.split(",")[0]) for line in lines[1:]]
    assert logged == [t for t, _ in agent.eval_history]
    if kind.exact_budget:
        assert logged == [0, 30, 60, 90]
    best = max(float(line.split(",")[1]) for line in lines[1:])
    assert best == max(e.mean_return for _, e in agent.eval_history)
    assert type(type(agent).load(tmp_path / "best_model.zip")) is type(agent)

    calls: list[int] = []
    start = agent.num_timesteps
    agent.learn(
        total_timesteps=1000, eval_env=BANDIT, eval_freq=30,
        callback=lambda a, t, e: calls.append(t) or len(calls) < 2,
    )
    assert len(calls) == 2 and calls[0] == start
    assert agent.num_timesteps < start + 1000
    if kind.exact_budget:
        assert agent.num_timesteps == start + 30
