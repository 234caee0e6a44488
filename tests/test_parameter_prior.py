"""ParameterPrior: parameters measured from a state-dependent prior, and Goal's published prior."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
from pamdp.wrappers.goal_features import (
    GoalObservationWrapper,
    goal_parameter_prior,
    scaled_goal_features,
    scaled_goal_features_with_prior,
)
from pamdp.wrappers.parameter_prior import ParameterPrior

# PamdpBandit-v0: action 0 has θ in [0, 10], action 1 θ in [-1, 1], action 2 none.


def _bandit(prior: Any) -> ParameterPrior:
    env = ParameterPrior(gym.make("PamdpBandit-v0"), prior)
    env.reset(seed=0)
    return env


def _action(theta0: float, theta1: float = 0.0) -> tuple[int, tuple[np.ndarray, ...]]:
    return 0, (np.array([theta0], np.float32), np.array([theta1], np.float32), np.zeros(0))


@pytest.mark.parametrize("centre", [-0.9, -0.3, 0.0, 0.4, 0.95])
def test_the_centre_of_the_box_executes_the_prior(centre: float) -> None:
    env = _bandit(lambda obs: np.array([centre, -centre]))
    _, params = env.action(_action(5.0, 0.0))
    assert params[0][0] == pytest.approx(5.0 + 5.0 * centre, abs=1e-5)
    assert params[1][0] == pytest.approx(-centre, abs=1e-6)


def test_a_zero_prior_is_the_identity() -> None:
    env = _bandit(lambda obs: np.zeros(2))
    for theta in (0.0, 1.7, 5.0, 9.99):
        _, params = env.action(_action(theta, -0.25))
        assert params[0][0] == pytest.approx(theta, abs=1e-4)
        assert params[1][0] == pytest.approx(-0.25, abs=1e-6)


def test_every_parameter_stays_reachable_and_the_map_is_monotone() -> None:
    centre = 0.8
    env = _bandit(lambda obs: np.array([centre, centre]))
    thetas = np.linspace(0.0, 10.0, 41)
    executed = np.array([env.action(_action(t))[1][0][0] for t in thetas])
    assert np.all(np.diff(executed) > 0)
    assert executed[0] == pytest.approx(0.0, abs=1e-3)
    assert executed[-1] == pytest.approx(10.0, abs=1e-3)
    # The agent's parameter that executes a target v: tanh(atanh(v) - atanh(c)) (normalised).
    for target in (0.5, 2.0, 7.0):
        v = target / 5.0 - 1.0
        u = np.tanh(np.arctanh(v) - np.arctanh(centre))
        assert env.action(_action(5.0 * (u + 1.0)))[1][0][0] == pytest.approx(target, abs=1e-4)


def test_the_prior_sees_the_latest_observation() -> None:
    seen: list[np.ndarray] = []

    def prior(obs: Any) -> np.ndarray:
        seen.append(np.array(obs, copy=True))
        return np.zeros(2)

    env = ParameterPrior(gym.make("PamdpBandit-v0"), prior)
    first, _ = env.reset(seed=1)
    env.action(_action(3.0))
    np.testing.assert_array_equal(seen[-1], first)

    goal = scaled_goal_features_with_prior(gym.make("Goal-v0"))
    obs, _ = goal.reset(seed=3)
    kick = (0, (np.array([20.0, 0.0]), np.array([0.0]), np.array([0.0])))
    after, *_ = goal.step(kick)
    assert not np.array_equal(after, obs)
    expected = goal_parameter_prior(after)
    _, params = goal.action(kick)
    assert params[0][0] == pytest.approx(20.0 + 20.0 * expected[0], abs=1e-4)


def test_goal_prior_is_the_hand_written_rule_in_native_units() -> None:
    """kick-to x = 2.5 + ball x + 1.25·dx (dx: the keeper-to-ball direction), shoot ±6.01."""
    env = scaled_goal_features_with_prior(gym.make("Goal-v0"))
    features = GoalObservationWrapper(gym.make("Goal-v0"))
    centre = (np.array([20.0, 0.0]), np.array([0.0]), np.array([0.0]))
    for seed in range(5):
        env.reset(seed=seed)
        state, _ = features.reset(seed=seed)
        ball_x, direction_x = float(state[10]), float(state[14])
        kick = env.action((0, centre))[1][0]
        assert kick[0] == pytest.approx(2.5 + ball_x + 1.25 * direction_x, abs=1e-4)
        assert env.action((1, centre))[1][1][0] == pytest.approx(6.01, abs=1e-4)
        assert env.action((2, centre))[1][2][0] == pytest.approx(-6.01, abs=1e-4)


@pytest.mark.parametrize("algo", ["pdqn", "mpdqn"])
def test_goal_prior_is_what_the_baselines_pass_through_layer_adds(algo: str) -> None:
    import torch

    from pamdp.baselines import published_hyperparameters
    from pamdp.baselines.common import passthrough_layer

    published = published_hyperparameters(algo, "Goal-v0")
    layer = passthrough_layer(
        17, 4, published["initial_parameter_weights"], published["initial_parameter_bias"]
    )
    env = scaled_goal_features(gym.make("Goal-v0"))
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        with torch.no_grad():
            added = layer(torch.as_tensor(obs)).numpy()
        np.testing.assert_allclose(goal_parameter_prior(obs), added, atol=1e-5)


def test_step_before_reset_is_refused() -> None:
    env = ParameterPrior(gym.make("PamdpBandit-v0"), lambda obs: np.zeros(2))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_action(5.0))


def test_a_prior_of_the_wrong_size_is_refused() -> None:
    env = _bandit(lambda obs: np.zeros(3))
    with pytest.raises(ValueError, match="3 values; the environment has 2 parameters"):
        env.step(_action(5.0))


@pytest.mark.parametrize("source", ["agent", "prior"])
def test_non_finite_parameters_are_refused(source: str) -> None:
    nan = np.nan if source == "prior" else 0.0
    env = _bandit(lambda obs: np.array([nan, 0.0]))
    action = _action(np.nan if source == "agent" else 5.0)
    with pytest.raises(ValueError, match=f"ParameterPrior's {source} produced non-finite"):
        env.step(action)


def test_an_action_without_parameters_ignores_the_prior() -> None:
    env = _bandit(lambda obs: np.array([np.nan, np.nan]))
    action = (2, (np.array([np.nan]), np.array([np.nan]), np.zeros(0)))
    assert env.action(action)[0] == 2
    env.step(action)  # neither the prior's nor the agent's NaNs belong to action 2


def test_other_action_spaces_are_refused() -> None:
    with pytest.raises(TypeError, match="Discrete"):
        ParameterPrior(gym.make("CartPole-v1"), lambda obs: np.zeros(0))
