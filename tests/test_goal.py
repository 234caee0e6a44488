"""Tests of the Robot Soccer Goal port against the original's recorded traces and statistics."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
import reference
from pamdp.envs import goal as goal_module
from pamdp.envs.goal import GoalEnv, goal_distance
from pamdp.wrappers.goal_features import GoalObservationWrapper

TRACE_FILE = "goal_traces.json"
STATS_FILE = "reference_stats.json"
N_STAT_EPISODES = 5000

# The parameter Boxes are not [-1, 1] (they are the original's bounds); check_env says so.
IGNORE_BOX_WARNING = pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")
# Observations may leave the declared box (see GoalEnv); the passive checker says so.
IGNORE_OBS_WARNING = pytest.mark.filterwarnings("ignore:.*is not within the observation space")


def make_action(k: int, x: float = 0.0, y: float = 0.0, h_left: float = 0.0, h_right: float = 0.0):
    """A nested Goal action with float32 parameter arrays."""
    return (
        k,
        (
            np.array([x, y], dtype=np.float32),
            np.array([h_left], dtype=np.float32),
            np.array([h_right], dtype=np.float32),
        ),
    )


def run_episode(env: gym.Env, actions: list[Any], seed: int | None) -> list[tuple]:
    """Reset (with ``seed`` if given) and play ``actions`` until the episode ends."""
    obs, _ = env.reset(seed=seed)
    transitions = [(obs.tobytes(), 0.0, False, 0)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        transitions.append((obs.tobytes(), reward, terminated, info["frames"]))
        if terminated or truncated:
            break
    return transitions


def split_frames(calls: list[tuple[str, tuple]]) -> list[list[tuple[str, tuple]]]:
    """Split one step's stub calls into frames and check each against spec §13.

    A frame is ``[player angle noise, player velocity noise]?`` (a kick: ±0.05, or a dash:
    ±0.1), then the goalie's ``[±0.1, velocity noise]``, then ``random()`` unless the ball is in
    the net (which ends the step).
    """

    def is_angle_noise(call: tuple[str, tuple], rand: float) -> bool:
        return call == ("uniform", (-rand, rand, None))

    def is_velocity_noise(call: tuple[str, tuple]) -> bool:
        name, (low, high, size) = call[0], (call[1] + (None,) * 3)[:3]
        return name == "uniform" and size == 2 and high >= 0.0 and low == -high

    frames, i = [], 0
    while i < len(calls):
        start = i
        if len(calls) - i >= 4 and calls[i + 2][0] == "uniform":
            kick_or_dash = is_angle_noise(calls[i], 0.05) or is_angle_noise(calls[i], 0.1)
            assert kick_or_dash and is_velocity_noise(calls[i + 1]), calls[i : i + 2]
            i += 2
        assert is_angle_noise(calls[i], 0.1) and is_velocity_noise(calls[i + 1]), (
            f"goalie draws expected at call {i}: {calls[i : i + 2]}"
        )
        i += 2
        if i < len(calls):
            assert calls[i] == ("random", (None,)), f"catch draw expected at call {i}"
            i += 1
        frames.append(calls[start:i])
    return frames


@IGNORE_OBS_WARNING  # a terminal ball may lie beyond the field or in the net
@pytest.mark.parametrize("trace", reference.trace_params(TRACE_FILE))
def test_replays_reference_trace(trace: dict[str, Any] | None) -> None:
    trace = reference.require_trace(trace, TRACE_FILE)
    env = gym.make("Goal-v0")
    core = env.unwrapped
    stub = reference.StubGenerator.from_trace(trace)
    core.np_random = stub
    obs, info = env.reset()  # no seed: a seeded reset would replace the stub
    assert core.np_random is stub, "reset() without a seed must keep the installed generator"
    assert stub.draws() == trace["reset_draws"]
    assert stub.calls == [("uniform", (-15.0, 15.0, None))]
    assert info == {"frames": 0, "steps": 0}
    reference.assert_close(core.state_vector(), trace["reset_obs"], "reset state")
    reference.assert_float32_within_ulp(obs, trace["reset_obs"], "reset observation")

    n_steps = 0
    episode_return = 0.0
    terminated = False
    for i, step in enumerate(trace["steps"]):
        assert not terminated, f"the port ended the episode before step {i}"
        stub.reset_counts()
        obs, reward, terminated, truncated, info = env.step(step["action"])
        n_steps += 1
        episode_return += reward
        where = f"step {i} of {trace['stub_name']}-{trace['name']}"
        reference.assert_close(core.state_vector(), step["obs"], f"{where}: state")
        reference.assert_float32_within_ulp(obs, step["obs"], f"{where}: observation")
        assert isinstance(reward, float), f"{where}: reward type {type(reward)}"
        reference.assert_close(reward, step["reward"], f"{where}: reward")
        assert terminated is step["terminal"], f"{where}: terminated"
        assert truncated is False, f"{where}: truncated"
        assert info["frames"] == info["steps"] == step["frames"], f"{where}: frames"
        assert info["time_limit"] is (n_steps == 100), f"{where}: time_limit"
        assert stub.draws() == step["draws"], f"{where}: stub calls [normal, uniform, random]"
        assert len(split_frames(stub.calls)) == info["frames"], f"{where}: draws per frame"
    assert n_steps == trace["n_steps"]
    assert terminated, "the trace ends where the original's episode ended"
    assert info["is_success"] is bool(trace["scored"])
    reference.assert_close(episode_return, trace["return"], "episode return")


class CountingGenerator(np.random.Generator):
    """A Generator subclass: the port makes the literal ``uniform``/``random`` calls on it."""

    def __init__(self, seed: int, bits: type = np.random.PCG64) -> None:
        super().__init__(bits(seed))
        self.calls = 0

    def uniform(self, *args: Any, **kwargs: Any) -> Any:
        self.calls += 1
        return super().uniform(*args, **kwargs)

    def random(self, *args: Any, **kwargs: Any) -> Any:
        self.calls += 1
        return super().random(*args, **kwargs)


def random_actions(n: int, seed: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    return [
        make_action(
            int(rng.integers(0, 3)),
            rng.uniform(0, 40),
            rng.uniform(-15, 15),
            rng.uniform(-7.01, 7.01),
            rng.uniform(-7.01, 7.01),
        )
        for _ in range(n)
    ]


def test_generator_shortcut_equals_literal_calls() -> None:
    """For a plain Generator the port derives uniform draws from ``random()``: check that this
    gives exactly the transitions, and the final generator state, of the literal calls."""
    fast, literal = GoalEnv(), GoalEnv()
    fast.np_random = np.random.Generator(np.random.PCG64(42))
    literal_rng = CountingGenerator(42)
    literal.np_random = literal_rng
    actions = random_actions(400, seed=3) + [make_action(0, x=3.0)] * 50
    n_frames = 0
    for start in range(0, len(actions), 5):
        transitions = run_episode(fast, actions[start : start + 5], seed=None)
        assert run_episode(literal, actions[start : start + 5], seed=None) == transitions
        n_frames += sum(frames for *_, frames in transitions)
    assert literal_rng.calls > 3 * n_frames, "the subclass must get the literal calls"
    assert fast.np_random.bit_generator.state == literal_rng.bit_generator.state


@pytest.mark.parametrize("kind", ["mt19937", "pcg64-holding-half-a-draw"])
def test_other_generators_get_the_same_transitions_as_literal_calls(kind: str) -> None:
    """The block draws need a PCG64 with no 32-bit half kept back; any other generator gets the
    literal calls, with the same transitions and final state as a subclass would."""
    bits = np.random.MT19937 if kind == "mt19937" else np.random.PCG64
    fast, literal = GoalEnv(), GoalEnv()
    fast.np_random = np.random.Generator(bits(7))
    literal.np_random = literal_rng = CountingGenerator(7, bits)
    actions = random_actions(60, seed=4)
    halves = set()
    for start in range(0, len(actions), 5):
        if kind != "mt19937":  # a 32-bit draw keeps the other half of a 64-bit output, or uses it
            assert fast.np_random.integers(10) == literal_rng.integers(10)
            halves.add(fast.np_random.bit_generator.state["has_uint32"])
        transitions = run_episode(fast, actions[start : start + 5], seed=None)
        assert run_episode(literal, actions[start : start + 5], seed=None) == transitions
    assert literal_rng.calls > 60
    assert halves == ({0, 1} if kind != "mt19937" else set())
    np.testing.assert_equal(fast.np_random.bit_generator.state, literal_rng.bit_generator.state)


@pytest.mark.slow
def test_uniform_random_policy_matches_reference_statistics() -> None:
    """The reference's uniform random policy, reproduced as its ``description`` says.

    One ``numpy.random.default_rng(12345)`` is created once and used for all episodes in seed
    order 0..N-1 (its stream continues across episodes); the env is reset with ``seed=episode``.
    Per step: ``k = int(rng.integers(0, 3))``; then for each action i = 0, 1, 2 in order
    ``p_i = rng.uniform(low_i, high_i)`` with the action's bound arrays (shape (2,) for kick-to,
    (1,) for the shots). The action given is ``(k, [p_0, p_1, p_2])`` as float64 arrays.
    """
    stats = reference.require_reference(STATS_FILE)
    row = next(p for p in stats["goal"]["policies"] if p["policy"] == "uniform_random")
    bounds = [
        (
            np.atleast_1d(np.asarray(row["parameter_bounds"][name][0], dtype=np.float64)),
            np.atleast_1d(np.asarray(row["parameter_bounds"][name][1], dtype=np.float64)),
        )
        for name in ("kickto", "shootgoal1", "shootgoal2")
    ]
    assert [low.shape for low, _ in bounds] == [(2,), (1,), (1,)]
    reference.check_random_policy_statistics("Goal-v0", bounds, row, N_STAT_EPISODES)


def test_reset_without_seed_keeps_the_generator_and_init_draws_nothing() -> None:
    env = GoalEnv()
    assert env._np_random is None, "__init__ must not touch np_random"
    env.reset(seed=3)
    generator = env.np_random
    env.reset()
    assert env.np_random is generator


def test_step_outputs_and_spaces() -> None:
    env = gym.make("Goal-v0")
    assert env.spec is not None and env.spec.max_episode_steps is None
    obs, info = env.reset(seed=0)
    assert info == {"frames": 0, "steps": 0}
    assert obs.dtype == np.float32 and obs.shape == (14,) and obs in env.observation_space
    state = env.unwrapped.state_vector()
    assert state.dtype == np.float64
    assert state[0] == 0.0 and state[5] == 14.5  # player on the halfway line, goalie at 14.5
    ball_offset = state[[10, 11]] - state[[0, 1]]
    assert math.hypot(*ball_offset) == pytest.approx(1.6 - 1e-12, abs=1e-14)  # just kickable
    assert math.atan2(ball_offset[1], ball_offset[0]) == pytest.approx(state[4])
    np.testing.assert_array_equal(state[[2, 3, 7, 8, 12, 13]], 0.0)
    obs, reward, terminated, truncated, info = env.step(make_action(0, x=5.0))
    assert isinstance(reward, float) and isinstance(terminated, bool) and truncated is False
    assert info["frames"] > 0 and info["time_limit"] is False


def test_set_state_round_trip() -> None:
    env = GoalEnv()
    env.reset(seed=0)
    state = np.linspace(-1.0, 1.0, 14)
    env.set_state(state)
    np.testing.assert_array_equal(env.state_vector(), state)
    with pytest.raises(ValueError, match=r"shape \(14,\)"):
        env.set_state(np.zeros(13))


def test_time_limit_step_is_terminal_and_free() -> None:
    """The 100th step simulates nothing, draws nothing and pays -goal_distance (§12, §15)."""
    env = gym.make("Goal-v0")
    stub = reference.StubGenerator(0.0, 0.5, 0.5)
    env.unwrapped.np_random = stub
    env.reset()
    action = make_action(0, x=0.0, y=-15.0)  # kick-to (0, 0) from (0, 0) never ends the episode
    for _ in range(99):
        _, _, terminated, truncated, info = env.step(action)
        assert not terminated and not truncated and info["time_limit"] is False
    state = env.unwrapped.state_vector()
    stub.reset_counts()
    obs, reward, terminated, truncated, info = env.step(action)
    assert (terminated, truncated) == (True, False)
    assert info == {"frames": 0, "steps": 0, "time_limit": True, "is_success": False}
    assert stub.draws() == [0, 0, 0]
    np.testing.assert_array_equal(env.unwrapped.state_vector(), state)
    assert obs.tobytes() == state.astype(np.float32).tobytes()
    assert reward == -goal_distance(state[10], state[11]) == -(20.0 - state[10])


@pytest.mark.parametrize(
    ("x", "y", "expected"),
    [
        (10.0, 0.0, 10.0),
        (10.0, 7.01, 10.0),
        (17.0, -11.01, 5.0),  # distance to the post (20, -7.01): a 3-4-5 triangle
        (16.0, 10.01, 5.0),
        (21.0, 0.0, 0.0),
        (21.0, 8.0, 8.0 - 7.01),
        (21.0, -8.0, 7.01 + 8.0),  # the asymmetric branch of the original (§14.4)
    ],
)
def test_goal_distance(x: float, y: float, expected: float) -> None:
    assert goal_distance(x, y) == pytest.approx(expected, rel=1e-12)


GOOD_PARAMETERS = make_action(0)[1]


@pytest.mark.parametrize(
    ("action", "error", "match"),
    [
        pytest.param(5, TypeError, r"expected an action \(k, \(kick_to\[2\]", id="not-a-tuple"),
        pytest.param((0,), TypeError, "expected an action", id="too-short"),
        pytest.param((0, GOOD_PARAMETERS, 1), TypeError, "expected an action", id="too-long"),
        pytest.param((0, 1.0), TypeError, "expected an action", id="parameters-scalar"),
        pytest.param((0, GOOD_PARAMETERS[:2]), ValueError, "got 2 parameter", id="two-arrays"),
        pytest.param((3, GOOD_PARAMETERS), ValueError, r"k must be in .*got 3", id="k-too-big"),
        pytest.param((-1, GOOD_PARAMETERS), ValueError, r"k must be in .*got -1", id="k-negative"),
        pytest.param((True, GOOD_PARAMETERS), TypeError, r"k must be an int.*bool", id="k-bool"),
        pytest.param((1.0, GOOD_PARAMETERS), TypeError, "integer k", id="k-float"),
        pytest.param((np.float32(2), GOOD_PARAMETERS), TypeError, "integer k", id="k-np-float"),
        pytest.param(
            (0, (np.zeros(1), np.zeros(1), np.zeros(1))),
            ValueError,
            r"parameter 0 has shape \(1,\)",
            id="kick-to-wrong-shape",
        ),
        pytest.param(
            (1, (np.zeros(2), np.zeros(2), np.zeros(1))),
            ValueError,
            r"parameter 1 has shape \(2,\)",
            id="shoot-wrong-shape",
        ),
        pytest.param(
            (1, (np.zeros(2), np.zeros(1), np.zeros((1, 1)))),
            ValueError,
            r"parameter 2 has shape \(1, 1\)",
            id="unchosen-wrong-shape",
        ),
        pytest.param((1, ([0.0, 0.0], ["x"], [0.0])), TypeError, "not numeric", id="not-a-number"),
    ],
)
def test_malformed_actions_raise(action: Any, error: type[Exception], match: str) -> None:
    env = GoalEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step(action)


@pytest.mark.parametrize(("k", "index"), [(0, 0), (0, 1), (1, 0), (2, 0)])
@pytest.mark.parametrize("bad_value", [math.nan, math.inf, -math.inf])
def test_non_finite_chosen_parameter_raises(k: int, index: int, bad_value: float) -> None:
    env = GoalEnv()
    env.reset(seed=0)
    parameters = list(make_action(k)[1])
    parameters[k][index] = bad_value
    with pytest.raises(ValueError, match=rf"parameter {k} of the action must be finite"):
        env.step((k, parameters))


def test_kick_to_ignores_y_and_shoot_goal_left_equals_right() -> None:
    def first_step(action: tuple) -> list[tuple]:
        return run_episode(GoalEnv(), [action], seed=5)

    # Quirk §14.1: the kick-to target is (x, x).
    assert first_step(make_action(0, x=8.0, y=-12.0)) == first_step(make_action(0, x=8.0, y=9.0))
    # Shoot-goal left and right are the same action.
    assert first_step(make_action(1, h_left=3.0)) == first_step(make_action(2, h_right=3.0))


@pytest.mark.usefixtures("headless_sdl")
def test_rgb_array_render_draws_the_pitch_and_changes_when_things_move() -> None:
    env = gym.make("Goal-v0", render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    assert isinstance(before, np.ndarray)
    assert before.shape == (600, 448, 3) and before.dtype == np.uint8
    state = env.unwrapped.state_vector()
    assert tuple(before[5, 100]) == (0, 125, 0)  # grass
    assert tuple(before[5, 400]) == (255, 255, 255)  # goal line
    assert tuple(before[116, 350]) == tuple(before[482, 350]) == (255, 255, 255)  # goal area
    ball = before[int(20 * (state[11] + 15)), int(20 * state[10])]
    goalie = before[int(20 * (state[6] + 15)) + 10, int(20 * state[5])]
    assert tuple(ball) == (0, 0, 0) and tuple(goalie) == (255, 0, 0)
    env.step(make_action(0, x=10.0))
    after = env.render()
    assert after.shape == before.shape and after.dtype == np.uint8
    assert not np.array_equal(before, after)
    env.close()


@pytest.mark.usefixtures("headless_sdl")
def test_human_render_runs_headless() -> None:
    env = GoalEnv(render_mode="human")
    env.reset(seed=0)
    env.step(make_action(0, x=3.0))
    assert env._snapshots == [], "human rendering replays and clears the frame snapshots"
    env.close()


def goal_state(goalie: tuple[float, float], ball: tuple[float, float]) -> np.ndarray:
    state = np.zeros(14, dtype=np.float32)
    state[[5, 6]] = goalie
    state[[10, 11]] = ball
    return state


@pytest.mark.parametrize(
    ("goalie", "ball", "expected"),
    [
        # (b - q) = (-3, -4): unit (-0.6, -0.8); g = 4/3, c = -2 - 16 = -18, pos = 80/3 - 18.
        ((15.0, 2.0), (12.0, -2.0), (-0.6, -0.8, 80 / 3 - 18)),
        # Vertical line: -7.01 if the goalie is below the ball, else +7.01.
        ((15.0, -2.0), (15.0, 2.0), (0.0, 1.0, -7.01)),
        ((15.0, 2.0), (15.0, -2.0), (0.0, -1.0, 7.01)),
        # g = 4, c = -48, pos = 80 - 48 = 32, clipped to the goal width 14.02.
        ((13.0, 4.0), (12.0, 0.0), (-1 / math.sqrt(17), -4 / math.sqrt(17), 14.02)),
        # g = -4, c = 48, pos = -80 + 48 = -32, clipped to -7.01.
        ((13.0, -4.0), (12.0, 0.0), (-1 / math.sqrt(17), 4 / math.sqrt(17), -7.01)),
    ],
)
def test_goal_observation_wrapper_features(
    goalie: tuple[float, float], ball: tuple[float, float], expected: tuple[float, float, float]
) -> None:
    wrapper = GoalObservationWrapper(GoalEnv())
    state = goal_state(goalie, ball)
    features = wrapper.observation(state)
    assert features.dtype == np.float32 and features.shape == (17,)
    np.testing.assert_array_equal(features[:14], state)
    np.testing.assert_allclose(features[14:], np.array(expected, dtype=np.float32), rtol=1e-6)


def test_goal_observation_wrapper_space_and_reset() -> None:
    env = GoalObservationWrapper(gym.make("Goal-v0"))
    space = env.observation_space
    assert space.shape == (17,) and space.dtype == np.float32
    np.testing.assert_array_equal(space.low[14:], np.float32([-1.0, -1.0, -7.01]))
    np.testing.assert_array_equal(space.high[14:], np.float32([1.0, 1.0, 14.02]))
    np.testing.assert_array_equal(space.low[:14], goal_module.LOW.astype(np.float32))
    obs, _ = env.reset(seed=0)
    assert obs in space
    obs, *_ = env.step(make_action(0, x=5.0))
    assert obs.shape == (17,) and obs.dtype == np.float32
    # Coincident goalie and ball: the direction is undefined.
    assert np.isnan(env.observation(goal_state((15.0, 0.0), (15.0, 0.0)))[14:16]).all()


@pytest.mark.parametrize(
    "make_env",
    [
        pytest.param(lambda: gym.make("CartPole-v1"), id="other-env"),
        pytest.param(
            lambda: gym.wrappers.TransformObservation(
                GoalEnv(), lambda obs: obs, gym.spaces.Box(-1.0, 1.0, (14,), np.float32)
            ),
            id="rescaled-goal",
        ),
    ],
)
def test_goal_observation_wrapper_rejects_other_spaces(make_env: Any) -> None:
    with pytest.raises(TypeError, match="14-dimensional Goal-v0 observation space"):
        GoalObservationWrapper(make_env())
