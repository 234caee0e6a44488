"""The contract every pamdp environment keeps: Gymnasium's (``check_env``, rendering, seeding),
the same ``info`` keys with the same meaning, the same errors for a step outside an episode, and
the same reading of actions: ``k``, scalar parameters, the nested forms, clipping and unused
parameters (README, "Environments"). Each environment's own file tests its dynamics."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import pamdp  # noqa: F401  (registers the environments)

ENV_IDS = (
    "Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0", "PamdpBandit-v0", "Navigation-v0",
    "LastGap-v0",
)
#: The environments that truncate at a time limit; the ports of the original domains end
#: (terminate) on their time-out step, as the originals did.
TRUNCATING = ("Navigation-v0",)
#: The info keys of each environment: (at reset, on every step).
INFO_KEYS = {
    "Platform-v0": ({"frames"}, {"frames", "is_success"}),
    "Goal-v0": ({"frames", "steps"}, {"frames", "steps", "is_success", "time_limit"}),
    "Moving-v0": (set(), {"is_success", "time_limit", "out_of_field"}),
    "Sliding-v0": (set(), {"is_success", "time_limit", "out_of_field"}),
    "PamdpBandit-v0": (set(), set()),
    "Navigation-v0": (set(), {"is_success", "time_limit"}),
    "LastGap-v0": (set(), {"is_success", "fell"}),
}
BOOL_KEYS = ("is_success", "time_limit", "out_of_field", "fell")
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
        if terminated or truncated:
            assert not truncated or env.spec.id in TRUNCATING, "the ports never truncate"
            return infos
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
    indices = re.escape("{" + ", ".join(map(str, range(env.action_space[0].n))) + "}")
    with pytest.raises(TypeError, match=rf"k must be an int in {indices}; got .* of type bool"):
        env.step((k, parameters))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_k_is_an_integer_in_range(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    _, parameters = sampler(env)()
    n = env.action_space[0].n
    indices = re.escape("{" + ", ".join(map(str, range(n))) + "}")
    with pytest.raises(TypeError, match=rf"k must be an int in {indices}; got 1.0 of type float"):
        env.step((1.0, parameters))
    with pytest.raises(ValueError, match=rf"k must be in \{{0: .*, {n - 1}: .*\}}; got {n}\."):
        env.step((n, parameters))
    env.step((np.int64(1), parameters))  # NumPy integers are integers


def scalarised(parameters: tuple) -> tuple:
    """``parameters`` with every shape-(1,) array replaced by a Python float."""
    return tuple(float(p[0]) if np.shape(p) == (1,) else p for p in parameters)


@pytest.mark.parametrize("env_id", [e for e in ENV_IDS if e != "Navigation-v0"])  # none (1,)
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


# ---------------------------------------------------------------- what every port shares

#: The environments that render (the bandit has no render modes) and their frame shapes.
FRAME_SHAPES = {
    "Platform-v0": (300, 1035, 3),
    "Goal-v0": (600, 448, 3),
    "Moving-v0": (400, 400, 3),
    "Sliding-v0": (400, 400, 3),
}
#: The ports clip parameters into their boxes; the bandit reads them as given.
CLIPPING_IDS = (
    "Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0", "Navigation-v0", "LastGap-v0"
)
# The parameter Boxes are the original's bounds, not [-1, 1]; check_env says so.
IGNORE_BOX_WARNING = pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")


def transitions(env: gym.Env, actions: list[Any], seed: int) -> list[tuple]:
    """Reset with ``seed`` and play ``actions`` until the episode ends: the observation bytes,
    reward and end flags of every step."""
    obs, _ = env.reset(seed=seed)
    played = [(obs.tobytes(), 0.0, False, False)]
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        played.append((obs.tobytes(), reward, terminated, truncated))
        if terminated or truncated:
            break
    return played


def sampled_actions(env_id: str, n: int = 8, seed: int = 0) -> list[tuple]:
    """``n`` seeded random actions of ``env_id``, parameters as float32 arrays."""
    return [sampler(gym.make(env_id), seed)() for _ in range(n)]


def with_parameters(action: tuple, change: Any) -> tuple:
    """``action`` with every parameter array ``p`` of box ``j`` replaced by ``change(j, p)``."""
    k, parameters = action
    return k, tuple(change(j, p) for j, p in enumerate(parameters))


@IGNORE_BOX_WARNING
@pytest.mark.filterwarnings("ignore:.*different from the unwrapped version")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes(env_id: str) -> None:
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    check_env(gym.make(env_id), skip_render_check=True)


@IGNORE_BOX_WARNING
@pytest.mark.usefixtures("headless_sdl")
@pytest.mark.parametrize("env_id", FRAME_SHAPES)
def test_check_env_with_rgb_array_rendering(env_id: str) -> None:
    check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)


@pytest.mark.usefixtures("headless_sdl")
@pytest.mark.parametrize("env_id", FRAME_SHAPES)
def test_rgb_array_frames_show_the_state(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    assert isinstance(before, np.ndarray)
    assert before.shape == FRAME_SHAPES[env_id] and before.dtype == np.uint8
    for action in sampled_actions(env_id, 3):
        if env.step(action)[2]:
            break
    after = env.render()
    assert after.shape == before.shape and after.dtype == np.uint8
    assert not np.array_equal(before, after)
    env.close()


@pytest.mark.usefixtures("headless_sdl")
@pytest.mark.parametrize("env_id", FRAME_SHAPES)
def test_human_rendering_shows_without_changing_the_transitions(env_id: str) -> None:
    # One short step (action 0, parameters at their lower bounds): the window shows every
    # simulated frame in real time.
    actions = [(0, tuple(box.low for box in gym.make(env_id).action_space[1]))]
    human = gym.make(env_id, render_mode="human")
    shown = transitions(human, actions, seed=0)
    assert human.render() is None  # the window is drawn in step and reset
    human.close()
    assert shown == transitions(gym.make(env_id), actions, seed=0)


def as_lists(action: tuple) -> tuple:
    return np.int64(action[0]), [p.astype(np.float64).tolist() for p in action[1]]


def as_tuples(action: tuple) -> tuple:
    return int(action[0]), tuple(tuple(float(x) for x in p) for p in action[1])


def as_list_pair(action: tuple) -> list:
    return [np.array(action[0]), tuple(p.astype(np.float64) for p in action[1])]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_nested_action_forms_agree(env_id: str) -> None:
    """Float32 arrays, float64 lists, tuples of floats and NumPy integer ``k`` act the same
    (each port's own layouts: test_platform.py and test_moving.py)."""
    actions = sampled_actions(env_id, 6, seed=1)
    expected = transitions(gym.make(env_id).unwrapped, actions, seed=11)
    assert len(expected) > 1
    for form in (as_lists, as_tuples, as_list_pair):
        got = transitions(gym.make(env_id).unwrapped, [form(a) for a in actions], seed=11)
        assert got == expected, form.__name__


@pytest.mark.parametrize("env_id", CLIPPING_IDS)
@pytest.mark.parametrize(("side", "offset"), [("high", 50.0), ("low", -50.0)])
def test_parameters_are_clipped_to_their_bounds(env_id: str, side: str, offset: float) -> None:
    bounds = [getattr(box, side) for box in gym.make(env_id).action_space[1]]
    actions = sampled_actions(env_id, 6, seed=2)
    at_bound = [(k, tuple(b.copy() for b in bounds)) for k, _ in actions]
    beyond = [(k, tuple(b + np.float32(offset) for b in bounds)) for k, _ in actions]
    expected = transitions(gym.make(env_id).unwrapped, at_bound, seed=5)
    assert transitions(gym.make(env_id).unwrapped, beyond, seed=5) == expected


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_non_finite_unused_parameters_are_ignored(env_id: str) -> None:
    """NaN and ±inf in the parameters of the actions not chosen: the same transitions as with
    finite fillers (a chosen non-finite parameter raises: each environment's tests)."""
    actions = sampled_actions(env_id, 6, seed=3)

    def filled(value: float) -> list[tuple]:
        def fill(action: tuple) -> tuple:
            k = action[0]
            return with_parameters(action, lambda j, p: p if j == k else np.full_like(p, value))

        return [fill(a) for a in actions]

    expected = transitions(gym.make(env_id).unwrapped, actions, seed=4)
    assert transitions(gym.make(env_id).unwrapped, filled(0.0), seed=4) == expected
    for value in (math.nan, math.inf, -math.inf):
        assert transitions(gym.make(env_id).unwrapped, filled(value), seed=4) == expected, value


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_trajectory_and_different_seeds_differ(env_id: str) -> None:
    actions = sampled_actions(env_id, 8, seed=4)
    env = gym.make(env_id)
    first = transitions(env, actions, seed=7)
    assert transitions(env, actions, seed=7) == first
    assert transitions(gym.make(env_id), actions, seed=7) == first
    assert transitions(env, actions, seed=8) != first


@pytest.mark.slow
def test_pygame_is_not_imported_without_a_render_mode() -> None:
    code = (
        "import sys, pamdp, gymnasium as gym\n"
        f"for env_id in {ENV_IDS!r}:\n"
        "    e = gym.make(env_id); e.reset(seed=0); e.step(e.action_space.sample()); e.close()\n"
        "assert 'pygame' not in sys.modules, 'pygame was imported'\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert result.returncode == 0, result.stderr
