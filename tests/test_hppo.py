"""H-PPO (:mod:`pamdp.baselines.hppo`): the hybrid distribution, the policy on SB3's PPO, the
flat action adapter, and a small learning check on the bandit."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from torch.distributions import Categorical, Normal

import pamdp
from helpers import BANDIT
from pamdp.baselines import HPPO, published_hyperparameters
from pamdp.baselines.hppo import HybridActorCriticPolicy, HybridDistribution
from pamdp.wrappers.flat_action import FlatHybridAction

SIZES = (1, 2, 0)  # three actions: one, two and no parameters
SMALL = {"n_steps": 64, "batch_size": 32, "policy_layers": (16,), "value_layers": (16,)}


def distribution(n: int = 5, seed: int = 0) -> tuple[HybridDistribution, dict]:
    gen = torch.Generator().manual_seed(seed)
    params = {
        "logits": torch.randn(n, 3, generator=gen),
        "mean": torch.rand(n, 3, generator=gen) * 2 - 1,
        "log_std": torch.randn(3, generator=gen) * 0.5,
    }
    return HybridDistribution(SIZES).proba_distribution(**params), params


# --- the distribution -----------------------------------------------------------------------
def test_log_prob_is_the_discrete_part_plus_the_chosen_actions_parameters_only():
    dist, p = distribution()
    actions = torch.tensor(
        [[0, 0.3, 9.0, 9.0], [1, 9.0, -0.2, 0.5], [2, 9.0, 9.0, 9.0], [1, 0.0, 0.1, 0.9],
         [0, -0.7, -9.0, 3.0]]
    )
    owned = {0: [0], 1: [1, 2], 2: []}  # columns of θ per action
    expected = []
    for i, row in enumerate(actions):
        k = int(row[0])
        lp = Categorical(logits=p["logits"][i]).log_prob(torch.tensor(k))
        for j in owned[k]:
            lp = lp + Normal(p["mean"][i, j], p["log_std"][j].exp()).log_prob(row[1 + j])
        expected.append(lp)
    torch.testing.assert_close(dist.log_prob(actions), torch.stack(expected))
    # the other actions' parameters (the 9.0s) have no say:
    changed = actions.clone()
    changed[0, 2:] = -5.0
    changed[1, 1] = 0.0
    torch.testing.assert_close(dist.log_prob(changed)[:2], dist.log_prob(actions)[:2])


def test_entropy_is_that_of_the_hybrid_action():
    dist, p = distribution(n=3)
    probs = torch.softmax(p["logits"], dim=1)
    gaussian = 0.5 * math.log(2 * math.pi * math.e) + p["log_std"]
    per_action = torch.stack([gaussian[0], gaussian[1] + gaussian[2], torch.tensor(0.0)])
    expected = Categorical(logits=p["logits"]).entropy() + (probs * per_action).sum(dim=1)
    torch.testing.assert_close(dist.entropy(), expected)
    # and it is -E[log π] of the distribution's own samples
    n = 20_000
    many = HybridDistribution(SIZES).proba_distribution(
        p["logits"].repeat(n, 1), p["mean"].repeat(n, 1), p["log_std"]
    )
    torch.manual_seed(0)
    monte_carlo = -many.log_prob(many.sample()).reshape(n, 3).mean(dim=0)
    torch.testing.assert_close(monte_carlo, dist.entropy(), atol=0.05, rtol=0)


def test_samples_and_mode():
    dist, p = distribution(n=4)
    torch.manual_seed(1)
    sample = dist.sample()
    assert sample.shape == (4, 4) and set(sample[:, 0].tolist()) <= {0.0, 1.0, 2.0}
    mode = dist.mode()
    torch.testing.assert_close(mode[:, 0], p["logits"].argmax(dim=1).float())
    torch.testing.assert_close(mode[:, 1:], p["mean"])


# --- the policy and the agent ---------------------------------------------------------------
def test_deterministic_predict_is_argmax_k_and_the_mean_parameters():
    agent = HPPO(BANDIT, seed=0, **SMALL)
    agent.learn(total_timesteps=128)
    obs = np.random.default_rng(0).uniform(-1, 1, (6, 3)).astype(np.float32)
    policy = agent.model.policy
    with torch.no_grad():
        latent_pi = policy.mlp_extractor.forward_actor(
            policy.extract_features(torch.as_tensor(agent.preprocess(obs)))
        )
        out = policy.action_net(latent_pi).numpy()
    ks = out[:, :3].argmax(axis=1)
    params = agent.layout.to_env(np.tanh(out[:, 3:]))
    for (k, p), k_ref, p_ref in zip(agent.predict(obs, deterministic=True)[0], ks, params):
        assert k == k_ref
        np.testing.assert_allclose(np.concatenate(p), p_ref, rtol=1e-5)
    sampled = [agent.predict(obs, deterministic=False)[0] for _ in range(3)]
    assert len({tuple(float(a[1][0][0]) for a in s) for s in sampled}) > 1, "sampling explores"


def test_learn_uses_exactly_the_budget_and_counts_episodes():
    agent = HPPO(BANDIT, seed=0, **SMALL)
    agent.learn(total_timesteps=100)  # one whole rollout of 64 trained on, 36 steps cut short
    assert agent.num_timesteps == agent.model.num_timesteps == 100
    assert agent.model._n_updates == 10, "one update (SB3's n_epochs) of the one whole rollout"
    assert agent.num_episodes == 33 and agent.episode_lengths == [3] * 33
    # PPO goes on from where the environment is: step 1 of episode 34 (the bandit shows t / 3)
    assert agent.model._last_obs[0, 2] == pytest.approx(1 / 3)
    agent.learn(total_episodes=2)
    assert agent.num_episodes == 35


def test_sb3_save_and_load_of_the_model_itself(tmp_path):
    agent = HPPO(BANDIT, seed=0, **SMALL)
    agent.learn(total_timesteps=64)
    agent.model.save(tmp_path / "ppo")
    model = PPO.load(tmp_path / "ppo", device="cpu")
    assert isinstance(model.policy, HybridActorCriticPolicy)
    obs = agent.preprocess(np.zeros((4, 3)))
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], agent.model.predict(obs, deterministic=True)[0]
    )


def test_wrong_spaces_are_refused_with_a_type_error():
    with pytest.raises(TypeError, match="PAMDP action space"):
        HPPO("CartPole-v1")
    with pytest.raises(TypeError, match="PAMDP action space"):
        FlatHybridAction(gym.make("CartPole-v1"))
    obs_space = spaces.Box(-1, 1, (3,))
    lr = lambda _: 1e-3  # noqa: E731
    for wrong in (
        spaces.Discrete(3),
        spaces.Box(-1, 1, (4,)),  # k's bounds are [0, K-1]
        spaces.Box(np.array([0, -1, -1.0]), np.array([2, 1, 1.0])),  # one parameter short
    ):
        with pytest.raises(TypeError, match="FlatHybridAction's Box"):
            HybridActorCriticPolicy(obs_space, wrong, lr, parameter_sizes=SIZES)


def test_flat_hybrid_action_maps_k_and_the_parameters_to_the_environment():
    env = FlatHybridAction(gym.make("Platform-v0"))  # K=3, parameters in [0, 30], [0, 720], ...
    assert env.action_space == spaces.Box(
        np.array([0, -1, -1, -1], np.float32), np.array([2, 1, 1, 1], np.float32)
    )
    k, params = env.action(np.array([0.6, -1.0, 0.0, 2.0]))
    assert k == 1
    np.testing.assert_allclose(np.concatenate(params), [0.0, 360.0, 430.0])
    assert env.action(np.array([7.0, 0, 0, 0]))[0] == 2
    with pytest.raises(ValueError, match="shape"):
        env.action(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        env.action(np.array([1.0, 0.0, np.nan, 0.0]))


def test_published_and_vanilla_settings():
    moving = published_hyperparameters("hppo", "Moving-v0")
    assert (moving["n_steps"], moving["batch_size"], moving["ent_coef"]) == (3200, 320, 0.03)
    assert moving["shared_layers"] == (256, 128, 64, 64) and not moving["learn_std"]
    assert math.isclose(math.exp(moving["log_std_init"]), 0.3)
    agent = HPPO("Moving-v0", seed=0, **moving)
    assert agent.model.policy.log_std.requires_grad is False
    goal = published_hyperparameters("hppo", "Goal-v0")
    assert goal["domain_features"] and goal["reward_scale"] == 1 / 50
    assert not published_hyperparameters("hppo", "Goal-v0", domain_specific=False)[
        "domain_features"
    ]
    with pytest.raises(ValueError, match="activation"):
        HPPO(BANDIT, activation="sigmoid")
    with pytest.raises(ValueError, match="Invalid PPO settings"):
        HPPO(BANDIT, batch_size=1)


# --- learning -------------------------------------------------------------------------------
def test_learns_the_bandit_well_beyond_a_random_policy():
    """Random play earns about 0.67 a bandit episode, always passing 0.75, the optimum 2.25."""
    agent = HPPO(
        BANDIT, seed=0, n_steps=192, batch_size=64, learning_rate=3e-3,
        policy_layers=(32,), value_layers=(32,),
    )
    agent.learn(total_timesteps=1536)  # 8 updates, about 4 s of CPU
    mean, _ = agent.evaluate(BANDIT, n_episodes=200, seed=1)
    assert mean > 1.4, f"H-PPO reached only {mean:.3f} on the bandit"
    assert pamdp.baselines.BASELINES["hppo"] is HPPO
