"""Observation and reward normalisation of HybridPolicy (``normalize=``): statistics per view,
updated only while that view's agent learns, used by partners and ``predict``, saved in the
checkpoint, and reachable from presets and ``pamdp train``."""

from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.running_mean_std import RunningMeanStd

import pamdp
from helpers import BANDIT, FAST, pamdp_cli
from pamdp.hybrid.normalization import Normalization
from pamdp.hybrid.views import with_action

#: Off-policy agents that never train in these tests (their statistics are what is tested).
NO_TRAINING = {"learning_starts": 100_000, "train_freq": 1, "buffer_size": 1_000}
#: Small PPO rollouts: their buffers hold the (normalised) rewards the agent learns from.
SMALL_PPO = {"n_steps": 8, "batch_size": 8, "n_epochs": 1}


class ConstantRewardPamdp(gym.Env):
    """Pays ``reward`` every step whatever the action; episodes of ``length`` steps whose state
    is ``(t, 10 + 3 t)`` at step ``t``, so every statistic can be computed by hand."""

    observation_space = spaces.Box(-100.0, 100.0, (2,), np.float32)
    parameters = spaces.Tuple((spaces.Box(-1.0, 1.0, (1,)), spaces.Box(0.0, 2.0, (1,))))
    action_space = spaces.Tuple((spaces.Discrete(2), parameters))

    def __init__(self, reward: float = 1.0, length: int = 4) -> None:
        self.reward, self.length, self.t = reward, length, 0

    def state(self, t: int) -> np.ndarray:
        return np.array([t, 10.0 + 3.0 * t], np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        super().reset(seed=seed)
        self.t = 0
        return self.state(0), {}

    def step(self, action: Any) -> tuple:
        self.t += 1
        return self.state(self.t), self.reward, self.t >= self.length, False, {}


def owners(turns: tuple[int, int], steps: int) -> list[str]:
    """Which agent takes each PAMDP step: turns alternate, the discrete agent's first."""
    cycle = sum(turns)
    return ["discrete" if t % cycle < turns[0] else "continuous" for t in range(steps)]


# --- statistics per view --------------------------------------------------------------------
def test_each_view_counts_only_its_own_steps_with_its_own_gamma():
    env = ConstantRewardPamdp(reward=1.0, length=4)
    turns, steps = (3, 5), 40
    gammas = {"discrete": 0.9, "continuous": 0.5}
    agent = pamdp.HybridPolicy(
        lambda: env,
        discrete=("dqn", {**NO_TRAINING, "gamma": gammas["discrete"]}),
        continuous=("sac", {**NO_TRAINING, "gamma": gammas["continuous"]}),
        turn_steps=turns,
        normalize=True,
        seed=0,
    )
    # Evaluations in between predict with the statistics and must not add to them.
    agent.learn(steps, eval_env=ConstantRewardPamdp(), eval_freq=16, n_eval_episodes=2)
    assert agent.num_timesteps == steps
    owner = owners(turns, steps)
    for role in ("discrete", "continuous"):
        obs_rms, ret_rms = RunningMeanStd(shape=(2,)), RunningMeanStd(shape=())
        running = np.zeros(1)
        for t, who in enumerate(owner):
            if who != role:
                continue
            if t == 0 or owner[t - 1] != role:
                running = np.zeros(1)  # a hand-over starts the view's returns afresh
            obs_rms.update(env.state((t + 1) % 4)[None])  # the step's next observation
            running = running * gammas[role] + 1.0
            ret_rms.update(running)
            if (t + 1) % 4 == 0:
                running = np.zeros(1)
        stats = agent.statistics[role]
        assert stats.obs.mean.shape == (2,), "the one-hot of k is not part of the statistics"
        assert stats.obs.count == pytest.approx(obs_rms.count)
        np.testing.assert_allclose(stats.obs.mean, obs_rms.mean, rtol=1e-12)
        np.testing.assert_allclose(stats.obs.var, obs_rms.var, rtol=1e-12)
        assert stats.ret.count == pytest.approx(ret_rms.count)
        assert stats.ret.var == pytest.approx(ret_rms.var, rel=1e-12)
        # SB3's scheme for off-policy agents: the replay buffer keeps raw observations.
        buffer = agent.models[role].replay_buffer
        stored = buffer.observations[: buffer.size(), 0, :2]
        mine = [env.state(t % 4) for t, who in enumerate(owner) if who == role]
        np.testing.assert_array_equal(stored, np.stack(mine))


def test_predict_and_the_partners_normalise_with_each_agents_statistics_only():
    agent = pamdp.HybridPolicy(
        BANDIT, FAST["dqn"], FAST["sac"], partner_exploration="none", normalize=True, seed=0
    )
    for role, mean, var in (("discrete", [0.5, -0.5, 0.2], [4.0, 0.25, 1e-4]),
                            ("continuous", [-1.0, 0.0, 0.5], [0.5, 2.0, 9.0])):
        agent.statistics[role].obs.mean = np.array(mean)
        agent.statistics[role].obs.var = np.array(var)
    counts = {role: agent.statistics[role].obs.count for role in ("discrete", "continuous")}
    seen: dict[str, list[np.ndarray]] = {"discrete": [], "continuous": []}
    for role, model in agent.models.items():
        original = model.predict

        def spy(obs, *args, _role=role, _original=original, **kwargs):
            seen[_role].append(np.array(obs))
            return _original(obs, *args, **kwargs)

        model.predict = spy
    obs = np.array([[0.1, 0.9, 2 / 3], [-0.7, 0.3, 0.0]], np.float32)

    def expected(role: str, states: np.ndarray) -> np.ndarray:
        stats = agent.statistics[role].obs
        return np.clip((states - stats.mean) / np.sqrt(stats.var + 1e-8), -10, 10)

    actions = agent.predict(obs)[0]
    ks = np.array([k for k, _ in actions])
    np.testing.assert_allclose(seen["discrete"][-1], expected("discrete", obs), rtol=1e-5)
    assert np.abs(seen["discrete"][-1][:, 2]).max() == 10.0, "clipped at clip_obs"
    continuous_obs = seen["continuous"][-1]
    np.testing.assert_allclose(continuous_obs[:, :3], expected("continuous", obs), rtol=1e-5)
    np.testing.assert_array_equal(continuous_obs[:, 3:], np.eye(3)[ks])  # one-hot left as is

    # Inside each view, the partner is the other agent with its own statistics.
    agent.views["continuous"].partner(obs)
    np.testing.assert_allclose(seen["discrete"][-1], expected("discrete", obs), rtol=1e-5)
    agent.views["discrete"].partner(with_action(obs, ks, 3))
    np.testing.assert_allclose(seen["continuous"][-1], continuous_obs, rtol=1e-6)
    agent.evaluate(BANDIT, n_episodes=2)
    assert {r: agent.statistics[r].obs.count for r in counts} == counts


def test_obs_only_leaves_rewards_alone_and_reward_only_leaves_observations_alone():
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], normalize="obs", seed=0)
    assert agent.normalize == Normalization(norm_reward=False)
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], normalize="reward", seed=0)
    agent.statistics["discrete"].obs.mean = np.ones(3)
    obs = np.zeros((1, 3), np.float32)
    assert agent._observation_for("discrete", obs) is obs
    assert pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], normalize=False).normalize is None


def learned_rewards(reward: float, **options: Any) -> dict[str, np.ndarray]:
    """The rewards each PPO agent learned from in its last rollout on a constant reward."""
    agent = pamdp.HybridPolicy(
        lambda: ConstantRewardPamdp(reward=reward, length=5),
        discrete=("ppo", {**SMALL_PPO, "gamma": 0.9}),
        continuous=("ppo", SMALL_PPO),
        turn_steps=(16, 24),
        seed=0,
        **options,
    )
    agent.learn(120)
    return {role: model.rollout_buffer.rewards.ravel().copy()
            for role, model in agent.models.items()}


def test_reward_normalisation_makes_the_scale_of_a_constant_reward_irrelevant():
    unit = learned_rewards(1.0, normalize="reward")
    large = learned_rewards(50.0, normalize="reward")
    scaled = learned_rewards(50.0, normalize="reward", reward_scale=0.02)
    raw = learned_rewards(50.0)
    for role in ("discrete", "continuous"):
        np.testing.assert_allclose(raw[role], 50.0)
        np.testing.assert_allclose(large[role], unit[role], rtol=1e-5)
        np.testing.assert_allclose(scaled[role], unit[role], rtol=1e-5)
        # Divided by the standard deviation of a discounted return of 1-a-step rewards: of
        # order 1, and neither 1 nor 50.
        assert 0.3 < unit[role].min() and unit[role].max() < 10.0
        assert not np.allclose(unit[role], 1.0)
    assert not np.allclose(unit["discrete"], unit["continuous"]), "per view, per gamma"


def test_the_same_seed_gives_the_same_statistics_and_actions():
    def run() -> pamdp.HybridPolicy:
        agent = pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["ppo"], normalize=True, seed=3)
        return agent.learn(256)

    a, b = run(), run()
    for role in ("discrete", "continuous"):
        assert a.statistics[role].to_meta() == b.statistics[role].to_meta()
    obs = np.random.default_rng(0).uniform(-1, 1, (8, 3)).astype(np.float32)
    assert same_actions(a.predict(obs)[0], b.predict(obs)[0])


# --- checkpoints ----------------------------------------------------------------------------
def same_actions(first: list, second: list) -> bool:
    return all(
        k == j and all(np.array_equal(p, q) for p, q in zip(ps, qs))
        for (k, ps), (j, qs) in zip(first, second)
    )


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[pamdp.HybridPolicy, Path]:
    agent = pamdp.HybridPolicy(
        BANDIT, FAST["ppo"], FAST["ppo"], normalize={"clip_obs": 2.0}, seed=0
    )
    agent.learn(256)
    path = tmp_path_factory.mktemp("normalized") / "agent.zip"
    agent.save(path)
    return agent, path


@pytest.mark.parametrize("env", [None, BANDIT], ids=["no-env", "env"])
def test_save_and_load_give_the_same_predictions(trained, env):
    agent, path = trained
    loaded = pamdp.HybridPolicy.load(path, env=env)
    assert loaded.normalize == Normalization(clip_obs=2.0)
    for role in ("discrete", "continuous"):
        assert loaded.statistics[role].to_meta() == agent.statistics[role].to_meta()
    obs = np.random.default_rng(1).uniform(-1, 1, (16, 3)).astype(np.float32)
    assert same_actions(loaded.predict(obs)[0], agent.predict(obs)[0])
    if env is not None:  # training on continues the statistics
        before = loaded.statistics["discrete"].obs.count
        loaded.learn(128)
        assert loaded.statistics["discrete"].obs.count > before


def rewrite(checkpoint: Path, target: Path, edit: Any) -> Path:
    """A copy of ``checkpoint`` whose ``hybrid.json`` went through ``edit``."""
    with zipfile.ZipFile(checkpoint) as src:
        members = {name: src.read(name) for name in src.namelist()}
    meta = json.loads(members["hybrid.json"])
    edit(meta)
    members["hybrid.json"] = json.dumps(meta).encode()
    with zipfile.ZipFile(target, "w") as dst:
        for name, data in members.items():
            dst.writestr(name, data)
    return target


def test_a_checkpoint_from_before_normalisation_still_loads(tmp_path):
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], seed=0)
    agent.save(tmp_path / "new.zip")
    old = rewrite(tmp_path / "new.zip", tmp_path / "old.zip", lambda m: m.pop("normalization"))
    obs = np.zeros((4, 3), np.float32)
    for env in (None, BANDIT):
        loaded = pamdp.HybridPolicy.load(old, env=env)
        assert loaded.normalize is None
        assert same_actions(loaded.predict(obs)[0], agent.predict(obs)[0])


def _set(key: str, value: Any, role: str = "continuous") -> Any:
    def edit(meta: dict) -> None:
        meta["normalization"][role][key] = value

    return edit


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (_set("obs_mean", [0.0, 1.0]), "normalization.continuous.obs_mean must have shape (3,)"),
        (_set("obs_var", [1.0, float("nan"), 1.0]), "normalization.continuous.obs_var must be "
                                                    "finite"),
        (_set("return_var", -1.0, "discrete"), "normalization.discrete.return_var is a variance"),
        (_set("obs_count", 0.0, "discrete"), "normalization.discrete.obs_count must be positive"),
        (_set("obs_mean", "abc"), "normalization.continuous.obs_mean must have shape (3,), got "
                                  "not numbers"),
        (lambda m: m["normalization"].pop("discrete"), "normalization.discrete must be a JSON "
                                                       "object"),
        (lambda m: m["normalization"]["continuous"].pop("return_count"),
         "normalization.continuous.return_count is missing"),
        (lambda m: m["normalization"]["settings"].update(clip_obs=-1),
         "normalization.settings: normalize.clip_obs must be a positive finite number"),
        (lambda m: m.update(normalization=[1]), "normalization must be null or an object"),
    ],
    ids=["shape", "nan", "negative-var", "zero-count", "not-numbers", "no-role", "missing-key",
         "settings", "list"],
)
@pytest.mark.parametrize("env", [None, BANDIT], ids=["no-env", "env"])
def test_damaged_statistics_are_refused_naming_the_file_and_key(trained, tmp_path, edit,
                                                                message, env):
    damaged = rewrite(trained[1], tmp_path / "damaged.zip", edit)
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        pamdp.HybridPolicy.load(damaged, env=env)
    assert f"{damaged} (hybrid.json)" in str(info.value)


# --- the option -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("both", "normalize must be true, false, 'obs', 'reward' or a mapping"),
        (1, "normalize must be true, false, 'obs', 'reward' or a mapping"),
        ({"gamma": 0.9}, "normalize.gamma is not an option"),
        ({"norm_obs": "yes"}, "normalize.norm_obs must be true or false, got 'yes'"),
        ({"clip_obs": 0}, "normalize.clip_obs must be a positive finite number, got 0"),
        ({"epsilon": float("nan")}, "normalize.epsilon must be a positive finite number"),
        ({"clip_reward": True}, "normalize.clip_reward must be a positive finite number"),
        ({"norm_obs_keys": ["a"]}, "normalize has no key 'norm_obs_keys'"),
    ],
)
def test_bad_normalize_values_are_refused_clearly(value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], normalize=value)


# --- presets and pamdp train ----------------------------------------------------------------
TINY = ["env=bandit", "discrete=dqn", "continuous=sac", "total_timesteps=200", "eval_freq=100",
        "n_eval_episodes=5", "torch_threads=1"]


def test_pamdp_train_takes_normalize_from_the_command_line_and_from_a_preset(tmp_path):
    run = tmp_path / "cli"
    result = pamdp_cli("train", *TINY, "normalize=true", f"hydra.run.dir={run}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for checkpoint in ("checkpoint.zip", "final_model.zip"):
        loaded = pamdp.HybridPolicy.load(run / checkpoint)
        assert loaded.normalize == Normalization()
        assert loaded.statistics["discrete"].obs.count > 1  # the runner resumes from these
    assert "normalize: true" in (run / "config.yaml").read_text()

    preset = tmp_path / "mine.yaml"
    preset.write_text("dqn-sac:\n  hybrid:\n    normalize: {norm_reward: false, clip_obs: 5}\n")
    run = tmp_path / "preset"
    result = pamdp_cli("train", *TINY, f"preset={preset}", f"hydra.run.dir={run}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    loaded = pamdp.HybridPolicy.load(run / "final_model.zip")
    assert loaded.normalize == Normalization(norm_reward=False, clip_obs=5.0)


def test_pamdp_train_refuses_a_bad_normalize_in_one_line(tmp_path):
    run = tmp_path / "run"
    result = pamdp_cli("train", *TINY, "normalize=sometimes", f"hydra.run.dir={run}",
                       cwd=tmp_path)
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert lines == [
        "pamdp train: error: normalize must be true, false, 'obs', 'reward' or a mapping of "
        "['norm_obs', 'norm_reward', 'clip_obs', 'clip_reward', 'epsilon'], got 'sometimes'."
    ], result.stderr


def test_a_run_started_before_the_normalize_key_existed_still_resumes():
    from pamdp.experiments.config import differences

    before = {"seed": 0, "reward_scale": None}
    assert differences(before, {**before, "normalize": None}) == []
    assert differences(before, {**before, "normalize": True}) == [
        "normalize: '<unset>' there, True here"
    ]
