"""Tests of the PAMDP action-space check, the flat parameter layout and SharedParameters."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from pamdp.spaces import ParameterLayout, check_pamdp_action_space, is_pamdp_action_space
from pamdp.wrappers.adapters import SharedParameters

# The structure every rejection message must show (the public text of the expected layout).
STRUCTURE = "Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))"


def box(low: Any, high: Any, shape: tuple[int, ...] | None = None, dtype: Any = np.float32):
    return spaces.Box(np.asarray(low, dtype), np.asarray(high, dtype), shape, dtype)


def pamdp_space(*boxes: spaces.Box) -> spaces.Tuple:
    return spaces.Tuple((spaces.Discrete(len(boxes)), spaces.Tuple(boxes)))


# A mixed layout: a 1-d box, a zero-parameter action, a (2, 2) float64 box and a 3-d box.
MIXED_BOXES = (
    box([0.0], [30.0]),
    spaces.Box(0.0, 1.0, (0,), np.float32),
    box([[-1.0, 0.0], [2.0, -5.0]], [[1.0, 10.0], [4.0, 5.0]], dtype=np.float64),
    box([-3.0, 0.5, 100.0], [3.0, 0.75, 720.0]),
)


@pytest.fixture
def mixed() -> ParameterLayout:
    return check_pamdp_action_space(pamdp_space(*MIXED_BOXES))


# ---------------------------------------------------------------- check_pamdp_action_space


@pytest.mark.parametrize(
    "boxes",
    [
        (box([0.0], [1.0]),),
        (spaces.Box(0.0, 1.0, (0,)), spaces.Box(0.0, 1.0, (0,))),
        (box([0.0, -1.0], [1.0, 1.0]), spaces.Box(-2.0, 2.0, (2, 2)), spaces.Box(0, 1, (0,))),
        MIXED_BOXES,
    ],
    ids=["one-action", "zero-parameters", "multi-dim", "mixed"],
)
def test_accepts_nested_pamdp_spaces(boxes: tuple[spaces.Box, ...]) -> None:
    space = pamdp_space(*boxes)
    layout = check_pamdp_action_space(space)
    assert is_pamdp_action_space(space)
    assert layout.n_actions == len(boxes)
    assert layout.shapes == tuple(b.shape for b in boxes)
    assert layout.dim == sum(int(np.prod(b.shape)) for b in boxes)


def _rejection(space: spaces.Space) -> str:
    with pytest.raises(TypeError) as info:
        check_pamdp_action_space(space)
    assert not is_pamdp_action_space(space)
    return str(info.value)


P1 = spaces.Box(0.0, 1.0, (1,))


@pytest.mark.parametrize(
    ("space", "extra"),
    [
        (spaces.Discrete(3), "Discrete(3)"),
        (spaces.Box(0.0, 1.0, (3,)), "Box("),
        (spaces.Tuple((spaces.Discrete(3), spaces.Box(0.0, 1.0, (3,)))), "SharedParameters"),
        (spaces.Tuple((spaces.Discrete(3), P1, P1, P1)), "must be nested"),
        (spaces.Tuple((spaces.Discrete(3), spaces.Tuple((P1, P1)))), "K=3"),
        (spaces.Tuple((spaces.Discrete(2), spaces.Tuple((P1, P1, P1)))), "K=2"),
        (spaces.Tuple((spaces.Discrete(2), spaces.Tuple((P1, spaces.Discrete(4))))), "not a Box"),
        (spaces.Tuple((spaces.Discrete(2, start=1), spaces.Tuple((P1, P1)))), "starting at 0"),
        (spaces.Tuple((P1, spaces.Tuple((P1,)))), "Discrete(K)"),
    ],
    ids=[
        "plain-discrete",
        "plain-box",
        "shared-box",
        "flattened",
        "too-few-boxes",
        "too-many-boxes",
        "non-box-parameters",
        "discrete-start",
        "no-discrete",
    ],
)
def test_rejects_other_spaces_with_expected_structure(space: spaces.Space, extra: str) -> None:
    message = _rejection(space)
    assert STRUCTURE in message
    assert extra in message


@pytest.mark.parametrize(
    "bad",
    [
        spaces.Box(-np.inf, np.inf, (1,)),
        box([0.0, 0.0], [1.0, np.inf]),
        box([-np.inf], [0.0]),
    ],
    ids=["both-unbounded", "high-unbounded", "low-unbounded"],
)
def test_rejects_unbounded_parameters(bad: spaces.Box) -> None:
    message = _rejection(pamdp_space(P1, bad))
    assert "unbounded" in message
    assert "action 1" in message  # names the offending action


def test_unbounded_rejection_shows_expected_structure() -> None:
    assert STRUCTURE in _rejection(pamdp_space(P1, spaces.Box(-np.inf, np.inf, (1,))))


# ---------------------------------------------------------------- ParameterLayout


def test_layout_slices_sizes_and_bounds(mixed: ParameterLayout) -> None:
    assert mixed.n_actions == 4
    assert mixed.sizes == (1, 0, 4, 3)
    assert mixed.dim == 8
    assert mixed.slices == (slice(0, 1), slice(1, 1), slice(1, 5), slice(5, 8))
    assert mixed.low.dtype == mixed.high.dtype == np.float64
    for s, b in zip(mixed.slices, MIXED_BOXES):
        np.testing.assert_array_equal(mixed.low[s], np.asarray(b.low, np.float64).ravel())
        np.testing.assert_array_equal(mixed.high[s], np.asarray(b.high, np.float64).ravel())


def test_to_env_maps_endpoints_and_midpoint(mixed: ParameterLayout) -> None:
    p = mixed.dim
    np.testing.assert_allclose(mixed.to_env(-np.ones(p)), mixed.low, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mixed.to_env(np.ones(p)), mixed.high, rtol=0, atol=1e-12)
    midpoint = (mixed.low + mixed.high) / 2
    np.testing.assert_allclose(mixed.to_env(np.zeros(p)), midpoint, rtol=0, atol=1e-12)


def test_to_env_clips_outside_unit_box(mixed: ParameterLayout) -> None:
    p = mixed.dim
    np.testing.assert_allclose(mixed.to_env(np.full(p, -7.5)), mixed.low, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mixed.to_env(np.full(p, 1.0001)), mixed.high, rtol=0, atol=1e-12)
    z = np.where(np.arange(p) % 2 == 0, 3.0, -3.0)
    expected = np.where(np.arange(p) % 2 == 0, mixed.high, mixed.low)
    np.testing.assert_allclose(mixed.to_env(z), expected, rtol=0, atol=1e-12)


def test_to_env_single_vector_and_batch(mixed: ParameterLayout) -> None:
    rng = np.random.default_rng(1)
    batch = rng.uniform(-1.5, 1.5, (6, mixed.dim))
    out = mixed.to_env(batch)
    assert out.shape == (6, mixed.dim)
    for row, z in zip(out, batch):
        np.testing.assert_array_equal(row, mixed.to_env(z))
        assert np.all(row >= mixed.low) and np.all(row <= mixed.high)
    # Linear in each coordinate: low + (z + 1) / 2 * (high - low) on the unit box.
    inside = np.clip(batch, -1, 1)
    expected = mixed.low + (inside + 1) / 2 * (mixed.high - mixed.low)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)


def test_to_normalized_inverts_to_env(mixed: ParameterLayout) -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        z = rng.uniform(-1.0, 1.0, mixed.dim)
        np.testing.assert_allclose(mixed.to_normalized(mixed.to_env(z)), z, atol=1e-12)
        x = rng.uniform(mixed.low, mixed.high)
        np.testing.assert_allclose(mixed.to_env(mixed.to_normalized(x)), x, atol=1e-10)
    batch = rng.uniform(-1.0, 1.0, (9, mixed.dim))
    np.testing.assert_allclose(mixed.to_normalized(mixed.to_env(batch)), batch, atol=1e-12)


def test_to_normalized_zero_width_bound_maps_to_zero() -> None:
    layout = ParameterLayout.from_boxes([box([2.0, 0.0], [2.0, 4.0])])
    np.testing.assert_array_equal(layout.to_normalized(np.array([2.0, 4.0])), [0.0, 1.0])
    np.testing.assert_array_equal(layout.to_env(np.array([0.7, -1.0])), [2.0, 0.0])


def test_split_join_round_trip(mixed: ParameterLayout) -> None:
    rng = np.random.default_rng(3)
    # float32-representable values, so the float32 boxes hold them exactly.
    flat = rng.uniform(mixed.low, mixed.high).astype(np.float32).astype(np.float64)
    parts = mixed.split(flat)
    assert len(parts) == 4
    for part, b, s in zip(parts, MIXED_BOXES, mixed.slices):
        assert part.shape == b.shape
        assert part.dtype == b.dtype
        np.testing.assert_array_equal(part.ravel(), flat[s])
    joined = mixed.join(parts)
    assert joined.dtype == np.float64
    np.testing.assert_array_equal(joined, flat)
    # join -> split from per-action parameters given as plain lists.
    given = [[1.5], [], [[0.0, 1.0], [3.0, 0.0]], [0.0, 0.5, 200.0]]
    back = mixed.split(mixed.join(given))
    for part, g in zip(back, given):
        np.testing.assert_array_equal(part, np.asarray(g, np.float64).reshape(part.shape))


def test_join_wrong_number_of_actions(mixed: ParameterLayout) -> None:
    with pytest.raises(ValueError, match="4 actions"):
        mixed.join([np.zeros(1), np.zeros(0)])


def test_action_is_in_space(mixed: ParameterLayout) -> None:
    space = pamdp_space(*MIXED_BOXES)
    rng = np.random.default_rng(4)
    for k in range(mixed.n_actions):
        for z in (rng.uniform(-1.2, 1.2, mixed.dim), -np.ones(mixed.dim), np.ones(mixed.dim)):
            flat = mixed.to_env(z)
            action = mixed.action(k, flat)
            assert space.contains(action), action
            assert action in space
            assert action[0] == k and type(action[0]) is int
            np.testing.assert_allclose(action[1][k].ravel(), flat[mixed.slices[k]], rtol=1e-6)
    assert not space.contains(mixed.action(0, mixed.high + 1.0))  # out of bounds is not in


def test_check_finite_only_looks_at_chosen_action(mixed: ParameterLayout) -> None:
    flat = mixed.to_env(np.zeros(mixed.dim))
    for k in range(mixed.n_actions):
        mixed.check_finite(k, flat, "the policy")  # all finite: no error
    for bad in (np.nan, np.inf, -np.inf):
        poisoned = flat.copy()
        poisoned[mixed.slices[2].start + 1] = bad
        with pytest.raises(ValueError, match="my-actor") as info:
            mixed.check_finite(2, poisoned, "my-actor")
        assert "action 2" in str(info.value)
        for k in (0, 1, 3):  # the NaN/inf sits in another action's slice: fine
            mixed.check_finite(k, poisoned, "my-actor")


def test_normalized_space() -> None:
    empty = check_pamdp_action_space(pamdp_space(spaces.Box(0, 1, (0,)), spaces.Box(0, 1, (0,))))
    assert empty.dim == 0
    space = empty.normalized_space()
    assert space.shape == (1,)
    assert empty.to_env(space.sample()).shape == (0,)  # the placeholder value is ignored
    layout = check_pamdp_action_space(pamdp_space(*MIXED_BOXES))
    space = layout.normalized_space()
    assert space.shape == (8,)
    np.testing.assert_array_equal(space.low, -1.0)
    np.testing.assert_array_equal(space.high, 1.0)


def test_equal_layouts_compare_equal() -> None:
    assert ParameterLayout.from_boxes(MIXED_BOXES) == ParameterLayout.from_boxes(MIXED_BOXES)
    wider = [spaces.Box(b.low, b.high + 1, b.shape) for b in MIXED_BOXES]
    assert ParameterLayout.from_boxes(MIXED_BOXES) != ParameterLayout.from_boxes(wider)


# ---------------------------------------------------------------- SharedParameters


class SharedEnv(gym.Env):
    """Three actions reading one shared parameter Box; records the actions it receives."""

    def __init__(self, space: spaces.Space | None = None) -> None:
        self.action_space = space or spaces.Tuple(
            (spaces.Discrete(3), box([0.0, -1.0], [1.0, 1.0]))
        )
        self.observation_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.received: list[Any] = []

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action: Any):
        self.received.append(action)
        return np.zeros(2, np.float32), 0.0, False, False, {}


def test_shared_parameters_space_and_action() -> None:
    inner = SharedEnv()
    env = SharedParameters(inner, action_parameters=[[0], [1], []])
    layout = check_pamdp_action_space(env.action_space)
    assert layout.shapes == ((1,), (1,), (0,))
    np.testing.assert_array_equal(layout.low, [0.0, -1.0])
    np.testing.assert_array_equal(layout.high, [1.0, 1.0])

    params = (np.array([0.5], np.float32), np.array([-0.25], np.float32), np.zeros(0))
    k, vector = env.action((1, params))
    assert k == 1
    np.testing.assert_array_equal(vector, [0.0, -0.25])  # entry 0 gets fill=0
    k, vector = env.action((0, params))
    np.testing.assert_array_equal(vector, [0.5, 0.0])
    k, vector = env.action((2, params))
    np.testing.assert_array_equal(vector, [0.0, 0.0])
    assert inner.action_space.contains((k, vector))

    env.reset(seed=0)
    env.step((1, params))
    k, vector = inner.received[-1]
    assert k == 1
    np.testing.assert_array_equal(vector, [0.0, -0.25])


@pytest.mark.parametrize(("fill", "expected"), [(5.0, [1.0, 1.0]), (-5.0, [0.0, -1.0])])
def test_shared_parameters_fill_is_clipped(fill: float, expected: list[float]) -> None:
    env = SharedParameters(SharedEnv(), action_parameters=[[0], [1], []], fill=fill)
    _, vector = env.action((2, (np.zeros(1), np.zeros(1), np.zeros(0))))
    np.testing.assert_array_equal(vector, expected)
    _, vector = env.action((1, (np.zeros(1), np.array([0.75]), np.zeros(0))))
    np.testing.assert_array_equal(vector, [expected[0], 0.75])


def test_shared_parameters_default_gives_every_action_the_whole_box() -> None:
    inner = SharedEnv()
    env = SharedParameters(inner)
    layout = check_pamdp_action_space(env.action_space)
    assert layout.shapes == ((2,), (2,), (2,))
    for b in env.action_space[1]:
        np.testing.assert_array_equal(b.low, inner.action_space[1].low)
        np.testing.assert_array_equal(b.high, inner.action_space[1].high)
    theta = np.array([0.25, -0.5], np.float32)
    for k in range(3):
        params = tuple(theta if j == k else np.full(2, 0.9, np.float32) for j in range(3))
        got_k, vector = env.action((k, params))
        assert got_k == k
        np.testing.assert_array_equal(vector, theta)


@pytest.mark.parametrize(
    "space",
    [
        pamdp_space(P1, P1),
        spaces.Tuple((spaces.Discrete(2), spaces.Box(0.0, 1.0, (2, 2)))),
        spaces.Discrete(3),
        spaces.Tuple((spaces.Box(0.0, 1.0, (1,)), spaces.Box(0.0, 1.0, (2,)))),
    ],
    ids=["already-nested", "2d-box", "discrete", "no-discrete"],
)
def test_shared_parameters_rejects_other_spaces(space: spaces.Space) -> None:
    with pytest.raises(TypeError, match="SharedParameters"):
        SharedParameters(SharedEnv(space))


@pytest.mark.parametrize(
    ("action_parameters", "match"),
    [
        ([[0], [1]], "3 actions"),
        ([[0], [1], [], [0]], "3 actions"),
        ([[0], [2], []], "outside"),
        ([[-1], [1], []], "outside"),
    ],
)
def test_shared_parameters_bad_indices(action_parameters: list[list[int]], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SharedParameters(SharedEnv(), action_parameters=action_parameters)
