"""LastGap-v0: the near-miss policy falls into the last gap, a run-up clears it."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
from pamdp.envs.last_gap import LENGTH, PLATFORMS, LastGapEnv


def walk(d: float) -> tuple:
    return 0, (np.array([d], np.float32), np.zeros(1, np.float32))


def jump(d: float) -> tuple:
    return 1, (np.zeros(1, np.float32), np.array([d], np.float32))


def play(env: LastGapEnv, policy) -> tuple[float, dict, int]:
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(policy(env))
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            return total, info, steps


def always_jump(env: LastGapEnv) -> tuple:
    return jump(env.max_jump)


def run_up(env: LastGapEnv) -> tuple:
    """Jump, except on the third platform: walk to its last 0.05 first."""
    platform = env._platform(env._x)
    edge = PLATFORMS[platform][1] - env._x
    return walk(edge - 0.05) if platform == 2 and edge > 0.1 else jump(env.max_jump)


@pytest.mark.parametrize("seed", range(5))
def test_jumping_at_once_falls_into_the_last_gap_and_a_run_up_clears_it(seed: int) -> None:
    env = LastGapEnv()
    start = env.reset(seed=seed)[0][0] * LENGTH
    near_miss, info, steps = play(env, always_jump)
    assert info == {"is_success": False, "fell": True} and steps == 3
    assert near_miss == pytest.approx(3 * env.max_jump / LENGTH)  # 0.75: three jumps, then down
    env.reset(seed=seed)
    total, info, steps = play(env, run_up)
    assert info == {"is_success": True, "fell": False} and steps == 4
    assert total == pytest.approx(1 - start / LENGTH) and total >= 0.9 > near_miss


def test_walking_off_a_platform_falls_and_walking_nowhere_times_out() -> None:
    env = LastGapEnv()
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(walk(0.6))  # from x <= 0.3 past the end at 0.6
    assert terminated and info["fell"] and reward > 0
    env.reset(seed=0)
    ends = [env.step(walk(0.0))[2:4] for _ in range(env.max_steps)]
    assert ends[-1] == (False, True) and not any(t or u for t, u in ends[:-1])
    with pytest.raises(gym.error.ResetNeeded):
        env.step(walk(0.0))


def test_the_observation_is_position_edge_and_next_gap() -> None:
    env = LastGapEnv()
    env.reset(seed=0)
    env._x = 1.9
    assert env._observation().tolist() == pytest.approx([1.9 / LENGTH, 0.3, 0.7])


@pytest.mark.parametrize("bad", [math.nan, -math.inf])
def test_a_non_finite_chosen_parameter_is_refused(bad: float) -> None:
    env = LastGapEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"parameter of action 1 \(jump\) must be finite"):
        env.step(jump(bad))


@pytest.mark.parametrize("seed", range(20))
def test_observations_stay_in_their_box(seed: int) -> None:
    env = LastGapEnv()
    obs, _ = env.reset(seed=seed)
    sample = env.action_space.sample
    env.action_space.seed(seed)
    while True:
        assert env.observation_space.contains(obs), obs
        obs, _, terminated, truncated, _ = env.step(sample())
        if terminated or truncated:
            assert env.observation_space.contains(obs), obs
            break
