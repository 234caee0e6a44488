"""LastGap-v0: jumping at once is a near miss, walking to the edge and jumping far is the goal."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
from pamdp.envs.last_gap import CLEARING_JUMP, LastGapEnv

WALK, JUMP = 0, 1


def act(k: int, value: float) -> tuple:
    params = [np.zeros(1, np.float32), np.zeros(1, np.float32)]
    params[k] = np.array([value], np.float32)
    return k, tuple(params)


def episode(env: LastGapEnv, seed: int, *actions: tuple) -> tuple[float, list[tuple]]:
    """The return and the ``(terminated, truncated, info)`` of every step of ``actions``."""
    env.reset(seed=seed)
    total, ends = 0.0, []
    for action in actions:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        ends.append((terminated, truncated, info))
    return total, ends


@pytest.mark.parametrize("seed", range(5))
def test_the_near_miss_pays_less_than_walking_to_the_edge_and_jumping_far(seed: int) -> None:
    env = LastGapEnv()
    near_miss, ends = episode(env, seed, act(JUMP, 1.0))
    assert near_miss == pytest.approx(0.9)
    assert ends == [(True, False, {"is_success": False, "fell": True})]
    goal, ends = episode(env, seed, act(WALK, 0.0), act(JUMP, CLEARING_JUMP))
    assert goal == pytest.approx(1.0) and goal > near_miss
    assert ends[0] == (False, False, {"is_success": False, "fell": False})
    assert ends[1] == (True, False, {"is_success": True, "fell": False})


@pytest.mark.parametrize("d", [0.0, 0.5, 0.79])
def test_a_short_jump_from_the_edge_falls_and_pays_less_than_the_near_miss(d: float) -> None:
    env = LastGapEnv()
    total, ends = episode(env, 0, act(WALK, 1.0), act(JUMP, d))
    assert total == pytest.approx(0.2)
    assert ends[-1] == (True, False, {"is_success": False, "fell": True})
    near_miss, _ = episode(env, 0, act(JUMP, d))
    assert near_miss == pytest.approx(0.6 + 0.3 * d) and near_miss > total


def test_the_walk_reaches_the_edge_whatever_its_speed_and_walks_off_it_from_there() -> None:
    env = LastGapEnv()
    for speed in (0.0, 0.4, 1.0):
        env.reset(seed=3)
        obs, reward, terminated, _, _ = env.step(act(WALK, speed))
        assert obs.tolist() == [0.0] and reward == pytest.approx(0.2) and not terminated
    _, ends = episode(env, 3, act(WALK, 0.5), act(WALK, 0.5))
    assert ends[-1] == (True, False, {"is_success": False, "fell": True})


def test_the_observation_is_the_distance_to_the_edge() -> None:
    env = LastGapEnv()
    starts = [env.reset(seed=seed)[0] for seed in range(50)]
    assert all(s.shape == (1,) and s.dtype == np.float32 and 0.05 <= s[0] <= 0.3 for s in starts)
    assert len({float(s[0]) for s in starts}) == 50
    assert env.reset(seed=7)[0].tolist() == env.reset(seed=7)[0].tolist()


def test_parameters_out_of_their_box_are_clipped() -> None:
    env = LastGapEnv()
    assert episode(env, 0, act(JUMP, 5.0))[0] == pytest.approx(0.9)
    assert episode(env, 0, act(WALK, -1.0), act(JUMP, 2.0))[0] == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [math.nan, -math.inf])
def test_a_non_finite_chosen_parameter_is_refused(bad: float) -> None:
    env = LastGapEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"parameter of action 1 \(jump\) must be finite"):
        env.step(act(JUMP, bad))


def test_the_episode_ends_by_its_second_step() -> None:
    env = gym.make("LastGap-v0")
    env.reset(seed=0)
    env.step(act(WALK, 0.0))
    assert env.step(act(JUMP, 0.9))[2]
    with pytest.raises(gym.error.ResetNeeded):
        env.step(act(JUMP, 0.9))


@pytest.mark.parametrize("seed", range(20))
def test_observations_stay_in_their_box(seed: int) -> None:
    env = LastGapEnv()
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    while True:
        assert env.observation_space.contains(obs), obs
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            assert env.observation_space.contains(obs), obs
            break
