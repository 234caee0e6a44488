"""The contract every pamdp environment keeps: the same ``info`` keys with the same meaning,
the same errors for a step outside an episode, and the same reading of ``k`` and scalar
parameters (README, "Environments")."""

from __future__ import annotations

import re
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import pamdp  # noqa: F401  (registers the environments)

ENV_IDS = ("Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0", "PamdpBandit-v0")
#: The info keys of each environment: (at reset, on every step).
INFO_KEYS = {
    "Platform-v0": ({"frames"}, {"frames", "is_success"}),
    "Goal-v0": ({"frames", "steps"}, {"frames", "steps", "is_success", "time_limit"}),
    "Moving-v0": (set(), {"is_success", "time_limit", "out_of_field"}),
    "Sliding-v0": (set(), {"is_success", "time_limit", "out_of_field"}),
    "PamdpBandit-v0": (set(), set()),
}
BOOL_KEYS = ("is_success", "time_limit", "out_of_field")
# Observations may leave the declared box in Goal (see GoalEnv); the passive checker says so.
pytestmark = pytest.mark.filterwarnings("ignore:.*is not within the observation space")


def sampler(env: gym.Env, seed: int = 0) -> Any:
    """A function returning seeded random actions of ``env``'s action space."""
    space = env.action_space
    space.seed(seed)
    return space.sample


def play_to_the_end(env: gym.Env, seed: int = 0, max_steps: int = 10_000) -> list[dict]:
    """Reset with ``seed`` and take random actions until the episode terminates; the infos."""
    _, info = env.reset(seed=seed)
    sample = sampler(env, seed)
    infos = [info]
    for _ in range(max_steps):
        _, _, terminated, truncated, info = env.step(sample())
        infos.append(info)
        if terminated:
            return infos
        assert not truncated, "the core environments never truncate"
    raise AssertionError(f"no episode end within {max_steps} random steps")


def before_reset(env_id: str) -> str:
    return re.escape(f"{env_id}: step() was called before reset(); call reset() first.")


def after_end(env_id: str) -> str:
    return re.escape(
        f"{env_id}: step() was called after the episode ended (terminated=True); call reset() "
        "to start a new episode."
    )


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_before_the_first_reset_raises_reset_needed(env_id: str) -> None:
    core = gym.make(env_id).unwrapped
    with pytest.raises(ResetNeeded, match=f"^{before_reset(env_id)}$"):
        core.step(sampler(core)())
    with pytest.raises(ResetNeeded):  # gym.make's OrderEnforcing says so first
        gym.make(env_id).step(sampler(core)())


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_after_the_episode_ended_raises_reset_needed(env_id: str) -> None:
    env = gym.make(env_id)
    core = env.unwrapped
    for seed in (0, 1):
        play_to_the_end(core, seed)
        with pytest.raises(ResetNeeded, match=f"^{after_end(env_id)}$"):
            core.step(sampler(core)())
        with pytest.raises(ResetNeeded, match=f"^{after_end(env_id)}$"):
            core.step(sampler(core)())  # still refused: nothing was simulated
    env.reset(seed=2)
    env.step(sampler(env)())  # a reset starts a new episode


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("k", [True, False, np.bool_(True)], ids=["True", "False", "np.True_"])
def test_a_bool_k_is_refused(env_id: str, k: Any) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    _, parameters = sampler(env)()
    with pytest.raises(TypeError, match=r"k must be an int in \{0, 1, 2\}; got .* of type bool"):
        env.step((k, parameters))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_k_is_an_integer_in_range(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    _, parameters = sampler(env)()
    with pytest.raises(TypeError, match=r"k must be an int in \{0, 1, 2\}; got 1.0 of type float"):
        env.step((1.0, parameters))
    with pytest.raises(ValueError, match=r"k must be in \{0: .*, 2: .*\}; got 3\."):
        env.step((3, parameters))
    env.step((np.int64(1), parameters))  # NumPy integers are integers


def scalarised(parameters: tuple) -> tuple:
    """``parameters`` with every shape-(1,) array replaced by a Python float."""
    return tuple(float(p[0]) if np.shape(p) == (1,) else p for p in parameters)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_scalar_parameters_act_like_shape_1_arrays(env_id: str) -> None:
    sample = sampler(gym.make(env_id), seed=3)
    actions = [sample() for _ in range(6)]
    assert any(np.shape(p) == (1,) for _, parameters in actions for p in parameters)

    def run(scalars: bool) -> list[tuple]:
        env = gym.make(env_id).unwrapped
        env.reset(seed=4)
        transitions = []
        for k, parameters in actions:
            step = env.step((k, scalarised(parameters) if scalars else parameters))
            transitions.append((step[0].tobytes(), *step[1:4]))
            if step[2]:
                break
        return transitions

    assert run(scalars=True) == run(scalars=False)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_keys_and_types(env_id: str) -> None:
    reset_keys, step_keys = INFO_KEYS[env_id]
    env = gym.make(env_id)
    for seed in range(12):
        infos = play_to_the_end(env.unwrapped, seed)
        assert set(infos[0]) == reset_keys
        if "frames" in reset_keys:
            assert infos[0]["frames"] == 0
        for info in infos[1:]:
            assert set(info) == step_keys, info
            for key in BOOL_KEYS:
                if key in info:
                    assert type(info[key]) is bool, (key, info)
            if "frames" in info:
                assert type(info["frames"]) is int and info["frames"] >= 0
                assert info.get("steps", info["frames"]) == info["frames"]  # Goal's alias
            # Success and the time limit are reasons to end, so only the last step has them.
            if info is not infos[-1]:
                assert not any(info.get(key) for key in BOOL_KEYS), info
    # The steps that set is_success and time_limit: test_platform.py, test_goal.py (the
    # traces, test_time_limit_step_is_terminal_and_free) and test_moving.py (the traces,
    # test_the_201st_step_times_out_with_minus_one).


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gym_make_with_render_mode_none(env_id: str) -> None:
    env = gym.make(env_id, render_mode=None)
    assert env.render_mode is None
    env.reset(seed=0)
    env.step(sampler(env)())


@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
def test_the_bandit_refuses_a_render_mode() -> None:
    with pytest.raises(TypeError, match="PamdpBandit-v0 does not render"):
        gym.make("PamdpBandit-v0", render_mode="rgb_array")
