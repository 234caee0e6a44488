"""Navigation-v0: the dynamics, rewards and errors (the contract: test_env_contract.py)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
from pamdp.envs.navigation import NavigationEnv

NO_PARAMS = np.zeros(0, np.float32)


def move(direction: float, speed: float) -> tuple:
    return 0, (np.array([direction, speed], np.float32), NO_PARAMS)


ACT = (1, (np.zeros(2, np.float32), NO_PARAMS))


def walk_to_the_target(env: NavigationEnv) -> tuple[float, dict, int]:
    """The straight-line controller: head for the target, act once within the radius."""
    total, steps = 0.0, 0
    while True:
        offset = env._target - env._agent
        distance = float(np.linalg.norm(offset))
        if distance <= env.radius:
            action = ACT
        else:
            action = move(math.atan2(offset[1], offset[0]) / math.pi, min(1.0, distance / 0.2))
        _, reward, terminated, truncated, info = env.step(action)
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            return total, info, steps


@pytest.mark.parametrize("seed", range(5))
def test_walking_straight_to_the_target_and_acting_succeeds(seed: int) -> None:
    env = NavigationEnv()
    env.reset(seed=seed)
    start = float(np.linalg.norm(env._target - env._agent))
    assert start >= env.min_start_distance
    total, info, steps = walk_to_the_target(env)
    assert info == {"is_success": True, "time_limit": False}
    # The walk earns the distance it covers (all but at most the radius), then 1 for acting.
    assert start - env.radius + 1 <= total + 1e-9 <= start + 1 + 1e-9
    assert steps <= math.ceil(start / env.max_step) + 1


def test_a_move_earns_the_decrease_in_distance_and_stops_at_the_edge() -> None:
    env = NavigationEnv()
    env.reset(seed=0)
    env._agent, env._target = np.array([0.9, 0.0]), np.array([-0.5, 0.0])
    obs, reward, terminated, truncated, info = env.step(move(0.0, 1.0))  # east, full speed
    assert env._agent.tolist() == [1.0, 0.0]  # clipped to the square
    assert reward == pytest.approx(-0.1)
    assert not terminated and not truncated and info == {"is_success": False, "time_limit": False}
    assert obs.tolist() == pytest.approx([1.0, 0.0, -0.5, 0.0, -1.5, 0.0, 1.5])
    _, reward, *_ = env.step(move(1.0, 0.5))  # west (angle π), half speed
    assert env._agent.tolist() == pytest.approx([0.9, 0.0]) and reward == pytest.approx(0.1)


def test_acting_far_from_the_target_costs_and_goes_on() -> None:
    env = NavigationEnv()
    env.reset(seed=1)
    _, reward, terminated, truncated, info = env.step(ACT)
    assert reward == env.act_penalty and not terminated and not truncated
    assert info["is_success"] is False


def test_the_episode_is_truncated_at_max_steps() -> None:
    env = gym.make("Navigation-v0", max_steps=3)
    env.reset(seed=0)
    ends = [env.step(move(0.0, 0.0))[2:4] for _ in range(3)]
    assert ends == [(False, False), (False, False), (False, True)]
    with pytest.raises(gym.error.ResetNeeded):
        env.step(ACT)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_chosen_parameter_is_refused(bad: float) -> None:
    env = NavigationEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"parameter of action 0 \(move\) must be finite"):
        env.step(move(bad, 0.5))


@pytest.mark.parametrize(
    ("action", "error", "message"),
    [
        ((0, (np.zeros(3), NO_PARAMS)), ValueError, r"must have shape \(2,\)"),
        ((0, (np.zeros(2),)), ValueError, "Expected 2 parameter arrays"),
        ((2, (np.zeros(2), NO_PARAMS)), ValueError, "k"),
        ((0, (["a", "b"], NO_PARAMS)), TypeError, "must be two real numbers"),
    ],
)
def test_malformed_actions_are_refused(action, error, message) -> None:
    env = NavigationEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=message):
        env.step(action)


@pytest.mark.parametrize("max_steps", [0, -1, 2.5, True])
def test_a_bad_time_limit_is_refused(max_steps) -> None:
    with pytest.raises(ValueError, match="max_steps must be a positive integer"):
        NavigationEnv(max_steps=max_steps)


def test_it_does_not_render() -> None:
    with pytest.raises(TypeError, match="does not render"):
        NavigationEnv(render_mode="rgb_array")
