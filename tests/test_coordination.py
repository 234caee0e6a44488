"""How the two agents of a HybridPolicy coordinate: which partner explores, the uniform floor
on the discrete partner, a learning test that greedy partners fail (they lock in), and one that
only greedy targets pass (the exploring partner's value misleads the continuous agent)."""

from __future__ import annotations

import collections

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import pamdp
from helpers import BANDIT
from pamdp.envs.bandit import ContextualBanditEnv


def states(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, 3)).astype(np.float32)


def chosen_ks(agent: pamdp.HybridPolicy, obs: np.ndarray, repeats: int = 20) -> np.ndarray:
    """The discrete partner's k for each state, asked ``repeats`` times: (repeats, n)."""
    partner = agent.views["continuous"].partner
    return np.stack([np.asarray(partner(obs)).reshape(len(obs)) for _ in range(repeats)])


def parameters(agent: pamdp.HybridPolicy, obs: np.ndarray, repeats: int = 5) -> np.ndarray:
    """The continuous partner's parameters for each (state, k = 0), asked ``repeats`` times."""
    partner = agent.views["discrete"].partner
    enhanced = pamdp.hybrid.views.with_action(obs, np.zeros(len(obs), np.int64), 3)
    return np.stack([np.asarray(partner(enhanced)) for _ in range(repeats)])


@pytest.mark.parametrize(
    ("exploration", "discrete_explores", "continuous_explores"),
    [("discrete", True, False), ("both", True, True), ("none", False, False)],
)
def test_partner_exploration_chooses_which_partner_samples(
    exploration, discrete_explores, continuous_explores
):
    # An untrained PPO samples k from a near-uniform distribution; SAC samples parameters.
    agent = pamdp.HybridPolicy(
        BANDIT, "ppo", "sac", partner_exploration=exploration, seed=0
    )
    obs = states(50)
    ks = chosen_ks(agent, obs)
    greedy = np.asarray(agent.discrete_model.predict(obs, deterministic=True)[0])
    assert (ks != greedy).any() == discrete_explores
    params = parameters(agent, obs)
    assert (np.ptp(params, axis=0) > 0).any() == continuous_explores


def test_partner_epsilon_floors_the_discrete_partner_with_uniform_choices():
    # DQN's ε is 0 before it has taken a step, so without the floor its choice is greedy.
    obs = states(200)
    greedy = pamdp.HybridPolicy(BANDIT, "dqn", "sac", seed=0)
    assert len(np.unique(chosen_ks(greedy, obs, repeats=1))) == 1 or np.all(
        chosen_ks(greedy, obs, 3) == chosen_ks(greedy, obs, 1)
    )
    uniform = pamdp.HybridPolicy(BANDIT, "dqn", "sac", partner_epsilon=1.0, seed=0)
    counts = collections.Counter(chosen_ks(uniform, obs).ravel().tolist())
    assert set(counts) == {0, 1, 2}
    assert all(abs(c / sum(counts.values()) - 1 / 3) < 0.03 for c in counts.values())

    some = pamdp.HybridPolicy(BANDIT, "dqn", "sac", partner_epsilon=0.3, seed=0)
    changed = np.mean(chosen_ks(some, obs) != chosen_ks(greedy, obs, 1))
    assert changed == pytest.approx(0.3 * 2 / 3, abs=0.03)


@pytest.mark.slow
def test_a_linear_partner_epsilon_decays_over_the_continuous_agents_share():
    obs = states(300)
    agent = pamdp.HybridPolicy(
        BANDIT, "dqn", "sac", partner_epsilon="lin_1.0", turn_steps=(20, 40), seed=0
    )
    greedy = chosen_ks(agent, obs, 1)  # progress remaining 1: every choice uniform
    assert np.mean(chosen_ks(agent, obs, 5) != greedy) > 0.3
    agent.continuous_model._current_progress_remaining = 0.0
    untouched = np.asarray(agent.discrete_model.predict(obs, deterministic=True)[0])
    np.testing.assert_array_equal(chosen_ks(agent, obs, 3), np.tile(untouched, (3, 1)))
    agent.learn(240)  # the schedule follows the continuous agent's progress over learn's budget
    assert agent.continuous_model._current_progress_remaining == pytest.approx(0.0, abs=0.01)


def test_partner_epsilon_is_reproducible_from_the_seed():
    obs = states(100)
    a = chosen_ks(pamdp.HybridPolicy(BANDIT, "dqn", "sac", partner_epsilon=0.5, seed=3), obs)
    b = chosen_ks(pamdp.HybridPolicy(BANDIT, "dqn", "sac", partner_epsilon=0.5, seed=3), obs)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"partner_exploration": "sometimes"}, "partner_exploration must be one of"),
        ({"partner_exploration": True}, "partner_exploration must be one of"),
        ({"partner_epsilon": 1.5}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": -0.1}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": float("nan")}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": True}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": "0.1"}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": "lin_2"}, "partner_epsilon must be a probability"),
        ({"partner_epsilon": "lin_x"}, "partner_epsilon must be a probability"),
    ],
)
def test_bad_coordination_options_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        pamdp.HybridPolicy(BANDIT, "dqn", "sac", **kwargs)


def test_coordination_options_survive_save_and_load(tmp_path):
    agent = pamdp.HybridPolicy(
        BANDIT, "dqn", "sac", partner_exploration="both", partner_epsilon="lin_0.2", seed=0
    )
    agent.save(tmp_path / "agent.zip")
    loaded = pamdp.HybridPolicy.load(tmp_path / "agent.zip", env=BANDIT)
    assert loaded.partner_exploration == "both"
    assert loaded.partner_epsilon == "lin_0.2"


# --- the lock-in --------------------------------------------------------------------------------
SAFE = 0.4  # passing looks best until the parameters of the aiming actions are learned
# Always passing gets 3 * 0.4 / 2.25 = 0.53 of the optimum. The lock-in is the earlier default:
# greedy partners and equal turns. Measured (fraction of the optimum, seeds 0 / 1): greedy and
# equal turns 0.67 / 0.65; exploring partner and equal turns 0.68 / 0.66; greedy and the
# default turns 0.80 / 0.84; the default (exploring partner, default turns) 0.86 / 0.85. On this
# task the larger share of the continuous agent is what breaks the lock-in.
GOOD = 0.75
LOCK_IN = {"partner_exploration": "none", "turn_steps": (1000, 1000)}


def train_on_the_safe_bandit(seed: int, **coordination) -> tuple[float, float]:
    """Fraction of the optimum reached, and how often the greedy policy passes."""

    def make() -> gym.Env:
        return gym.make(BANDIT, safe_reward=SAFE)

    agent = pamdp.HybridPolicy(
        make,
        discrete="ppo",
        continuous=("sac", {"policy_kwargs": {"net_arch": [64, 64]}}),
        seed=seed,
        **coordination,
    )
    agent.learn(8_192)
    evaluation = agent.evaluate_episodes(make(), n_episodes=300, seed=1_000)
    ks = [agent.predict(obs)[0][0] for obs in states(300, seed=seed)]
    return evaluation.mean_return / ContextualBanditEnv.optimal_return, float(np.mean(
        np.asarray(ks) == 2
    ))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_greedy_partners_lock_in_where_the_default_coordination_learns(seed):
    fraction, passes = train_on_the_safe_bandit(seed)
    assert fraction >= GOOD, (fraction, passes)

    locked, locked_passes = train_on_the_safe_bandit(seed, **LOCK_IN)
    assert locked < GOOD, (locked, locked_passes)
    assert locked_passes > passes + 0.1, (locked_passes, passes)


class SetUpShot(gym.Env):
    """Set up a shot or play safe, in two decisions.

    First, any action: its parameter ``> 0`` sets up the shot, otherwise the player plays safe.
    Then, set up, only action 2 scores (reward 1, ``is_success``); played safe, every action
    pays ``SAFE``. The greedy pair's best return is 1; a continuous agent that values the set-up
    under a discrete partner who picks at random 60 % of the time expects ``0.4 + 0.6 / 3 = 0.6``
    from it and plays safe (docs/guide/coordination.md#greedy-targets-greedy_targets).
    """

    SAFE = 0.75

    def __init__(self) -> None:
        self.observation_space = spaces.Box(-1, 1, (2,), np.float32)
        box = spaces.Box(-1, 1, (1,), np.float32)
        self.action_space = spaces.Tuple((spaces.Discrete(3), spaces.Tuple((box, box, box))))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = np.zeros(2, np.float32)  # (decision, set up: +1 / safe: -1)
        return self.state.copy(), {}

    def step(self, action):
        k, params = int(action[0]), action[1]
        if self.state[0] == 0:
            set_up = float(np.asarray(params[k]).reshape(-1)[0]) > 0
            self.state = np.array([1, 1 if set_up else -1], np.float32)
            return self.state.copy(), 0.0, False, False, {}
        reward = (1.0 if k == 2 else 0.0) if self.state[1] > 0 else self.SAFE
        return self.state.copy(), reward, True, False, {"is_success": reward == 1.0}


def train_on_the_set_up_shot(seed: int, greedy_targets: bool) -> float:
    """Greedy return after 3,000 steps of DQN–SAC whose discrete partner explores 60 %."""
    small = {"learning_starts": 100, "policy_kwargs": {"net_arch": [32, 32]}}
    agent = pamdp.HybridPolicy(
        SetUpShot,
        discrete=("dqn", {**small, "target_update_interval": 100, "train_freq": 1,
                          "exploration_fraction": 0.2}),
        continuous=("sac", small),
        partner_exploration="both",
        partner_epsilon=0.6,
        share_experience=True,
        greedy_targets=greedy_targets,
        turn_steps=250,
        seed=seed,
    )
    agent.learn(3_000)
    env, returns = SetUpShot(), []
    for _ in range(10):
        obs, _ = env.reset()
        done, total = False, 0.0
        while not done:
            obs, reward, terminated, truncated, _ = env.step(agent.predict(obs)[0])
            total, done = total + reward, terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


@pytest.mark.slow
def test_greedy_targets_set_up_the_shot_that_exploring_targets_undervalue():
    assert train_on_the_set_up_shot(seed=0, greedy_targets=False) == SetUpShot.SAFE
    assert train_on_the_set_up_shot(seed=0, greedy_targets=True) == 1.0
