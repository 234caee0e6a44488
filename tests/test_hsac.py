"""Tests of Hybrid SAC (:mod:`pamdp.baselines.hsac`): the critic, the policy loss's exact
expectation over ``k``, the two temperatures, acting, checkpoints, bad spaces and a short
learning run on ``PamdpBandit-v0``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces

import pamdp  # noqa: F401  (registers the environments)
from helpers import BANDIT, small_baseline
from pamdp.baselines import HybridSAC, make_baseline, published_hyperparameters
from pamdp.baselines.common.preprocessing import SpacesOnlyEnv
from pamdp.baselines.hsac import PolicySample, TwinCritic, policy_loss, squashed_gaussian

#: the bandit's optimum and the uniform random policy's return (pamdp.envs.bandit)
OPTIMAL, RANDOM = 2.25, 0.64
#: the bandit: K = 3 (aim-right (1,), aim-left (1,), pass (0,)), P = 2, 3 observations
K, P = 3, 2


def states(n: int = 64, seed: int = 0) -> torch.Tensor:
    return torch.as_tensor(np.random.default_rng(seed).uniform(-1, 1, (n, 3)), dtype=torch.float32)


def filled(agent: HybridSAC, n: int = 256) -> HybridSAC:
    """The agent with ``n`` random bandit-like transitions in its replay buffer."""
    rng = np.random.default_rng(1)
    for _ in range(n):
        obs, next_obs = rng.uniform(-1, 1, (2, 3))
        k, params, reward, done = rng.integers(K), rng.uniform(-1, 1, P), rng.random(), rng.random()
        agent.replay.add(obs, int(k), params, reward, next_obs, bool(done < 0.3))
    return agent


# --- the networks and the losses -----------------------------------------------------------
def test_the_critic_scores_every_k_from_the_state_and_all_parameters() -> None:
    critic = TwinCritic(3, K, P, (16,), torch.Generator().manual_seed(0))
    state = states(5)
    params = torch.zeros(5, P, requires_grad=True)
    q1, q2 = critic(state, params)
    assert q1.shape == q2.shape == (5, K)
    assert not torch.equal(q1, q2), "two independently initialised critics"
    (grad,) = torch.autograd.grad(q1[:, 0].sum(), params)
    assert torch.all(grad.abs().sum(dim=0) > 0), "Q_0 sees every action's parameters"


def test_squashed_gaussian_matches_the_change_of_variables() -> None:
    mean, log_std = torch.tensor([[0.3, -2.0]]), torch.tensor([[-0.5, 0.2]])
    noise = torch.tensor([[1.5, -0.7]])
    params, log_density = squashed_gaussian(mean, log_std, noise)
    u = mean + log_std.exp() * noise
    gaussian = torch.distributions.Normal(mean, log_std.exp()).log_prob(u)
    torch.testing.assert_close(params, torch.tanh(u))
    torch.testing.assert_close(log_density, gaussian - torch.log(1 - torch.tanh(u) ** 2))


def test_the_policy_loss_is_the_exact_expectation_over_k() -> None:
    """Σ_k π(k|s)·f_k equals the Monte-Carlo mean of f_k over k ~ π, and needs no draw of k."""
    g = torch.Generator().manual_seed(0)
    logits = torch.randn(4, K, generator=g)
    log_probs = torch.log_softmax(logits, dim=1)
    sample = PolicySample(
        log_probs.exp(), log_probs, torch.zeros(4, P), torch.randn(4, K, generator=g)
    )
    q = torch.randn(4, K, generator=g)
    alpha_d, alpha_c = torch.tensor(0.3), torch.tensor(0.7)
    loss = policy_loss(sample, q, alpha_d, alpha_c)
    per_action = alpha_d * log_probs + alpha_c * sample.param_log_probs - q
    ks = torch.multinomial(sample.probs, 200_000, replacement=True, generator=g)
    monte_carlo = per_action.gather(1, ks).mean()
    assert float(loss) == pytest.approx(float(monte_carlo), abs=0.01)
    assert float(loss) == float(policy_loss(sample, q, alpha_d, alpha_c)), "deterministic"


def test_the_actor_step_reaches_the_soft_optimum_over_k() -> None:
    """With the critics and the temperatures frozen and Q = (0, 1, 0) everywhere, the discrete
    head converges to the maximiser of Σ_k π_k (Q_k − α_d log π_k), softmax(Q/α_d)."""
    alpha_d = 0.5
    frozen = {"lr_q": 0.0, "lr_temperature": 0.0, "initial_temperature_continuous": 1e-6}
    agent = filled(
        small_baseline("hsac", lr_policy=1e-2, initial_temperature_discrete=alpha_d, **frozen)
    )
    with torch.no_grad():
        for q in agent.critic.q_networks:
            q[-1].weight.zero_()
            q[-1].bias.copy_(torch.tensor([0.0, 1.0, 0.0]))
    for _ in range(300):
        agent._update()
    with torch.no_grad():
        probs = torch.softmax(agent.actor(states())[0], dim=1)
    expected = torch.softmax(torch.tensor([0.0, 1.0, 0.0]) / alpha_d, dim=0)  # (0.11, 0.79, 0.11)
    torch.testing.assert_close(probs.mean(dim=0), expected, atol=0.03, rtol=0)


@pytest.mark.parametrize("direction", ["up", "down"])
def test_both_temperatures_move_toward_their_target_entropies(direction: str) -> None:
    """Targets far above every reachable entropy raise both temperatures; far below, lower
    them; each adapts on its own."""
    target = 100.0 if direction == "up" else -100.0
    targets = {"target_entropy_discrete": target, "target_entropy_continuous": -target}
    agent = filled(small_baseline("hsac", lr_temperature=1e-2, **targets))
    assert agent.temperature == pytest.approx((1.0, 1.0))
    history = []
    for _ in range(20):
        agent._update()
        history.append(agent.temperature)
    discrete, continuous = np.array(history).T
    if direction == "up":
        assert np.all(np.diff(discrete) > 0) and np.all(np.diff(continuous) < 0)
    else:
        assert np.all(np.diff(discrete) < 0) and np.all(np.diff(continuous) > 0)


# --- acting --------------------------------------------------------------------------------
def test_deterministic_predict_is_argmax_k_and_tanh_of_the_mean() -> None:
    agent = small_baseline("hsac")
    agent.learn(total_timesteps=60)
    obs = np.random.default_rng(2).uniform(-1, 1, (32, 3)).astype(np.float32)
    with torch.no_grad():
        logits, mean, _ = agent.actor(torch.as_tensor(agent.preprocess(obs)))
    actions, _ = agent.predict(obs, deterministic=True)
    ks = np.array([k for k, _ in actions])
    params = np.stack([agent.layout.to_normalized(agent.layout.join(p)) for _, p in actions])
    np.testing.assert_array_equal(ks, logits.argmax(dim=1).numpy())
    np.testing.assert_allclose(params, np.tanh(mean.numpy()), atol=1e-5)
    sampled, _ = agent.predict(obs, deterministic=False)
    assert not np.array_equal(
        np.stack([np.concatenate(p) for _, p in sampled]),
        np.stack([np.concatenate(p) for _, p in actions]),
    ), "the stochastic policy samples its parameters"


def test_the_first_learning_starts_steps_act_uniformly_then_the_policy_acts() -> None:
    agent = small_baseline("hsac", learning_starts=300, batch_size=16)
    agent.learn(total_timesteps=299)  # the update after step t needs t >= learning_starts
    assert agent.num_updates == 0 and len(agent.replay) == 299
    ks = agent.replay.discrete[:299]
    assert set(np.bincount(ks, minlength=K) > 60) == {True}
    stored = agent.replay.actions[:299]
    assert stored.min() < -0.9 and stored.max() > 0.9, "uniform over [-1, 1]"
    agent.learn(total_timesteps=10)
    assert agent.num_updates == 10


# --- checkpoints, configuration, spaces ----------------------------------------------------
def test_save_load_restores_the_networks_temperatures_and_generator(tmp_path: Path) -> None:
    agent = small_baseline("hsac", lr_temperature=1e-2)
    agent.learn(total_timesteps=120)
    agent.save(tmp_path / "hsac")
    loaded = HybridSAC.load(tmp_path / "hsac.zip", BANDIT)
    assert loaded.temperature == agent.temperature != (1.0, 1.0)
    assert loaded.num_updates == agent.num_updates > 0
    obs = np.random.default_rng(3).uniform(-1, 1, (16, 3))
    for deterministic in (True, False):  # the stochastic one: the same rng state
        for (k1, p1), (k2, p2) in zip(
            loaded.predict(obs, deterministic)[0], agent.predict(obs, deterministic)[0]
        ):
            assert k1 == k2 and all(np.array_equal(a, b) for a, b in zip(p1, p2))
    batch = torch.as_tensor(obs, dtype=torch.float32)
    torch.testing.assert_close(loaded.sample(batch).params, agent.sample(batch).params)


def test_wrong_spaces_and_hyperparameters_are_refused() -> None:
    pamdp_actions = spaces.Tuple(
        (spaces.Discrete(2), spaces.Tuple((spaces.Box(-1, 1, (1,)), spaces.Box(-1, 1, (1,)))))
    )
    box = spaces.Box(-1, 1, (3,))
    with pytest.raises(TypeError, match="PAMDP action space"):
        HybridSAC("CartPole-v1")
    with pytest.raises(TypeError, match="PAMDP action space"):
        HybridSAC(SpacesOnlyEnv(box, spaces.Box(-1, 1, (2,))))
    with pytest.raises(TypeError, match="flat Box observations"):
        HybridSAC(SpacesOnlyEnv(spaces.Discrete(4), pamdp_actions))
    with pytest.raises(TypeError, match="Unknown hyperparameter"):
        HybridSAC(BANDIT, alpha=0.2)
    with pytest.raises(ValueError, match="initial temperatures must be positive"):
        HybridSAC(BANDIT, initial_temperature_discrete=0.0)
    with pytest.raises(ValueError, match="log_std_min"):
        HybridSAC(BANDIT, log_std_min=1.0)


def test_published_blocks_and_the_vanilla_variant() -> None:
    platform = published_hyperparameters("hsac", "Platform-v0")
    goal = published_hyperparameters("hsac", "Goal-v0")
    assert platform["target_entropy_discrete"] == 0.25 and platform["hidden_layers"] == (128,)
    assert goal["domain_features"] and goal["reward_scale"] == pytest.approx(1 / 50)
    assert goal["target_entropy_continuous"] == -0.99 and goal["hidden_layers"] == (256,)
    vanilla = published_hyperparameters("hsac", "Goal-v0", domain_specific=False)
    assert vanilla == {**goal, "domain_features": False}
    assert make_baseline("hsac", "Goal-v0", seed=0).pipeline.dim == 17
    assert make_baseline("hsac", "Goal-v0", seed=0, domain_specific=False).pipeline.dim == 14


# --- learning ------------------------------------------------------------------------------
def test_learns_the_bandit() -> None:
    fast = {"learning_starts": 128, "lr_policy": 1e-3, "batch_size": 64, "hidden_layers": (64,)}
    cool = {"initial_temperature_discrete": 0.1, "initial_temperature_continuous": 0.1}
    agent = HybridSAC(BANDIT, seed=0, **fast, **cool)
    agent.learn(total_timesteps=1000)
    mean, _ = agent.evaluate(BANDIT, 300, seed=123)
    assert mean > 2.0 * RANDOM, f"Hybrid SAC reached {mean:.3f} (random {RANDOM})"
    assert mean <= OPTIMAL
