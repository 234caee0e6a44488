"""Tests of the Platform port against the original's recorded traces and statistics."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import pamdp  # noqa: F401  (registers the environments)
import reference
from pamdp.envs.platform import PlatformEnv

TRACE_FILE = "platform_traces.json"
STATS_FILE = "reference_stats.json"
TIME_LIMIT = 200
N_STAT_EPISODES = 5000


def make_action(k: int, p_run: float = 0.0, p_hop: float = 0.0, p_leap: float = 0.0) -> tuple:
    """A nested Platform action with float32 parameter arrays."""
    return (k, tuple(np.array([p], dtype=np.float32) for p in (p_run, p_hop, p_leap)))


def run_episode(env: gym.Env, actions: list[tuple], seed: int) -> list[tuple]:
    """Reset with ``seed``, play ``actions`` until the episode ends; return the transitions."""
    obs, _ = env.reset(seed=seed)
    transitions = [(obs.tobytes(), 0.0, False, 0)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        transitions.append((obs.tobytes(), reward, terminated, info["frames"]))
        if terminated or truncated:
            break
    return transitions


# The only draws the spec allows (§9): a take-off's jump noise and the per-frame scalars.
JUMP_DRAW = ("normal", (0.0, 1.0, 2))
SCALAR_DRAW = ("normal", (0.0, 0.025, None))


def split_frames(calls: list[tuple[str, tuple]]) -> list[list[tuple[str, tuple]]]:
    """Split one step's stub calls into frames: ``[jump?, player noise, enemy noise]`` each."""
    frames, i = [], 0
    while i < len(calls):
        start = i
        if calls[i] == JUMP_DRAW:
            i += 1
        assert calls[i : i + 2] == [SCALAR_DRAW, SCALAR_DRAW], (
            f"unexpected draws at call {i} (a frame is [{JUMP_DRAW}?, {SCALAR_DRAW} x 2]): "
            f"{calls[start : i + 2]}"
        )
        i += 2
        frames.append(calls[start:i])
    return frames


@pytest.mark.parametrize("trace", reference.trace_params(TRACE_FILE))
def test_replays_reference_trace(trace: dict[str, Any] | None) -> None:
    trace = reference.require_trace(trace, TRACE_FILE)
    env = gym.make("Platform-v0")
    core = env.unwrapped
    stub = reference.StubGenerator.from_trace(trace)
    core.np_random = stub
    obs, info = env.reset()  # no seed: a seeded reset would replace the stub
    assert core.np_random is stub, "reset() without a seed must keep the installed generator"
    assert stub.draws() == trace["reset_draws"]
    assert info == {"frames": 0}
    reference.assert_close(core.state_vector(), trace["reset_obs"], "reset state")
    reference.assert_float32_within_ulp(obs, trace["reset_obs"], "reset observation")

    n_steps = 0
    terminated = truncated = False
    for i, step in enumerate(trace["steps"]):
        assert not (terminated or truncated), f"the port ended the episode before step {i}"
        draws_before = stub.draws()
        first_call = len(stub.calls)
        obs, reward, terminated, truncated, info = env.step(step["action"])
        n_steps += 1
        draws = [after - before for after, before in zip(stub.draws(), draws_before, strict=True)]
        where = f"step {i} of {trace['stub_name']}-{trace['name']}"
        frames = split_frames(stub.calls[first_call:])
        assert len(frames) == info["frames"], f"{where}: one frame is one set of draws"
        take_offs = [j for j, frame in enumerate(frames) if frame[0] == JUMP_DRAW]
        assert take_offs in ([], [0]) and not (take_offs and step["action"][0] == 0), (
            f"{where}: jump noise only on the first frame of a hop or leap, got frames {take_offs}"
        )
        reference.assert_close(core.state_vector(), step["obs"], f"{where}: state")
        reference.assert_float32_within_ulp(obs, step["obs"], f"{where}: observation")
        reference.assert_close(reward, step["reward"], f"{where}: reward")
        assert terminated is step["terminal"], f"{where}: terminated"
        assert truncated is (n_steps == TIME_LIMIT), f"{where}: truncated"
        assert info["frames"] == step["frames"], f"{where}: frames"
        assert draws == step["draws"], f"{where}: stub calls [normal, uniform, random]"
    assert n_steps == trace["n_steps"]
    # The trace ends where the original's episode ended.
    assert terminated or (truncated and trace["truncated"])
    assert info["is_success"] is bool(trace["reached_right_edge"])


class ScriptedNormal(reference.StubGenerator):
    """A stub whose scalar draws cycle through ``scalars`` and whose size-2 draw is ``pair``."""

    def __init__(self, scalars: list[float], pair: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__(0.0, 0.0, 0.0)
        self.scalars, self.pair = scalars, pair

    def normal(self, loc: Any = 0.0, scale: Any = 1.0, size: Any = None) -> Any:
        super().normal(loc, scale, size)
        if size is None:
            return self.scalars[(len(self.calls) - 1) % len(self.scalars)]
        return np.array(self.pair, dtype=np.float64)


def test_player_noise_is_drawn_before_enemy_noise() -> None:
    """In a run frame the first scalar goes to the player's speed, the second to the enemy's."""
    env = PlatformEnv()
    env.np_random = ScriptedNormal([0.0, 1000.0])
    env.reset()
    _, _, terminated, _, info = env.step(make_action(0, p_run=10.0))
    assert info["frames"] == 20 and not terminated
    # Noise-free player: u = 10 on frame 1, then the ground bound lets it grow; x moved.
    assert env.state_vector()[0] > (0.0 + 20.0) / 1055.0 + 0.01
    # Enemy 1 gets +1000 every frame: its speed clips at +30 and the position clip holds it at 230.
    assert env.state_vector()[2] == 230.0 / 1035.0
    assert env.state_vector()[3] == (30.0 + 30.0) / 60.0


def test_jump_noise_elements_go_to_x_then_y() -> None:
    """Hop 300 from the start with jump noise (0, 100): no vertical lift, so it lands at once."""
    env = PlatformEnv()
    env.np_random = ScriptedNormal([0.0], pair=(0.0, 100.0))
    env.reset()
    _, reward, terminated, _, info = env.step(make_action(1, p_hop=300.0))
    # Frame 1: u = 600 * 0.05 = 30, v = -1300 * 0.05 = -65; x = 1.5, y = 36.75, which collides
    # with platform 1 and lands the player back on top (y = 40, u = 0) in that same frame.
    assert info["frames"] == 1 and not terminated
    assert reward == 1.5 / 1035.0
    assert env.state_vector()[0] == (1.5 + 20.0) / 1055.0
    assert env.state_vector()[1] == 0.0


def test_boundary_at_x_475_observes_and_moves_enemy_1() -> None:
    """Quirks 4 and 5: at x = 475 exactly, enemy 1 is still active and observed (x > 475 is
    strict) while the platform features already describe platform 2.

    White-box: the player is placed by setting the private state (reachable states cannot
    easily land on x = 475.0 exactly).
    """
    env = PlatformEnv()
    env.np_random = reference.StubGenerator(0.0, 0.5, 0.5)
    env.reset()
    env._x = 475.0  # standing on platform 2's overhang, at rest
    _, reward, terminated, _, info = env.step(make_action(0, p_run=0.0))
    assert info["frames"] == 20 and not terminated and reward == 0.0
    assert env._x == 475.0
    assert env._e2 == 730.0 and env._d2 == -30.0, "enemy 2 must stay frozen"
    assert env._e1 < 230.0, "enemy 1 must move"
    state = env.state_vector()
    assert state[2] == env._e1 / 1035.0
    assert tuple(state[4:8]) == (275.0 / 275.0, 50.0 / 275.0, 235.0 / 235.0, 475.0 / 1035.0)


@pytest.mark.slow
def test_uniform_random_policy_matches_reference_statistics() -> None:
    """The reference's uniform random policy, reproduced as its ``description`` says.

    One ``numpy.random.default_rng(12345)`` is created once and used for all episodes in seed
    order 0..N-1 (its stream continues across episodes). Per step: ``k = int(rng.integers(0, 3))``;
    then for each action i = 0, 1, 2 in order ``p_i = rng.uniform(low_i, high_i)`` with the
    action's (1,)-shaped bound arrays (one vectorised call per action). The action given is
    ``(k, [p_0, p_1, p_2])`` as float64 arrays. Episodes are capped at 200 steps by the
    registered ``TimeLimit``; the env is reset with ``seed=episode``.
    """
    stats = reference.require_reference(STATS_FILE)
    row = next(p for p in stats["platform"]["policies"] if p["policy"] == "uniform_random")
    bounds = [
        (np.array([low], dtype=np.float64), np.array([high], dtype=np.float64))
        for low, high in (row["parameter_bounds"][name] for name in ("run", "hop", "leap"))
    ]
    reference.check_random_policy_statistics("Platform-v0", bounds, row, N_STAT_EPISODES)


def test_reset_without_seed_keeps_the_generator() -> None:
    env = PlatformEnv()
    env.reset(seed=3)
    generator = env.np_random
    env.reset()
    assert env.np_random is generator


GOOD_PARAMETERS = tuple(np.zeros(1, dtype=np.float32) for _ in range(3))


@pytest.mark.parametrize(
    ("action", "error", "match"),
    [
        pytest.param(5, TypeError, r"Expected a Platform action \(k, \(p_run", id="not-a-tuple"),
        pytest.param((0,), ValueError, "length 1", id="too-short"),
        pytest.param((0, 1.0, 2.0), ValueError, "length 3", id="length-3"),
        pytest.param(
            (0, GOOD_PARAMETERS[:2]),
            ValueError,
            "Expected 3 parameter arrays",
            id="two-parameter-arrays",
        ),
        pytest.param((0, 1.0), ValueError, "Expected 3 parameter arrays", id="parameters-scalar"),
        pytest.param(
            (0, (np.zeros(2), np.zeros(1), np.zeros(1))),
            ValueError,
            r"action 0 \(run\) must have shape \(1,\).*got shape \(2,\)",
            id="wrong-shape",
        ),
        pytest.param(
            (2, (np.zeros(1), np.zeros(1), np.zeros((1, 1)))),
            ValueError,
            r"action 2 \(leap\) must have shape",
            id="wrong-shape-2d",
        ),
        pytest.param((3, GOOD_PARAMETERS), ValueError, r"k must be in .*got 3", id="k-too-big"),
        pytest.param((-1, GOOD_PARAMETERS), ValueError, r"k must be in .*got -1", id="k-negative"),
        pytest.param((1.0, GOOD_PARAMETERS), TypeError, r"k must be an int.*float", id="k-float"),
        pytest.param((True, GOOD_PARAMETERS), TypeError, r"k must be an int.*bool", id="k-bool"),
        pytest.param(
            (1, ([0.0], ["x"], [0.0])),
            TypeError,
            r"action 1 \(hop\) must be a real",
            id="parameter-not-a-number",
        ),
    ],
)
def test_malformed_actions_raise(action: Any, error: type[Exception], match: str) -> None:
    env = PlatformEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=match) as excinfo:
        env.step(action)
    if "k must" in match or "shape" in match:
        assert "Expected (k, (p_run, p_hop, p_leap))" in str(excinfo.value)


@pytest.mark.parametrize("k", [0, 1, 2])
@pytest.mark.parametrize("bad_value", [math.nan, math.inf, -math.inf])
def test_non_finite_chosen_parameter_raises(k: int, bad_value: float) -> None:
    env = PlatformEnv()
    env.reset(seed=0)
    parameters = [np.zeros(1, dtype=np.float32) for _ in range(3)]
    parameters[k][0] = bad_value
    name = ("run", "hop", "leap")[k]
    with pytest.raises(ValueError, match=rf"action {k} \({name}\) must be finite; got -?(nan|inf)"):
        env.step((k, parameters))


def test_the_flat_layouts_act_like_the_nested_one() -> None:
    """The flat 4-tuple ``(k, p_run, p_hop, p_leap)`` and a ``(3, 1)`` parameter array act like
    the nested action (the nested forms every port accepts: test_env_contract.py)."""
    forms = [
        make_action(1, p_hop=250.0),
        (np.int32(1), np.array([[0.0], [250.0], [0.0]])),
        (1, np.array([0.0]), np.array([250.0]), np.array([0.0])),
        [1, 0.0, 250.0, 0.0],
    ]
    results = []
    for action in forms:
        env = PlatformEnv()
        env.reset(seed=11)
        obs, reward, terminated, _, info = env.step(action)
        results.append((obs.tobytes(), reward, terminated, info["frames"]))
    assert all(result == results[0] for result in results)


def test_step_outputs_and_spaces() -> None:
    env = gym.make("Platform-v0")
    obs, info = env.reset(seed=0)
    assert info == {"frames": 0}
    assert obs.dtype == np.float32 and obs in env.observation_space
    np.testing.assert_allclose(
        obs, [0.0189573, 0, 0.2222222, 0, 0.9090909, 1, 0.9574468, 0, 0], atol=1e-6
    )
    obs, reward, terminated, truncated, info = env.step(make_action(0, p_run=10.0))
    assert obs in env.observation_space
    assert isinstance(reward, float) and isinstance(terminated, bool) and truncated is False
    assert info["frames"] == 20


def test_registration_applies_the_200_step_time_limit() -> None:
    assert gym.spec("Platform-v0").max_episode_steps == TIME_LIMIT
    env = gym.make("Platform-v0")
    assert isinstance(env, gym.wrappers.TimeLimit)
    assert env.spec.max_episode_steps == TIME_LIMIT


