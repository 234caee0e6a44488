"""Tests of the bespoke baselines (P-DQN, MP-DQN, PA-DDPG, Q-PAMDP): mechanics by hand, the
API (save/load, seeding, bad input) and short learning runs on ``PamdpBandit-v0``."""

from __future__ import annotations

import json
import math
import re
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import nn

import pamdp  # noqa: F401  (registers the environments)
from helpers import BANDIT, small_baseline
from pamdp.baselines import (
    BASELINES,
    GOAL_PARAMETER_BIAS,
    MPDQN,
    PADDPG,
    PDQN,
    PLATFORM_PARAMETER_BIAS,
    QPAMDP,
    BaselineAgent,
    FourierBasis,
    make_baseline,
    published_hyperparameters,
)
from pamdp.baselines.common import (
    OrnsteinUhlenbeckNoise,
    ReplayBuffer,
    clone_module,
    epsilon_at,
    epsilon_decayed,
    hard_update,
    invert_gradients,
    soft_update,
)
from pamdp.baselines.pdqn import action_masks, multipass_q_values

OPTIMAL = 2.25
RANDOM = 0.64
#: settings for fast learning on the 3-step bandit (its episodes are 3 decisions long)
FAST_DEEP = {"epsilon_episodes": 250, "learning_starts": 128}
FAST_QPAMDP = {
    "basis_order": 3,
    "initial_episodes": 1000,
    "parameter_updates": 40,
    "relearn_episodes": 300,
    "rollouts": 50,
    "exploration": (1.0, 0.2, 0.1),
    "enac_alpha": 1.0,
    "normalize_gradient": True,
}


# --- building blocks -----------------------------------------------------------------------
def test_inverting_gradients_hand_example() -> None:
    grad = torch.tensor([2.0, -2.0, 1.0, -1.0, 0.0])
    values = torch.tensor([0.5, 0.5, 1.5, -1.5, 0.3])
    # g > 0: g (1 - x) / 2; g <= 0: g (x + 1) / 2; past a bound the sign flips
    expected = torch.tensor([0.5, -1.5, -0.25, 0.25, 0.0])
    torch.testing.assert_close(invert_gradients(grad, values), expected)
    # other bounds: [0, 10], x = 2.5, g = 4 -> 4 * 7.5 / 10
    out = invert_gradients(torch.tensor([4.0, -4.0]), torch.tensor([2.5, 2.5]), 0.0, 10.0)
    torch.testing.assert_close(out, torch.tensor([3.0, -1.0]))


def test_soft_and_hard_target_updates() -> None:
    source, target = nn.Linear(2, 1), nn.Linear(2, 1)
    frozen_source, frozen_target = nn.Linear(1, 1), nn.Linear(1, 1)
    with torch.no_grad():
        source.weight.fill_(1.0)
        source.bias.fill_(2.0)
        target.weight.fill_(0.0)
        target.bias.fill_(0.0)
    soft_update(target, source, 0.1)
    torch.testing.assert_close(target.weight, torch.full((1, 2), 0.1))
    torch.testing.assert_close(target.bias, torch.full((1,), 0.2))
    soft_update(target, source, 0.1)  # 0.1 + 0.1 * (1 - 0.1)
    torch.testing.assert_close(target.weight, torch.full((1, 2), 0.19))
    # frozen parameters are not soft-updated
    frozen_source.requires_grad_(False)
    before = frozen_target.weight.clone()
    soft_update(frozen_target, frozen_source, 0.5)
    torch.testing.assert_close(frozen_target.weight, before)
    hard_update(target, source)
    torch.testing.assert_close(target.weight, source.weight)
    copy = clone_module(source)
    assert copy.weight is not source.weight and torch.equal(copy.weight, source.weight)


@pytest.mark.slow
def test_pdqn_update_moves_targets_by_tau() -> None:
    agent = small_baseline("pdqn", tau_q=0.25, tau_parameters=0.5)
    agent.learn(total_timesteps=20)  # fills the buffer past learning_starts
    q_before = [p.clone() for p in agent.q_target.parameters()]
    x_before = [p.clone() for p in agent.parameter_target.parameters()]
    agent._update()
    for old, new, online in zip(q_before, agent.q_target.parameters(), agent.q_net.parameters()):
        torch.testing.assert_close(new, 0.75 * old + 0.25 * online)
    pairs = zip(x_before, agent.parameter_target.parameters(), agent.parameter_net.parameters())
    for old, new, online in pairs:
        expected = old if not online.requires_grad else 0.5 * old + 0.5 * online
        torch.testing.assert_close(new, expected)
    # the frozen pass-through prior is identical in both and never trained
    torch.testing.assert_close(
        agent.parameter_target.passthrough.weight, agent.parameter_net.passthrough.weight
    )
    assert not agent.parameter_net.passthrough.weight.requires_grad


def test_epsilon_schedule() -> None:
    assert epsilon_at(0, 0.01, 1000) == 1.0
    assert epsilon_at(500, 0.01, 1000) == pytest.approx(0.505)
    assert epsilon_at(1000, 0.01, 1000) == 0.01
    assert epsilon_at(5000, 0.01, 1000) == 0.01


def test_exponential_epsilon_schedule_per_step() -> None:
    assert epsilon_decayed(0, 0.1, 100_000) == 1.0
    assert epsilon_decayed(100_000, 0.1, 100_000) == pytest.approx(0.1 + 0.9 / math.e)
    assert epsilon_decayed(10**7, 0.1, 100_000) == pytest.approx(0.1)
    agent = small_baseline("mpdqn", epsilon_decay_steps=50, epsilon_final=0.2)
    agent.learn(total_timesteps=30)
    assert agent.epsilon == pytest.approx(0.2 + 0.8 * math.exp(-30 / 50))
    per_episode = small_baseline("mpdqn", epsilon_episodes=20, epsilon_final=0.2)
    per_episode.learn(total_timesteps=30)  # 10 bandit episodes of 3 steps
    assert per_episode.epsilon == pytest.approx(epsilon_at(10, 0.2, 20))


@pytest.mark.parametrize("algo", ["mpdqn", "hsac"])
def test_updates_every_train_freq_steps_with_gradient_steps_each(algo: str) -> None:
    agent = small_baseline(algo, train_freq=4, gradient_steps=3)  # learning_starts 16
    agent.learn(total_timesteps=40)
    assert agent.num_updates == 3 * len(range(16, 41, 4))
    every_step = small_baseline(algo)
    every_step.learn(total_timesteps=40)
    assert every_step.num_updates == 40 - 16 + 1


@pytest.mark.parametrize(
    ("field", "value"),
    [("train_freq", 0), ("gradient_steps", 0), ("epsilon_decay_steps", 0)],
)
def test_bad_update_or_exploration_schedule_is_refused_by_name(field: str, value: int) -> None:
    with pytest.raises(ValueError, match=field):
        small_baseline("mpdqn", **{field: value})


def test_ornstein_uhlenbeck_by_hand() -> None:
    noise = OrnsteinUhlenbeckNoise(2, theta=0.15, sigma=0.5, mu=0.0)
    rng, reference = np.random.default_rng(3), np.random.default_rng(3)
    x = np.zeros(2)
    for _ in range(3):  # never reset; X <- X + θ(μ − X) + σ N(0, 1)
        x = x + 0.15 * (0.0 - x) + 0.5 * reference.standard_normal(2)
        np.testing.assert_allclose(noise.sample(rng), x)


def test_replay_buffer_fifo_and_uniform_sampling() -> None:
    buffer = ReplayBuffer(capacity=5, obs_dim=1, action_dim=2)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError):
        buffer.sample(4, rng)
    for i in range(2):
        buffer.add(np.array([i]), i % 3, np.array([i, -i]), float(i), np.array([i + 1]), False)
    assert set(buffer.sample(100, rng)["rewards"].tolist()) == {0.0, 1.0}
    for i in range(2, 8):
        buffer.add(np.array([i]), i % 3, np.array([i, -i]), float(i), np.array([i + 1]), i == 7)
    assert len(buffer) == 5
    batch = buffer.sample(20_000, rng)
    values, counts = np.unique(batch["rewards"], return_counts=True)
    assert values.tolist() == [3.0, 4.0, 5.0, 6.0, 7.0]  # the oldest three were overwritten
    assert np.all(np.abs(counts / 20_000 - 0.2) < 0.02)  # uniform, with replacement
    row = batch["rewards"] == 7.0
    assert np.all(batch["terminated"][row] == 1.0) and np.all(batch["next_obs"][row] == 8.0)
    np.testing.assert_array_equal(batch["actions"][row][0], [7.0, -7.0])
    assert np.all(batch["discrete"][row] == 1)


# --- MP-DQN's multi-pass property ----------------------------------------------------------
def _q_of(agent: PDQN, state: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        return agent.q_values(agent.q_net, state, params)


def test_multipass_q_is_independent_of_other_actions_parameters() -> None:
    mp, sp = small_baseline("mpdqn"), small_baseline("pdqn")
    assert mp.config.multipass and not sp.config.multipass
    state = torch.tensor([[0.3, -0.7, 0.5]])
    params = torch.tensor([[0.2, -0.4]])  # action 0: index 0, action 1: index 1, action 2: none
    changed = params.clone()
    changed[0, 1] = 0.9  # only action 1's parameter changes
    q_mp, q_mp_changed = _q_of(mp, state, params), _q_of(mp, state, changed)
    assert torch.equal(q_mp[0, 0], q_mp_changed[0, 0])  # exactly equal
    assert torch.equal(q_mp[0, 2], q_mp_changed[0, 2])
    assert not torch.equal(q_mp[0, 1], q_mp_changed[0, 1])
    q_sp, q_sp_changed = _q_of(sp, state, params), _q_of(sp, state, changed)
    assert not torch.equal(q_sp[0, 0], q_sp_changed[0, 0])  # P-DQN: every Q_k depends on all x
    assert not torch.equal(q_sp[0, 2], q_sp_changed[0, 2])

    # the Jacobian: MP-DQN's dQ_k/dx_j is exactly 0 outside action k's slice
    x = params.clone().requires_grad_(True)
    jac = torch.autograd.functional.jacobian(lambda p: mp.q_values(mp.q_net, state, p), x)
    jac = jac.reshape(3, 2)  # (K, P)
    assert jac[0, 1] == 0.0 and jac[1, 0] == 0.0 and torch.all(jac[2] == 0.0)
    assert jac[0, 0] != 0.0 and jac[1, 1] != 0.0
    jac_sp = torch.autograd.functional.jacobian(lambda p: sp.q_values(sp.q_net, state, p), x)
    assert jac_sp.reshape(3, 2)[0, 1] != 0.0


def test_multipass_equals_explicit_passes() -> None:
    agent = small_baseline("mpdqn")
    state = torch.randn(4, 3, generator=torch.Generator().manual_seed(0))
    params = torch.randn(4, 2, generator=torch.Generator().manual_seed(1))
    masks = action_masks(agent.layout.slices, 2)
    np.testing.assert_array_equal(masks.numpy(), [[1, 0], [0, 1], [0, 0]])
    with torch.no_grad():
        fast = multipass_q_values(agent.q_net, state, params, masks)
        explicit = torch.stack(
            [agent.q_net(state, params * masks[k])[:, k] for k in range(3)], dim=1
        )
    torch.testing.assert_close(fast, explicit)


# --- Q-PAMDP by hand -----------------------------------------------------------------------
def test_fourier_basis_hand_values() -> None:
    basis = FourierBasis(np.zeros(2), np.ones(2), order=1)
    np.testing.assert_array_equal(basis.coefficients, [[0, 0], [1, 0], [0, 1], [1, 1]])
    s = math.sqrt(0.5)
    np.testing.assert_allclose(basis(np.array([0.25, 0.5])), [1.0, s, 0.0, -s], atol=1e-12)
    np.testing.assert_allclose(basis.shrink, [1.0, 1.0, 1.0, math.sqrt(2)])
    with_pi = FourierBasis(np.zeros(2), np.ones(2), order=1, shrink_includes_pi=True)
    np.testing.assert_allclose(with_pi.shrink, [1.0, math.pi, math.pi, math.pi * math.sqrt(2)])
    # bounds [-1, 1] are scaled to [0, 1] first; only the selected dimension is used
    scaled = FourierBasis(-np.ones(3), np.ones(3), order=2, dims=(1,))
    np.testing.assert_allclose(scaled(np.array([9.0, 0.0, 9.0])), [1.0, 0.0, -1.0], atol=1e-12)
    # the published basis sizes
    full = FourierBasis(np.zeros(9), np.ones(9), 6, dims=(0, 1, 2, 3))
    assert full.size == 2401
    goal = FourierBasis(np.zeros(14), np.ones(14), 6, (0, 1, 2, 5, 6, 9, 10, 11), 2, True)
    assert goal.size == 1 + 8 * 6 + 28 * 36 == 1057
    assert np.max(np.count_nonzero(goal.coefficients, axis=1)) == 2


def test_sarsa_lambda_update_by_hand() -> None:
    agent = small_baseline(
        "qpamdp",
        basis_order=1,
        basis_dims=(0,),
        sarsa_alpha=0.1,
        adaptive_alpha=False,
        gamma=0.9,
        trace_decay=0.5,
        frame_discount=False,
    )
    assert agent.basis.size == 2 and np.allclose(agent.basis.shrink, [1.0, 1.0])
    agent.weights[:] = [[0.5, 0.0], [0.0, 1.0], [0.0, 0.0]]
    phi, next_phi = np.array([1.0, 0.5]), np.array([1.0, -0.5])
    # e_0 = phi; δ = 1 + 0.9 * (w_1 · φ') − w_0 · φ = 1 + 0.9 * (−0.5) − 0.5 = 0.05
    delta = agent.sarsa_update(phi, 0, 1.0, next_phi, 1, terminated=False)
    assert delta == pytest.approx(0.05)
    np.testing.assert_allclose(agent.traces, [[1.0, 0.5], [0, 0], [0, 0]])
    np.testing.assert_allclose(agent.weights, [[0.505, 0.0025], [0.0, 1.0], [0.0, 0.0]])
    # second, terminal step from (φ', k=1): traces decay by γλ = 0.45 first, then e_1 += φ';
    # δ = 0 − w_1 · φ' = 0.5 (no bootstrap)
    delta = agent.sarsa_update(next_phi, 1, 0.0, phi, 2, terminated=True)
    assert delta == pytest.approx(0.5)
    np.testing.assert_allclose(agent.traces, [[0.45, 0.225], [1.0, -0.5], [0, 0]])
    np.testing.assert_allclose(agent.weights, [[0.5275, 0.01375], [0.05, 0.975], [0.0, 0.0]])

    # adaptive α: b = −e_k·(φ/h) + γ e_k'·(φ'/h) = −1.25 < 0 → α = min(1, 1/1.25) = 0.8
    adaptive = small_baseline(
        "qpamdp",
        basis_order=1,
        basis_dims=(0,),
        sarsa_alpha=1.0,
        adaptive_alpha=True,
        gamma=0.9,
        trace_decay=0.5,
        frame_discount=True,
    )
    adaptive.sarsa_update(phi, 0, 1.0, next_phi, 1, terminated=False, frames=2)
    assert adaptive.alpha == pytest.approx(0.8)
    # γ' = γ^frames = 0.81 enters δ: 1 + 0.81 * 0 − 0 = 1, ω_0 = 0.8 * 1 * e_0
    np.testing.assert_allclose(adaptive.weights[0], [0.8, 0.4])


def test_qpamdp_log_gradient_and_enac_shapes() -> None:
    agent = small_baseline("qpamdp", exploration=(0.5, 0.25, 0.1))
    state = np.array([0.2, -0.4, 0.0], np.float32)
    agent.parameter_weights[0][:] = [[1.0, 2.0, 0.0, 0.0]]
    phi = np.array([1.0, 0.2, -0.4, 0.0])
    mean = 1.0 + 2.0 * 0.2
    params = np.array([mean + 0.3, 0.0])
    grad = agent.log_gradient(state, 0, params)
    np.testing.assert_allclose(grad[:4], 0.3 * phi / 0.5, rtol=1e-6)  # (x − Wφ) φᵀ / v
    np.testing.assert_array_equal(grad[4:], 0.0)  # other actions' blocks
    gradient = agent._enac_update()
    assert gradient.shape == (8,) and np.isfinite(gradient).all()


# --- the published configurations ----------------------------------------------------------
def test_published_hyperparameters() -> None:
    goal = published_hyperparameters("mpdqn", "Goal-v0")
    assert goal["multipass"] and goal["domain_features"] and goal["reward_scale"] == 1 / 50
    assert goal["gamma"] == 0.95 and goal["clip_grad"] == 1.0 and goal["hidden_layers"] == (256,)
    assert goal["initial_parameter_bias"] == GOAL_PARAMETER_BIAS
    assert GOAL_PARAMETER_BIAS[2] == pytest.approx(0.857346647646219686)
    assert not published_hyperparameters("pdqn", "Goal-v0")["multipass"]
    np.testing.assert_allclose(PLATFORM_PARAMETER_BIAS, (-0.8, -0.972222, 0.860465), atol=1e-6)
    vanilla = published_hyperparameters("pdqn", "Goal-v0", domain_specific=False)
    assert not vanilla["domain_features"] and vanilla["initial_parameter_weights"] is None
    assert vanilla["initial_parameter_bias"] is None and vanilla["gamma"] == 0.95
    assert published_hyperparameters("paddpg", "Goal-v0")["lr_actor"] == 1e-7
    q = published_hyperparameters("qpamdp", "Goal-v0")
    assert q["basis_max_nonzero"] == 2 and q["parameter_features"][0] == (10, 11, 14, 15)
    # DI-engine's gym-hybrid settings on Moving and Sliding; Platform keeps one update a step
    moving = published_hyperparameters("mpdqn", "Moving-v0")
    assert moving == published_hyperparameters("mpdqn", "Sliding-v0") and moving["multipass"]
    assert (moving["gamma"], moving["train_freq"], moving["gradient_steps"]) == (0.99, 3200, 250)
    assert moving["epsilon_decay_steps"] == 100_000 and moving["ou_theta"] == 1.0
    platform = published_hyperparameters("mpdqn", "Platform-v0")
    assert (platform["train_freq"], platform["gradient_steps"]) == (1, 1)
    assert platform["epsilon_decay_steps"] is None
    assert published_hyperparameters("pdqn", "Moving-v0")["gamma"] == 0.9
    with pytest.raises(ValueError, match="Unknown baseline"):
        published_hyperparameters("dqn", "Goal-v0")
    # ttollet/SARL's re-run settings (the seed paper's P-DQN and Q-PAMDP numbers)
    sarl = published_hyperparameters("pdqn", "Platform-v0", preset="sarl")
    assert sarl["gamma"] == 0.95 and sarl["batch_size"] == 64 and not sarl["multipass"]
    assert sarl["initial_parameter_bias"] is None and sarl["max_episode_steps"] == 500
    sarl_q = published_hyperparameters("qpamdp", "Goal-v0", preset="sarl")
    assert sarl_q["scale_state"] and sarl_q["rollouts"] == 40
    assert sarl_q["parameter_features"][1] == (16, 0, 0, 0)
    with pytest.raises(ValueError, match="SARL"):
        published_hyperparameters("mpdqn", "Goal-v0", preset="sarl")


def test_goal_stack_and_prior() -> None:
    agent = make_baseline("mpdqn", "Goal-v0", seed=0)
    assert agent.agent_observation_space.shape == (17,)
    obs, _ = gym.make("Goal-v0").reset(seed=0)
    seen = agent.preprocess(obs)
    assert seen.shape == (17,) and np.all(np.abs(seen) <= 1.0 + 1e-6)
    # the frozen prior gives Masson's hand-made parameters in native units
    _, (kick, left, right) = agent.predict(obs)[0]
    ball_x = float(obs[10])
    dx = float(agent.pipeline.features.observation(obs)[14])
    assert kick[0] == pytest.approx(2.5 + ball_x + 1.25 * dx, abs=0.05)
    assert left[0] == pytest.approx(6.01, abs=0.01) and right[0] == pytest.approx(-6.01, abs=0.01)
    platform = make_baseline("pdqn", "Platform-v0", seed=0)
    obs, _ = gym.make("Platform-v0").reset(seed=0)
    params = platform.predict(obs)[0][1]
    np.testing.assert_allclose([p[0] for p in params], [3.0, 10.0, 400.0], atol=1.0)
    vanilla = make_baseline("pdqn", "Goal-v0", seed=0, domain_specific=False)
    assert vanilla.agent_observation_space.shape == (14,)
    with pytest.raises(ValueError, match="domain_features"):
        PDQN("Platform-v0", domain_features=True)


# --- API: predict, save/load, seeding, bad input ---------------------------------------------
def test_the_base_class_loads_any_baseline_and_another_baseline_refuses(tmp_path: Path) -> None:
    """``BaselineAgent.load`` reads the class from the file; another baseline's class refuses it
    (the rest of the checkpoint contract: tests/test_agent_contract.py)."""
    small_baseline("pdqn").save(tmp_path / "good.zip")
    assert isinstance(BaselineAgent.load(tmp_path / "good.zip"), PDQN)
    with pytest.raises(ValueError, match="PADDPG"):
        PADDPG.load(tmp_path / "good.zip")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: {k: v for k, v in m.items() if k != "num_episodes"},
         "the key 'num_episodes' is missing"),
        (lambda m: [m], "must be a JSON object, got a list"),
        (lambda m: {**m, "layout": {**m["layout"], "shapes": "(1,)"}}, "'layout.shapes' must be"),
        (lambda m: {**m, "config": []}, "'config' must be dict, got a list"),
        (lambda m: {**m, "class": "os:path"}, "which is not a baseline agent"),
    ],
    ids=["missing-key", "list", "shapes-str", "config-list", "class"],
)
def test_hand_edited_metadata_gives_a_value_error_naming_the_key(
    tmp_path: Path, edit: Any, message: str
) -> None:
    small_baseline("pdqn").save(tmp_path / "good.zip")
    edited = tmp_path / "edited.zip"
    with zipfile.ZipFile(tmp_path / "good.zip") as src, zipfile.ZipFile(edited, "w") as dst:
        dst.writestr("baseline.json", json.dumps(edit(json.loads(src.read("baseline.json")))))
        dst.writestr("state.pt", src.read("state.pt"))
    with pytest.raises(ValueError, match=re.escape(message)):
        PDQN.load(edited)


def test_non_pamdp_env_and_bad_hyperparameters() -> None:
    with pytest.raises(TypeError, match="PAMDP action space"):
        PDQN("CartPole-v1")
    with pytest.raises(TypeError, match="PAMDP action space"):
        QPAMDP("CartPole-v1")
    with pytest.raises(TypeError, match="Unknown hyperparameter"):
        PDQN(BANDIT, learning_rate=1e-3)
    with pytest.raises(ValueError, match="multi-pass"):
        MPDQN(BANDIT, multipass=False)
    with pytest.raises(ValueError, match="total_timesteps"):
        small_baseline("pdqn").learn()


@pytest.mark.slow
def test_an_episode_budget_ends_after_whole_episodes() -> None:
    agent = small_baseline("pdqn")
    agent.learn(total_timesteps=90)
    episodes = agent.num_episodes
    agent.learn(total_episodes=4)
    assert agent.num_episodes == episodes + 4 and agent.episode_lengths[-1] == 3


@pytest.mark.slow
def test_episode_cap_truncates_as_non_terminal() -> None:
    agent = small_baseline("pdqn", max_episode_steps=2)
    agent.learn(total_timesteps=20)
    assert set(agent.episode_lengths) == {2}
    assert not np.any(agent.replay.terminated[: len(agent.replay)])


# --- learning on the bandit ----------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "steps", "overrides", "fraction"),
    [
        ("pdqn", 2500, {**FAST_DEEP, "lr_parameters": 1e-3}, 0.9),
        ("mpdqn", 2500, {**FAST_DEEP, "lr_parameters": 1e-3}, 0.9),
        ("paddpg", 2500, {**FAST_DEEP, "lr_actor": 1e-3}, 0.9),
        ("qpamdp", 36_000, FAST_QPAMDP, 0.8),
    ],
)
def test_learns_the_bandit(algo: str, steps: int, overrides: dict, fraction: float) -> None:
    agent = BASELINES[algo](BANDIT, seed=0, **overrides)
    agent.learn(total_timesteps=steps)
    mean, _ = agent.evaluate(BANDIT, 300, seed=123)
    assert mean > fraction * OPTIMAL, f"{algo} reached {mean:.3f} of {OPTIMAL}"
    assert mean > 2.5 * RANDOM
