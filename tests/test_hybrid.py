"""HybridPolicy: learning, hand-over, whole-run schedules, persistence and bad input."""

from __future__ import annotations

import json
import re
import zipfile
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import DQN, SAC
from stable_baselines3.common.buffers import NStepReplayBuffer

import pamdp
from helpers import BANDIT, FAST, pamdp_cli
from pamdp.envs.bandit import ContextualBanditEnv
from pamdp.hybrid.targets import TargetObservationReplayBuffer

OPTIMUM = ContextualBanditEnv.optimal_return
PAPER_PAIRS = [(d, c) for d in ("dqn", "ppo", "a2c") for c in ("sac", "td3", "ddpg", "ppo", "a2c")]


def best_and_final(agent: pamdp.HybridPolicy) -> tuple[float, float]:
    returns = [evaluation.mean_return for _, evaluation in agent.eval_history]
    return max(returns), returns[-1]


# --- learning ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_dqn_sac_learns_the_contextual_bandit():
    agent = pamdp.HybridPolicy(
        BANDIT,
        discrete=("dqn", {"learning_starts": 100, "target_update_interval": 100,
                          "exploration_fraction": 0.3, "train_freq": 1}),
        continuous=("sac", {"learning_starts": 100, "ent_coef": "auto_0.05"}),
        turn_steps=250,
        seed=0,
    )
    agent.learn(3_000, eval_env=BANDIT, eval_freq=1_000, n_eval_episodes=200)
    best, final = best_and_final(agent)
    assert best >= 0.9 * OPTIMUM, agent.eval_history
    assert final >= 0.85 * OPTIMUM


@pytest.mark.slow
def test_ppo_ppo_learns_the_contextual_bandit():
    agent = pamdp.HybridPolicy(
        BANDIT,
        discrete=("ppo", {"n_steps": 128, "batch_size": 64}),
        continuous=("ppo", {"n_steps": 128, "batch_size": 64,
                            "policy_kwargs": {"log_std_init": -1.0}}),
        turn_steps=2048,
        seed=0,
    )
    agent.learn(12_000, eval_env=BANDIT, eval_freq=2_000, n_eval_episodes=200)
    best, final = best_and_final(agent)
    assert best >= 0.9 * OPTIMUM, agent.eval_history
    assert final >= 0.85 * OPTIMUM


# --- every pair of the paper runs, saves and loads ---------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["Platform-v0", "Goal-v0"])
@pytest.mark.parametrize(("discrete", "continuous"), PAPER_PAIRS)
def test_every_paper_pair_trains_saves_and_loads(env_id, discrete, continuous, tmp_path):
    agent = pamdp.HybridPolicy(env_id, FAST[discrete], FAST[continuous], turn_steps=64, seed=1)
    agent.learn(200)
    assert 200 <= agent.num_timesteps < 200 + 64
    obs = np.stack([gym.make(env_id).reset(seed=s)[0] for s in range(5)])
    before = agent.predict(obs)[0]
    agent.save(tmp_path / "agent.zip")
    loaded = pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=env_id)
    assert_same_actions(loaded.predict(obs)[0], before)
    env = gym.make(env_id)
    for k, params in before:
        assert env.action_space.contains((k, params))
    loaded.learn(100)  # and it can go on training


@pytest.mark.slow
@pytest.mark.parametrize(("discrete", "continuous"), [("qrdqn", "tqc"), ("dqn", "crossq")])
def test_sb3_contrib_algorithms_by_name(discrete, continuous):
    pytest.importorskip("sb3_contrib")
    agent = pamdp.HybridPolicy(BANDIT, FAST[discrete], FAST[continuous], turn_steps=30, seed=0)
    agent.learn(120)
    assert agent.num_timesteps == 120


def assert_same_actions(actual, expected):
    assert len(actual) == len(expected)
    for (k1, p1), (k2, p2) in zip(actual, expected):
        assert k1 == k2
        for a, b in zip(p1, p2):
            np.testing.assert_array_equal(a, b)


# --- hand-over: each model stores exactly the environment's transitions -------------------------
class StepLog(gym.Wrapper):
    """Records every PAMDP transition and reset of the environment it wraps."""

    steps: ClassVar[list] = []
    resets: ClassVar[int] = 0

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        StepLog.resets += 1
        self._obs = obs
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        StepLog.steps.append((self._obs, action, reward, obs, terminated or truncated))
        self._obs = obs
        return obs, reward, terminated, truncated, info


@pytest.mark.slow
def test_hand_over_stores_exactly_the_environment_sequence():
    StepLog.steps, StepLog.resets = [], 0
    turns = (7, 5)  # DQN's turn becomes 8 (train_freq 4); neither is a multiple of 3 steps
    agent = pamdp.HybridPolicy(
        lambda: StepLog(gym.make(BANDIT)),
        discrete=("dqn", {"learning_starts": 1_000}),
        continuous=("sac", {"learning_starts": 1_000}),
        turn_steps=turns,
        partner_exploration="both",
        seed=0,
    )
    agent.learn(60)
    assert len(StepLog.steps) == 60
    episodes = sum(done for *_, done in StepLog.steps)
    assert StepLog.resets == 1 + episodes, "a hand-over must never reset the environment"

    d_turn, c_turn = agent.turn_steps["discrete"], agent.turn_steps["continuous"]
    assert (d_turn, c_turn) == (8, 5)
    owner = [("discrete", "continuous")[(t % (d_turn + c_turn)) >= d_turn] for t in range(60)]
    layout = agent.layout
    for role, model in agent.models.items():
        mine = [s for s, who in zip(StepLog.steps, owner) if who == role]
        buffer = model.replay_buffer
        assert buffer.size() == len(mine)
        for i, (obs, (k, params), reward, next_obs, done) in enumerate(mine):
            stored_obs = buffer.observations[i, 0]
            np.testing.assert_array_equal(stored_obs[:3], obs)
            np.testing.assert_array_equal(buffer.next_observations[i, 0][:3], next_obs)
            assert buffer.rewards[i, 0] == pytest.approx(reward, rel=1e-6)
            assert bool(buffer.dones[i, 0]) == done
            if role == "discrete":
                assert buffer.actions[i, 0, 0] == k
            else:
                np.testing.assert_array_equal(stored_obs[3:], np.eye(3)[k])
                sent = layout.to_normalized(layout.join(params))[layout.slices[k]]
                np.testing.assert_allclose(buffer.actions[i, 0][layout.slices[k]], sent,
                                           atol=1e-5)


@pytest.mark.parametrize("normalize", [False, True])
def test_shared_experience_gives_each_replay_buffer_every_step_in_order(normalize):
    StepLog.steps, StepLog.resets = [], 0
    agent = pamdp.HybridPolicy(
        lambda: StepLog(gym.make(BANDIT)),
        discrete=("dqn", {"learning_starts": 1_000}),
        continuous=("sac", {"learning_starts": 1_000}),
        turn_steps=(7, 5),
        share_experience=True,
        normalize=normalize,
        seed=0,
    )
    agent.learn(60)
    assert len(StepLog.steps) == 60
    layout = agent.layout
    for role, model in agent.models.items():
        buffer = model.replay_buffer
        assert buffer.size() == 60, f"the {role} agent must store its partner's steps too"
        for i, (obs, (k, params), reward, next_obs, done) in enumerate(StepLog.steps):
            # unnormalised, as SB3 stores its own steps under VecNormalize
            np.testing.assert_allclose(buffer.observations[i, 0][:3], obs, rtol=1e-6)
            if not (normalize and done):  # SB3 round-trips a terminal one through the clip
                np.testing.assert_allclose(buffer.next_observations[i, 0][:3], next_obs,
                                           rtol=1e-6)
            assert buffer.rewards[i, 0] == pytest.approx(reward, rel=1e-6)
            assert bool(buffer.dones[i, 0]) == done
            if role == "discrete":
                assert buffer.actions[i, 0, 0] == k
            else:
                np.testing.assert_array_equal(buffer.observations[i, 0][3:], np.eye(3)[k])
                assert buffer.next_observations[i, 0][3:].sum() == 1  # the partner's next k
                sent = layout.to_normalized(layout.join(params))[layout.slices[k]]
                np.testing.assert_allclose(buffer.actions[i, 0][layout.slices[k]], sent,
                                           atol=1e-5)


def test_shared_experience_is_saved_and_needs_a_replay_buffer(tmp_path):
    agent = pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["td3"], share_experience=True, seed=0)
    agent.learn(64)
    assert agent.models["continuous"].replay_buffer.size() == 64  # PPO's steps too
    agent.save(tmp_path / "agent")
    loaded = pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=BANDIT)
    assert loaded.share_experience and loaded._share in loaded.live.listeners
    with pytest.raises(ValueError, match=r"share_experience=True needs an off-policy agent.*PPO"):
        pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["ppo"], share_experience=True)
    with pytest.raises(TypeError, match="share_experience must be True or False"):
        pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["td3"], share_experience="yes")
    plain = pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["td3"], seed=0)
    plain.learn(64)
    assert plain.models["continuous"].replay_buffer.size() < 64 and not plain.live.listeners


@pytest.mark.parametrize(("normalize", "share_experience"),
                         [(False, False), (False, True), (True, True)])
def test_greedy_targets_store_the_discrete_partners_greedy_k_as_the_next_one(
    normalize, share_experience
):
    StepLog.steps, StepLog.resets = [], 0
    agent = pamdp.HybridPolicy(
        lambda: StepLog(gym.make(BANDIT)),
        discrete=("dqn", {"learning_starts": 1_000}),  # untrained: a fixed greedy choice
        continuous=("sac", {"learning_starts": 1_000}),
        turn_steps=(7, 5),
        partner_epsilon=1.0,  # the continuous agent's turns act on uniformly random ks
        greedy_targets=True,
        share_experience=share_experience,
        normalize=normalize,
        seed=0,
    )
    agent.learn(60)
    buffer, dqn = agent.continuous_model.replay_buffer, agent.discrete_model
    n = buffer.size()
    assert n == 60 if share_experience else 0 < n < 60

    def greedy(states):
        return dqn.predict(agent._observation_for("discrete", states), deterministic=True)[0]

    states, next_states = buffer.observations[:n, 0, :3], buffer.next_observations[:n, 0, :3]
    if normalize:  # the buffer keeps unnormalised states, its targets' too, as SB3 does
        for i, (_, _, _, next_obs, done) in enumerate(StepLog.steps):
            if not done:  # SB3 round-trips a terminal one through the clip
                np.testing.assert_allclose(next_states[i], next_obs, rtol=1e-6)
        return  # (the greedy k was chosen under the statistics of its time)
    next_ks = buffer.next_observations[:n, 0, 3:].argmax(axis=1)
    np.testing.assert_array_equal(next_ks, greedy(next_states))
    acted = buffer.observations[:n, 0, 3:].argmax(axis=1)
    assert (acted != greedy(states)).any(), "the agent still acts on the explored ks"


def test_greedy_targets_are_saved_and_refuse_what_cannot_have_them(tmp_path):
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["td3"], greedy_targets=True, seed=0)
    agent.learn(64)
    agent.save(tmp_path / "agent")
    loaded = pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=BANDIT)
    assert loaded.greedy_targets and loaded.views["continuous"].target_partner is not None
    loaded.learn(64)  # stores its targets through the same buffer class after loading
    assert type(loaded.continuous_model.replay_buffer) is TargetObservationReplayBuffer
    plain = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["td3"], seed=0)
    assert not plain.greedy_targets and plain.views["continuous"].target_partner is None
    with pytest.raises(ValueError, match=r"needs an off-policy continuous agent.*PPO"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["ppo"], greedy_targets=True)
    with pytest.raises(ValueError, match="greedy_targets=True needs include_action=True"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], greedy_targets=True,
                           include_action=False)
    with pytest.raises(ValueError, match="was given replay_buffer_class=NStepReplayBuffer"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"],
                           ("sac", {"replay_buffer_class": NStepReplayBuffer}),
                           greedy_targets=True)
    with pytest.raises(TypeError, match="greedy_targets must be True or False"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], greedy_targets="yes")


@pytest.mark.slow
def test_pamdp_train_takes_share_experience_and_greedy_targets_and_refuses_a_bad_value(
    tmp_path,
):
    tiny = ["env=bandit", "discrete=dqn", "continuous=sac", "total_timesteps=200",
            "eval_freq=100", "n_eval_episodes=5", "torch_threads=1"]
    run = tmp_path / "run"
    result = pamdp_cli("train", *tiny, "share_experience=true", "greedy_targets=true",
                       f"hydra.run.dir={run}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    trained = pamdp.HybridPolicy.load(run / "final_model.zip")
    assert trained.share_experience and trained.greedy_targets
    config = (run / "config.yaml").read_text()
    assert "share_experience: true" in config and "greedy_targets: true" in config
    result = pamdp_cli("train", *tiny, "share_experience=sometimes",
                       f"hydra.run.dir={tmp_path / 'bad'}", cwd=tmp_path)
    assert result.returncode != 0, result.stderr
    assert "'sometimes' is not a valid bool" in result.stderr
    assert "share_experience" in result.stderr


# --- schedules progress over the whole run ------------------------------------------------------
@pytest.mark.slow
def test_exploration_and_learning_rate_schedules_run_over_the_whole_learn_call():
    seen = []
    agent = pamdp.HybridPolicy(
        BANDIT,
        discrete=("dqn", {"exploration_fraction": 1.0, "exploration_initial_eps": 1.0,
                          "exploration_final_eps": 0.0, "learning_starts": 10}),
        continuous=("ppo", {"n_steps": 50, "batch_size": 50, "n_epochs": 1,
                            "learning_rate": lambda progress: 1e-3 * progress}),
        turn_steps=(100, 100),
        seed=0,
    )

    def record(policy, timesteps, evaluation):
        dqn, ppo = policy.discrete_model, policy.continuous_model
        lr = ppo.policy.optimizer.param_groups[0]["lr"]
        seen.append((dqn.num_timesteps, dqn.exploration_rate, ppo.num_timesteps, lr))

    agent.learn(2_000, eval_env=BANDIT, eval_freq=200, n_eval_episodes=1, callback=record)
    share = 1_000  # each agent's share of the budget
    assert len(seen) >= 8
    for dqn_steps, epsilon, ppo_steps, lr in seen[1:]:
        assert epsilon == pytest.approx(1.0 - dqn_steps / share, abs=2e-3)
        if ppo_steps:  # the optimiser's rate was set from the progress at the last update
            assert 1e-3 * (1 - ppo_steps / share) <= lr + 1e-12
            assert lr <= 1e-3 * (1 - (ppo_steps - 50) / share) + 1e-12
    assert agent.discrete_model.exploration_rate == pytest.approx(0.0, abs=2e-3)


@pytest.mark.slow
def test_budgets_are_pamdp_steps_of_both_agents_together():
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], turn_steps=(32, 8), seed=0)
    agent.learn(200)
    assert agent.num_timesteps == 200
    assert agent.discrete_model.num_timesteps == 160
    assert agent.continuous_model.num_timesteps == 40

    on_policy = pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["ppo"], turn_steps=100, seed=0)
    assert on_policy.turn_steps == {"discrete": 128, "continuous": 128}  # whole rollouts
    on_policy.learn(300)
    assert 300 <= on_policy.num_timesteps < 300 + 64


# --- acting, evaluation, logs and persistence ---------------------------------------------------
@pytest.mark.slow
def test_predict_single_and_batch_and_evaluate():
    agent = pamdp.HybridPolicy("Platform-v0", FAST["dqn"], FAST["sac"], seed=0)
    env = gym.make("Platform-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    assert state is None and env.action_space.contains(action)
    batch, _ = agent.predict(np.stack([obs, obs]))
    assert len(batch) == 2 and batch[0][0] == action[0]
    mean, std = agent.evaluate(env, n_episodes=3)
    result = agent.evaluate_episodes(env, n_episodes=3)
    assert result.returns.shape == (3,) and np.isfinite(mean) and std >= 0
    assert 0.0 <= result.success_rate <= 1.0  # Platform reports is_success


@pytest.mark.slow
def test_tensorboard_and_monitor_files(tmp_path):
    """Besides the evaluation log (tests/test_agent_contract.py): one TensorBoard run per agent,
    and the training episodes in the Monitor CSV, each once."""
    agent = pamdp.HybridPolicy(
        BANDIT, FAST["dqn"], FAST["sac"], turn_steps=50, seed=0,
        tensorboard_log=str(tmp_path / "tb"), monitor_dir=str(tmp_path / "monitor"),
    )
    agent.learn(300, eval_env=BANDIT, eval_freq=100, n_eval_episodes=4,
                eval_log_path=str(tmp_path), progress_bar=True)
    assert [t for t, _ in agent.eval_history] == [0, 100, 200, 300]
    reloaded = pamdp.HybridPolicy.load(tmp_path / "best_model.zip", env=BANDIT)
    assert isinstance(reloaded.discrete_model, DQN)
    runs = sorted(p.name for p in (tmp_path / "tb").iterdir())
    assert runs == ["continuous_SAC_1", "discrete_DQN_1"]
    assert all(any(p.glob("events.out.tfevents*")) for p in (tmp_path / "tb").iterdir())
    monitor = (tmp_path / "monitor" / "0.monitor.csv").read_text().splitlines()
    assert len(monitor) - 2 == 100  # 300 PAMDP steps = 100 episodes of 3 steps, logged once


# --- bad input -----------------------------------------------------------------------------------
def test_a_non_pamdp_environment_is_refused():
    with pytest.raises(TypeError, match="PAMDP action space"):
        pamdp.HybridPolicy("CartPole-v1")


@pytest.mark.parametrize(
    ("discrete", "continuous", "error", "message"),
    [
        ("sac", "sac", TypeError, "SAC cannot be the discrete agent"),
        ("dqn", "dqn", TypeError, "DQN cannot be the continuous agent"),
        ("dqn", "nope", ValueError, "Unknown algorithm 'nope'"),
        (("dqn", {"not_a_kwarg": 1}), "sac", TypeError, "Invalid arguments for the discrete"),
        (("ppo", {"n_steps": -5}), "sac", ValueError, "Invalid arguments for the discrete agent"),
        ("dqn", ("sac", {"learning_rate": "abc"}), ValueError,
         "Invalid arguments for the continuous agent SAC: The learning rate"),
        (("dqn", "kwargs"), "sac", TypeError, "must be \\(class or name, kwargs dict\\)"),
        (42, "sac", TypeError, "must be a Stable-Baselines3 algorithm class"),
    ],
)
def test_bad_algorithms_are_refused_clearly(discrete, continuous, error, message):
    with pytest.raises(error, match=message):
        pamdp.HybridPolicy(BANDIT, discrete, continuous)


def test_an_unregistered_algorithm_that_cannot_act_in_the_view_is_refused():
    class MySAC(SAC):
        pass

    with pytest.raises(TypeError, match="cannot be the discrete agent"):
        pamdp.HybridPolicy(BANDIT, discrete=MySAC)


@pytest.mark.parametrize("budget", [1.5, 0, -3, True, "100", float("nan"), None])
def test_learn_refuses_a_budget_that_is_not_a_positive_integer(budget):
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], seed=0)
    with pytest.raises(ValueError, match="total_timesteps must be a positive integer"):
        agent.learn(budget)
    assert agent.num_timesteps == 0


@pytest.mark.parametrize(
    ("turn_steps", "turns"),
    [(np.int64(100), (100, 100)), ((np.int64(20), 40), (20, 40)), ([32, 60.0], (32, 60))],
)
def test_turn_steps_take_any_whole_numbers(turn_steps, turns):
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], turn_steps=turn_steps)
    assert tuple(agent.turn_steps.values()) == turns


@pytest.mark.parametrize("turn_steps", [1.5, "ab", True, (True, 10), (10,), (1, 2, 3), 0, {}])
def test_bad_turn_steps_are_refused_clearly(turn_steps):
    with pytest.raises(ValueError, match=r"turn_steps must be a positive integer or a pair"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], turn_steps=turn_steps)


def test_cycle_steps_is_the_deprecated_name_of_turn_steps():
    with pytest.warns(DeprecationWarning, match=r"cycle_steps=...\) is now turn_steps"):
        agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], cycle_steps=(20, 40))
    assert agent.turn_steps == {"discrete": 20, "continuous": 40}
    with pytest.warns(DeprecationWarning, match="HybridPolicy.cycle_steps is now turn_steps"):
        assert agent.cycle_steps == agent.turn_steps
    with pytest.raises(TypeError, match="Give turn_steps only"):
        pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], turn_steps=8, cycle_steps=8)


@pytest.fixture
def checkpoint(tmp_path):
    agent = pamdp.HybridPolicy(BANDIT, FAST["dqn"], FAST["sac"], seed=0)
    agent.save(tmp_path / "good.zip")
    return tmp_path / "good.zip"


def _rewrite(checkpoint, target, edit_meta=None, edit_blobs=None):
    """A copy of ``checkpoint`` with ``hybrid.json`` and/or the inner archives edited."""
    with zipfile.ZipFile(checkpoint) as src:
        members = {name: src.read(name) for name in src.namelist()}
    meta = json.loads(members["hybrid.json"])
    if edit_meta is not None:
        meta = edit_meta(meta)
    members["hybrid.json"] = json.dumps(meta).encode()
    if edit_blobs is not None:
        edit_blobs(members)
    with zipfile.ZipFile(target, "w") as dst:
        for name, data in members.items():
            dst.writestr(name, data)
    return target


def _without(meta, key):
    del meta[key]
    return meta


def _swap(members):
    members["discrete.zip"], members["continuous.zip"] = (
        members["continuous.zip"], members["discrete.zip"]
    )


@pytest.mark.parametrize("env", [None, BANDIT], ids=["no-env", "env"])
def test_a_checkpoint_written_before_the_rename_loads(checkpoint, tmp_path, env):
    def older(meta):
        meta["cycle_steps"] = [24, 48]  # what pamdp 0.1 wrote
        del meta["turn_steps"]
        return meta

    old = _rewrite(checkpoint, tmp_path / "old.zip", older)
    assert pamdp.HybridPolicy.load(old, env=env).turn_steps == {"discrete": 24, "continuous": 48}


@pytest.mark.parametrize(
    ("edit_meta", "edit_blobs", "message"),
    [
        (lambda m: _without(m, "include_action"), None, "the key 'include_action' is missing"),
        (lambda m: [m], None, "must be a JSON object, got a list"),
        (lambda m: {**m, "layout": []}, None, "'layout' must be a JSON object, got a list"),
        (lambda m: {**m, "turn_steps": "ab"}, None, "'turn_steps' must be a list"),
        (lambda m: {**m, "turn_steps": [5]}, None, "turn_steps must be two positive"),
        (lambda m: {**m, "partner_epsilon": 2}, None, "partner_epsilon must be a probability"),
        (lambda m: {**m, "discrete": {**m["discrete"], "class": "os:path"}}, None,
         "'os:path', which is not an SB3 algorithm class"),
        (lambda m: {**m, "discrete": {**m["discrete"], "class": ""}}, None, "is not available"),
        (lambda m: {**m, "discrete": {**m["discrete"], "class": "nope.nope:DQN"}}, None,
         "is not available"),
        (lambda m: {**m, "layout": {**m["layout"], "low": m["layout"]["low"][:1]}}, None,
         "need 2 bounds, it has 1 low"),
        (None, lambda b: b.update({"continuous.zip": b["continuous.zip"][:-200]}),
         "Cannot load the continuous agent"),
        (lambda m: {**m, "discrete": m["continuous"], "continuous": m["discrete"]}, _swap,
         "are the roles swapped"),
    ],
    ids=["missing-key", "list", "layout-list", "cycle-str", "cycle-short", "epsilon",
         "not-a-class", "empty-class", "no-module", "short-bounds", "truncated-inner", "swapped"],
)
@pytest.mark.parametrize("env", [None, BANDIT], ids=["no-env", "env"])
def test_hand_edited_or_damaged_checkpoints_give_a_value_error(
    checkpoint, tmp_path, edit_meta, edit_blobs, message, env
):
    damaged = _rewrite(checkpoint, tmp_path / "damaged.zip", edit_meta, edit_blobs)
    if env is not None and edit_blobs is _swap:
        message = "Observation spaces do not match"  # SB3 checks the spaces against the env
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        pamdp.HybridPolicy.load(damaged, env=env)
    assert str(damaged) in str(info.value)


@pytest.mark.slow
def test_hundreds_of_turns_do_not_pile_up_callbacks():
    agent = pamdp.HybridPolicy(
        BANDIT,
        discrete=("dqn", {"learning_starts": 10_000, "train_freq": 1}),
        continuous=("sac", {"learning_starts": 10_000}),
        turn_steps=1,
        seed=0,
    )
    agent.learn(1_200, eval_env=BANDIT, eval_freq=600, n_eval_episodes=1)  # 600 cycles
    assert agent.num_timesteps == 1_200
    assert [t for t, _ in agent.eval_history] == [0, 600, 1_200]


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), True, "0.1"])
def test_reward_scale_must_be_a_positive_number(bad):
    with pytest.raises(ValueError, match="reward_scale must be a positive finite number"):
        pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["td3"], reward_scale=bad)


def test_reward_scale_is_saved_and_reaches_the_views(tmp_path):
    agent = pamdp.HybridPolicy(BANDIT, FAST["ppo"], FAST["td3"], reward_scale=0.5, seed=0)
    assert agent.live.reward_scale == 0.5
    agent.save(tmp_path / "agent")
    for env in (BANDIT, None):
        loaded = pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=env)
        assert loaded.reward_scale == 0.5
    assert pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=BANDIT).live.reward_scale == 0.5


def test_an_on_policy_agents_entropy_schedule_runs_over_the_whole_run_and_is_saved(tmp_path):
    from pamdp.presets import sb3_arguments

    small = {"n_steps": 64, "batch_size": 32}
    kwargs = sb3_arguments({"ent_coef": "anneal_0.04_0.5", **small})
    agent = pamdp.HybridPolicy(BANDIT, discrete=("ppo", kwargs), continuous=("ppo", small),
                               turn_steps=(64, 64), seed=0)
    model = agent.models["discrete"]
    seen, train = [], model.train

    def recording_train() -> None:
        seen.append((model._current_progress_remaining, model.ent_coef))
        train()

    model.train = recording_train
    agent.learn(1_024)
    # 8 turns of 64 steps for the discrete agent: held at 0.04, then down to 0 over its last half
    assert len(seen) == 8
    assert [coef for _, coef in seen] == pytest.approx(
        [0.04 * min(1.0, progress / 0.5) for progress, _ in seen])
    assert seen[3][1] == pytest.approx(0.04) and seen[4][1] < 0.04 and seen[-1][1] == 0.0
    path = tmp_path / "agent.zip"
    agent.save(path)
    loaded = pamdp.HybridPolicy.load(path, env=BANDIT)
    assert loaded.models["discrete"].ent_coef_schedule == kwargs["ent_coef"]


def test_an_entropy_schedule_for_an_off_policy_agent_is_refused():
    from pamdp.presets import sb3_arguments

    with pytest.raises(ValueError, match="SAC got a schedule for ent_coef"):
        pamdp.HybridPolicy(BANDIT, discrete="dqn",
                           continuous=("sac", sb3_arguments({"ent_coef": "anneal_0.1_0.5"})))
