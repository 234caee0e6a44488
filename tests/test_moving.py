"""Tests of the Moving-v0 and Sliding-v0 ports against the original's recorded traces."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pamdp
import reference
from pamdp.envs import moving as moving_module
from pamdp.envs.moving import MovingEnv, SlidingEnv

TRACE_FILES = {"Moving-v0": "moving_traces.json", "Sliding-v0": "sliding_traces.json"}
ENV_IDS = tuple(TRACE_FILES)
CLASSES = {"Moving-v0": MovingEnv, "Sliding-v0": SlidingEnv}
OUTCOME_FLAGS = {  # the trace's outcome -> (is_success, out_of_field, time_limit) of its last step
    "success": (True, False, False),
    "out_of_field": (False, True, False),
    "time_limit": (False, False, True),
}
EMPTY = np.zeros(0, np.float32)
# The parameter Boxes are not [-1, 1] (accelerate is [0, 1]); check_env says so.
IGNORE_BOX_WARNING = pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")


def make_action(k: int, accelerate: float = 0.0, turn: float = 0.0) -> tuple:
    """A nested Moving/Sliding action with float32 parameter arrays."""
    return k, (np.array([accelerate], np.float32), np.array([turn], np.float32), EMPTY)


def trace_params() -> list[Any]:
    params = []
    for env_id, filename in TRACE_FILES.items():
        for param in reference.trace_params(filename):
            trace = param.values[0]
            params.append(pytest.param(env_id, filename, trace, id=f"{env_id}-{param.id}"))
    return params


def replay(env: gym.Env, trace: dict[str, Any], key: str = "action") -> list[dict[str, Any]]:
    """Install the trace's stub, reset, and replay the actions under ``key``, checking every
    step against the trace; return the infos."""
    core = env.unwrapped
    stub = reference.StubGenerator.from_trace(trace)
    core.np_random = stub
    obs, info = env.reset()  # no seed: a seeded reset would replace the stub
    assert core.np_random is stub
    assert info == {}
    assert stub.draws() == trace["reset_draws"] == [0, 2, 0]
    reference.assert_close(core.state_vector(), trace["reset_obs"], "reset state")
    reference.assert_float32_within_ulp(obs, trace["reset_obs"], "reset observation")
    infos, episode_return, terminated = [], 0.0, False
    for i, step in enumerate(trace["steps"]):
        where = f"step {i} of {trace['stub_name']}-{trace['name']}"
        assert not terminated, f"the port ended the episode before {where}"
        stub.reset_counts()
        obs, reward, terminated, truncated, info = env.step(step[key])
        episode_return += reward
        reference.assert_close(core.state_vector(), step["obs"], f"{where}: state")
        reference.assert_float32_within_ulp(obs, step["obs"], f"{where}: observation")
        assert isinstance(reward, float), f"{where}: reward type {type(reward)}"
        reference.assert_close(reward, step["reward"], f"{where}: reward")
        assert terminated is step["terminal"], f"{where}: terminated"
        assert truncated is False, f"{where}: truncated"
        assert stub.draws() == step["draws"] == [0, 0, 0], f"{where}: draws"
        infos.append(info)
    assert terminated, "the trace ends where the original's episode ended"
    reference.assert_close(episode_return, trace["return"], "episode return")
    return infos


@pytest.mark.parametrize(("env_id", "filename", "trace"), trace_params())
def test_replays_reference_trace(env_id: str, filename: str, trace: dict | None) -> None:
    trace = reference.require_trace(trace, filename)
    infos = replay(gym.make(env_id), trace)
    assert len(infos) == trace["n_steps"]
    for info in infos[:-1]:
        assert info == {"is_success": False, "time_limit": False, "out_of_field": False}
    last = infos[-1]
    assert (last["is_success"], last["out_of_field"], last["time_limit"]) == (
        OUTCOME_FLAGS[trace["outcome"]]
    )
    assert last["time_limit"] is (trace["n_steps"] == 201)
    if last["is_success"]:
        assert trace["steps"][-1]["reward"] == pytest.approx(0.999, abs=1e-15)


def float32_exact(trace: dict[str, Any]) -> bool:
    """Whether every parameter of the trace's actions is a float32 number."""
    values = [p for step in trace["steps"] for p in step["action_original"][1]]
    return all(float(np.float32(p)) == p for p in values)


@pytest.mark.parametrize(("env_id", "filename", "trace"), trace_params())
def test_replays_reference_trace_in_the_original_layout(
    env_id: str, filename: str, trace: dict | None
) -> None:
    """The original's shared vector ``(k, [p_accelerate, p_turn])`` given directly, and the
    nested layout through ``SharedParameters`` over the original's action space."""
    trace = reference.require_trace(trace, filename)
    replay(gym.make(env_id, action_layout="shared"), trace, key="action_original")
    adapted = pamdp.SharedParameters(
        gym.make(env_id, action_layout="shared"), action_parameters=[[0], [1], []]
    )
    assert adapted.action_space == gym.make(env_id).action_space
    if float32_exact(trace):
        replay(adapted, trace, key="action")
    # The adapter hands the environment float32 parameters (its Box's dtype): step for step it
    # equals the nested environment given the same float32 parameters.
    plain = gym.make(env_id)
    for env in (adapted, plain):
        env.unwrapped.np_random = reference.StubGenerator.from_trace(trace)
    assert adapted.reset()[0].tobytes() == plain.reset()[0].tobytes()
    for step in trace["steps"]:
        k, parameters = step["action"]
        action = (k, tuple(np.asarray(p, np.float32) for p in parameters))
        a, b = adapted.step(action), plain.step(action)
        assert a[0].tobytes() == b[0].tobytes() and a[1:] == b[1:]
        states = (env.unwrapped.state_vector().tobytes() for env in (adapted, plain))
        assert len(set(states)) == 1


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_draws_exactly_the_two_uniforms(env_id: str) -> None:
    env = CLASSES[env_id]()
    assert env._np_random is None, "__init__ must make no draw"
    stub = reference.StubGenerator(0.0, 0.25, 0.0)
    env.np_random = stub
    obs, _ = env.reset()
    (name1, (low1, high1, size1)), (name2, (low2, high2, size2)) = stub.calls
    assert (name1, name2, size1, size2) == ("uniform", "uniform", None, None)
    np.testing.assert_array_equal(low1, [-0.9, -0.9, 0.1])
    np.testing.assert_array_equal(high1, [0.9, 0.9, 0.1])
    np.testing.assert_array_equal(low2, [-1.0, -1.0, 0.0])
    np.testing.assert_array_equal(high2, [1.0, 1.0, 2 * math.pi])
    assert low1.dtype == high1.dtype == low2.dtype == high2.dtype == np.float64
    theta = 0.25 * 2 * math.pi
    expected = [-0.5, -0.5, 0.0, np.cos(theta), np.sin(theta), -0.45, -0.45]
    reference.assert_close(env.state_vector()[:7], expected, "reset state")
    assert obs[9] == 0.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_constructor_seed_seeds_the_first_reset_only(env_id: str) -> None:
    cls = CLASSES[env_id]
    seeded = cls(seed=3)
    first, _ = seeded.reset()
    assert first.tobytes() == cls().reset(seed=3)[0].tobytes()
    assert seeded.reset()[0].tobytes() != first.tobytes()
    assert cls(seed=3).reset(seed=4)[0].tobytes() == cls().reset(seed=4)[0].tobytes()


def place(env: MovingEnv, x: float, y: float, theta: float, target: tuple[float, float]) -> None:
    """White-box: put the agent at rest at (x, y) facing ``theta`` (set through a stub reset)."""
    env.np_random = reference.StubGenerator(0.0, 0.5, 0.0)
    env.reset()
    env._x, env._y, env._theta = x, y, theta
    env._cos_theta, env._sin_theta = float(np.cos(theta)), float(np.sin(theta))
    env._xt, env._yt = target
    env._d = math.sqrt((x - target[0]) ** 2 + (y - target[1]) ** 2)


def test_moving_turn_redirects_the_velocity_and_sliding_keeps_it() -> None:
    results = {}
    for cls in (MovingEnv, SlidingEnv):
        env = cls()
        place(env, 0.0, 0.0, 0.0, (0.5, 0.5))
        env.step(make_action(0, accelerate=1.0))  # speed 0.5 along +x
        x1, y1 = env._x, env._y
        assert (x1, y1) == (0.005 * 0.5, 0.0)
        obs, *_ = env.step(make_action(1, turn=1.0))  # heading +y
        results[cls] = (env._x - x1, env._y - y1, obs)
    dx, dy, obs = results[MovingEnv]
    assert dx == pytest.approx(0.0025 * np.cos(math.pi / 2)) and dy == 0.0025
    dx, dy, sliding_obs = results[SlidingEnv]
    assert (dx, dy) == (0.0025, 0.0), "Sliding keeps moving along φ after a turn"
    # Both observe the heading θ (not φ) and the unchanged speed.
    assert obs[2] == sliding_obs[2] == np.float32(0.5)
    assert sliding_obs[3] == np.float32(np.cos(math.pi / 2)) and sliding_obs[4] == 1.0


def test_sliding_accelerate_is_a_polar_vector_sum_and_break_to_rest_resets_phi() -> None:
    env = SlidingEnv()
    place(env, 0.0, 0.0, 0.0, (0.5, 0.5))
    env.step((0, ([0.6], [0.0], [])))  # s = 0.3 along 0
    env.step((1, ([0.0], [1.0], [])))  # θ = π/2, still sliding along 0
    env.step((0, ([0.8], [0.0], [])))  # add 0.4 along π/2: a 3-4-5 triangle
    assert env._s == pytest.approx(0.5, abs=1e-15)
    assert env._phi == pytest.approx(math.atan2(0.4, 0.3), abs=1e-15)
    breaks = 0
    while env._s > 0.0:
        phi = env._phi
        env.step(make_action(2))
        breaks += 1
        if env._s > 0.0:
            assert env._phi == phi, "break keeps φ while the agent still moves"
    assert breaks in (5, 6) and env._phi == env._theta


def test_turn_wraps_theta_with_a_floored_remainder() -> None:
    env = MovingEnv()
    place(env, 0.0, 0.0, 0.1, (0.5, 0.5))
    env.step(make_action(1, turn=-1.0))
    assert env._theta == (0.1 - math.pi / 2) % (2 * math.pi) > 0.0
    place(env, 0.0, 0.0, 6.0, (0.5, 0.5))
    env.step(make_action(1, turn=1.0))
    assert env._theta == (6.0 + math.pi / 2) % (2 * math.pi) < 2 * math.pi


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_success_needs_rest_inside_the_disc_and_pays_0_999(env_id: str) -> None:
    env = CLASSES[env_id]()
    place(env, 0.0, 0.0, 0.0, (0.05, 0.0))  # inside (d = 0.05), at rest
    obs, reward, terminated, _, info = env.step(make_action(1, turn=0.3))
    assert terminated and info["is_success"] and reward == (0.0 - 0.001) + 1.0
    assert obs[8] == 1.0
    place(env, 0.0, 0.0, 0.0, (0.1, 0.0))  # d = 0.1 exactly: inside for I, not for success
    obs, reward, terminated, _, info = env.step(make_action(1))
    assert not terminated and not info["is_success"] and obs[8] == 1.0 and reward == -0.001
    place(env, 0.0, 0.0, 0.0, (0.02, 0.0))  # moving through the disc is not a success
    _, _, terminated, _, info = env.step(make_action(0, accelerate=0.1))
    assert not terminated and not info["is_success"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_leaving_the_field_is_strict_and_pays_minus_one(env_id: str) -> None:
    env = CLASSES[env_id]()
    place(env, 1.0 - 0.0025, 0.0, 0.0, (-0.5, 0.0))
    _, reward, terminated, _, info = env.step(make_action(0, accelerate=1.0))  # to x = 1.0
    assert env._x == 1.0 and not terminated and reward != -1.0
    _, reward, terminated, _, info = env.step(make_action(1))  # to x = 1.0025
    assert terminated and reward == -1.0 and info["out_of_field"] and not info["time_limit"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_201st_step_times_out_with_minus_one(env_id: str) -> None:
    env = gym.make(env_id)
    env.unwrapped.np_random = reference.StubGenerator(0.0, 0.1, 0.0)  # agent outside the target
    env.reset()
    for t in range(1, 201):
        obs, reward, terminated, truncated, info = env.step(make_action(1, turn=0.1))
        assert not terminated and not truncated and reward == -0.001
        assert obs[9] == np.float32(t / 200)
    obs, reward, terminated, truncated, info = env.step(make_action(1, turn=0.1))
    assert (terminated, truncated, reward) == (True, False, -1.0)
    assert info == {"is_success": False, "time_limit": True, "out_of_field": False}
    assert obs[9] == np.float32(201 / 200)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_accepted_action_forms_agree(env_id: str) -> None:
    """Nested float32 arrays, lists, scalars, NumPy ints and the original's two layouts."""
    forms = [
        [make_action(0, accelerate=0.7), make_action(1, turn=0.2), make_action(2)],
        [(np.int64(0), [[0.7], [0.0], []]), (1, (0.0, 0.2, [])), (2, [[0.0], [0.0], []])],
        [(0, (np.float32(0.7), np.float32(0.0), EMPTY)), (1, [0.3, 0.2]), (2, [])],
        [(0, [np.float32(0.7), 0.9]), (1, np.array([0.2])), (np.int32(2), [0.5, 0.5])],
    ]
    results = []
    for actions in forms:
        env = CLASSES[env_id]()
        env.reset(seed=11)
        results.append([env.step(action)[0].tobytes() for action in actions])
    assert all(result == results[0] for result in results)


GOOD = make_action(0)[1]


@pytest.mark.parametrize(
    ("action", "error", "match"),
    [
        pytest.param(5, TypeError, r"Expected a Moving-v0 action \(k, \(p_accel", id="not-a-pair"),
        pytest.param((0, 1.0), TypeError, "Expected a Moving-v0 action", id="parameters-scalar"),
        pytest.param((0, GOOD, 1), TypeError, "Expected a Moving-v0 action", id="too-long"),
        pytest.param((3, GOOD), ValueError, r"k must be in .*got 3", id="k-too-big"),
        pytest.param((-1, GOOD), ValueError, r"k must be in .*got -1", id="k-negative"),
        pytest.param((1.0, GOOD), TypeError, r"k must be an int.*float", id="k-float"),
        pytest.param((True, GOOD), TypeError, r"k must be an int.*bool", id="k-bool"),
        pytest.param((0, []), ValueError, "got 0 parameters", id="accelerate-without-parameter"),
        pytest.param((0, [1, 2, 3, 4]), ValueError, "got 4 parameters", id="four-parameters"),
        pytest.param(
            (0, (np.zeros(2), np.zeros(1), EMPTY)),
            ValueError,
            r"action 0 \(accelerate\) must have shape \(1,\).*got shape \(2,\)",
            id="wrong-shape",
        ),
        pytest.param(
            (2, (np.zeros(1), np.zeros(1), np.zeros(1))),
            ValueError,
            r"action 2 \(break\) must have shape \(0,\)",
            id="break-with-a-parameter",
        ),
        pytest.param(
            (0, np.zeros((2, 1))), ValueError, "must be flat", id="shared-vector-not-flat"
        ),
        pytest.param(
            (1, ([0.0], ["x"], [])), TypeError, r"action 1 \(turn\) must be a real", id="nan-text"
        ),
    ],
)
def test_malformed_actions_raise(action: Any, error: type[Exception], match: str) -> None:
    env = MovingEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step(action)


@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("bad_value", [math.nan, math.inf, -math.inf])
def test_non_finite_chosen_parameter_raises_and_unused_is_ignored(k: int, bad_value: float) -> None:
    env = SlidingEnv()
    env.reset(seed=0)
    parameters = [np.zeros(1, np.float32), np.zeros(1, np.float32), EMPTY]
    parameters[k][0] = bad_value
    with pytest.raises(ValueError, match=rf"action {k} \(\w+\) must be finite"):
        env.step((k, parameters))
    # An unused non-finite parameter: the same transition as with a finite one.
    finite = SlidingEnv()
    finite.reset(seed=0)
    expected = finite.step((1 - k, [np.zeros(1, np.float32), np.zeros(1, np.float32), EMPTY]))
    got = env.step((1 - k, parameters))
    assert (got[0].tobytes(), *got[1:4]) == (expected[0].tobytes(), *expected[1:4])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observations_stay_in_the_declared_box(env_id: str) -> None:
    """Random play (accelerate-heavy, so some episodes leave the field fast) never leaves the
    declared bounds, including the last observation of an episode."""
    env = gym.make(env_id)
    space = env.observation_space
    v_max = 0.5 * 201
    reach = 1 + 0.005 * v_max
    np.testing.assert_array_equal(
        space.high,
        np.float32([reach, reach, v_max, 1, 1, 0.9, 0.9, math.sqrt(2) * (reach + 0.9), 1, 1.005]),
    )
    np.testing.assert_array_equal(
        space.low, np.float32([-reach, -reach, 0, -1, -1, -0.9, -0.9, 0, 0, 0])
    )
    rng = np.random.default_rng(0)
    outcomes = set()
    for episode in range(60):
        obs, _ = env.reset(seed=episode)
        assert obs in space
        while True:
            k = int(rng.choice(3, p=[0.5, 0.3, 0.2]))
            obs, _, terminated, _, info = env.step(make_action(k, rng.random(), rng.uniform(-1, 1)))
            assert obs.dtype == np.float32 and obs in space, obs
            if terminated:
                outcomes.add(next(key for key in info if info[key]))
                break
    assert {"out_of_field", "time_limit"} <= outcomes


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_registration_has_no_time_limit(env_id: str) -> None:
    assert gym.spec(env_id).max_episode_steps is None
    env = gym.make(env_id)
    assert not isinstance(env, gym.wrappers.TimeLimit)
    assert isinstance(env.unwrapped, CLASSES[env_id])


@IGNORE_BOX_WARNING
@pytest.mark.usefixtures("headless_sdl")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_in_the_shared_layout(env_id: str) -> None:
    check_env(gym.make(env_id, action_layout="shared").unwrapped)
    check_env(gym.make(env_id, action_layout="shared", render_mode="rgb_array").unwrapped)


@pytest.mark.usefixtures("headless_sdl")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_array_frame(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.unwrapped.np_random = reference.StubGenerator(0.0, 0.5, 0.0)
    env.reset()
    core = env.unwrapped
    core._x, core._y = -0.5, 0.25  # world (-0.5, 0.25) is column 100, row 150
    core._xt, core._yt = 0.5, -0.5  # column 300, row 300
    core._cos_theta, core._sin_theta = 0.0, 1.0  # heading up the image
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.shape == (400, 400, 3)
    assert frame.dtype == np.uint8
    assert tuple(frame[150, 100]) == moving_module.AGENT_COLOUR
    assert tuple(frame[150 - 16, 100]) == (0, 0, 0), "the heading triangle points along θ"
    assert tuple(frame[150, 100 + 16]) == (255, 255, 255)
    assert tuple(frame[300, 300]) == tuple(frame[300 + 18, 300]) == moving_module.TARGET_COLOUR
    assert tuple(frame[300 + 23, 300]) == (255, 255, 255)
    assert tuple(frame[0, 0]) == tuple(frame[399, 399]) == (255, 255, 255)
    env.step(make_action(0, accelerate=1.0))
    assert not np.array_equal(env.render(), frame)
    env.close()


def test_constructor_arguments() -> None:
    env = gym.make("Moving-v0", max_step=10, max_acceleration=1.0)
    assert env.observation_space.high[2] == 11.0
    assert env.observation_space.high[9] == np.float32(1.1)
    with pytest.raises(ValueError, match="max_step must be a positive int"):
        MovingEnv(max_step=0)
    with pytest.raises(ValueError, match="penalty must be a finite number"):
        MovingEnv(penalty=math.nan)
    with pytest.raises(ValueError, match="action_layout must be one of"):
        MovingEnv(action_layout="flat")


@pytest.mark.parametrize(("group", "env_id"), [("moving", "Moving-v0"), ("sliding", "Sliding-v0")])
@pytest.mark.parametrize("algo", ["hybrid", "mpdqn"])
def test_the_config_group_entries_compose(group: str, env_id: str, algo: str) -> None:
    from hydra import compose, initialize_config_dir

    from pamdp.experiments import train

    with initialize_config_dir(str(train.CONFIG_DIR), version_base="1.3"):
        cfg = compose("train", overrides=[f"env={group}", f"algo={algo}"])  # preset=tuned
    cfg = train.apply_preset(cfg)
    train.check_config(cfg)
    assert cfg.env.id == env_id
    if algo == "hybrid":  # the preset's pair, in the agent's frame
        assert (cfg.discrete.name, cfg.continuous.name) == ("ppo", "ppo")
        assert cfg.env.wrapper == "pamdp.wrappers.target_frame:TargetFrameObservation"
    else:  # baselines observe the environment as published
        assert cfg.env.wrapper is None


@pytest.mark.slow
@pytest.mark.parametrize(("group", "algo"), [("moving", "hybrid"), ("sliding", "mpdqn")])
def test_pamdp_train_runs_on_them_and_pamdp_enjoy_records_them(
    group: str, algo: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    args = [f"env={group}", f"algo={algo}", "preset=none", "total_timesteps=300",
            "eval_freq=150", "n_eval_episodes=2", "torch_threads=1", f"hydra.run.dir={run_dir}"]
    if algo == "hybrid":
        args += ["discrete=dqn", "continuous=sac"]
    result = subprocess.run(
        [sys.executable, "-m", "pamdp.cli", "train", *args],
        cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished"
    assert summary["env"] == {"moving": "Moving-v0", "sliding": "Sliding-v0"}[group]
    assert summary["total_timesteps"] >= 300

    pytest.importorskip("pygame")
    iio = pytest.importorskip("imageio.v3")
    from pamdp.experiments import enjoy

    gif = tmp_path / f"{group}.gif"
    assert enjoy.main([str(run_dir), "--episodes", "1", "--record", str(gif)]) == 0
    out = capsys.readouterr().out
    recorded = re.search(rf"Recorded (\d+) frames to {re.escape(str(gif))}", out)
    assert recorded and int(recorded[1]) >= 2  # the reset frame and one per step
    # (the GIF writer merges identical consecutive frames, so fewer may be read back)
    assert iio.imread(gif).shape[1:3] == (400, 400)


@pytest.mark.parametrize("env_id", ["Moving-v0", "Sliding-v0"])
def test_target_frame_observation_faces_the_target_in_one_turn(env_id: str) -> None:
    from pamdp.wrappers.target_frame import TargetFrameObservation

    env = TargetFrameObservation(gym.make(env_id))
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        assert obs.shape == (15,) and obs in env.observation_space
        x, y, _, cos_heading, sin_heading, target_x, target_y, distance = obs[:8]
        forward, left, bearing = obs[10:13].astype(np.float64)
        assert obs[13] == obs[14] == 0.0  # at rest
        assert math.hypot(forward, left) == pytest.approx(distance, abs=1e-5)
        heading = math.atan2(sin_heading, cos_heading)
        toward = math.atan2(target_y - y, target_x - x)
        turn = math.remainder(toward - heading, 2 * math.pi)
        assert bearing * math.pi == pytest.approx(turn, abs=1e-5)
        if abs(bearing) <= 0.5:  # one TURN with parameter 2·bearing leaves the target dead ahead
            obs, *_ = env.step((1, (np.zeros(1), np.array([2 * bearing]), np.zeros(0))))
            assert obs[12] == pytest.approx(0.0, abs=1e-4)
            assert obs[11] == pytest.approx(0.0, abs=1e-4) and obs[10] > 0


@pytest.mark.parametrize(("env_id", "sideways"), [("Moving-v0", False), ("Sliding-v0", True)])
def test_target_frame_observation_shows_the_velocity_the_heading_hides(
    env_id: str, sideways: bool
) -> None:
    from pamdp.wrappers.target_frame import TargetFrameObservation

    env = TargetFrameObservation(gym.make(env_id))
    env.reset(seed=3)
    none, one = np.zeros(0), np.ones(1)
    obs, *_ = env.step((0, (0.8 * one, 0 * one, none)))  # accelerate to s = 0.4
    assert obs[13] == pytest.approx(0.4, rel=1e-3) and obs[14] == pytest.approx(0.0, abs=1e-3)
    obs, *_ = env.step((1, (0 * one, 1 * one, none)))  # turn left by a quarter turn
    speed = float(obs[2])
    assert math.hypot(obs[13], obs[14]) == pytest.approx(speed, rel=1e-3)
    if sideways:  # the momentum keeps its direction: it now points to the agent's right
        assert obs[13] == pytest.approx(0.0, abs=1e-3) and obs[14] == pytest.approx(-0.4, rel=1e-3)
    else:  # the velocity turned with the heading
        assert obs[13] == pytest.approx(0.4, rel=1e-3) and obs[14] == pytest.approx(0.0, abs=1e-3)
    obs, _ = env.reset(seed=4)
    assert obs[13] == obs[14] == 0.0  # a new episode does not difference across the reset


def test_target_frame_observation_refuses_another_observation() -> None:
    from pamdp.wrappers.target_frame import TargetFrameObservation

    with pytest.raises(TypeError, match="10-dimensional observation"):
        TargetFrameObservation(gym.make("Platform-v0"))


@pytest.mark.parametrize("env_id", ["Moving-v0", "Sliding-v0"])
def test_the_agent_frame_is_enough_to_solve_them(env_id: str) -> None:
    """The hand-written controller of benchmarks/moving_controller.py, reading only the wrapped
    observation, stops inside the target in nearly every episode."""
    import importlib.util

    from pamdp.wrappers.target_frame import TargetFrameObservation

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "moving_controller.py"
    spec = importlib.util.spec_from_file_location("moving_controller", path)
    assert spec is not None and spec.loader is not None
    controller = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(controller)
    env = TargetFrameObservation(gym.make(env_id))
    successes = []
    for seed in range(50):
        obs, _ = env.reset(seed=seed)
        done, info = False, {}
        while not done:
            obs, _, terminated, truncated, info = env.step(controller.act(obs))
            done = terminated or truncated
        successes.append(info["is_success"])
    assert np.mean(successes) >= 0.9
