"""Shared helpers for the tests that compare the ports with the recorded originals.

The reference data lives outside the repository, in ``../shared/reference`` relative to the
repository root (see ``shared/reference/README.md``). Everything here is generic: loading a trace
or statistics file, the deterministic stub random generator that replaces an environment's
``np_random``, and tolerance checks for float64 states and float32 observations.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = REPO_ROOT.parent / "shared"
REFERENCE_DIR = SHARED_DIR / "reference"

#: Tolerances that the reference README recommends for float64 comparisons.
REL_TOL = 1e-9
ABS_FLOOR = 1e-12


def reference_path(filename: str) -> Path:
    """The path of a reference file (it may not exist)."""
    return REFERENCE_DIR / filename


@cache
def _load_json(path: Path) -> Any:
    with path.open() as f:
        return json.load(f)


def load_reference(filename: str) -> Any | None:
    """The parsed JSON reference file, or ``None`` if it is not there."""
    path = reference_path(filename)
    if not path.is_file():
        return None
    return _load_json(path)


def require_reference(filename: str) -> Any:
    """The parsed JSON reference file; skips the calling test if it is not there."""
    data = load_reference(filename)
    if data is None:
        pytest.skip(
            f"reference data {reference_path(filename)} not found "
            "(expected ../shared/reference next to the repository)"
        )
    return data


def trace_params(filename: str) -> list[Any]:
    """``pytest.param`` objects, one per trace of a trace file, for ``parametrize``.

    Each parameter is a trace dict with an id like ``S0-const_run_low``. If the file is absent,
    a single ``None`` parameter is returned so that the test can skip with a clear message
    (call :func:`require_trace`).
    """
    data = load_reference(filename)
    if data is None:
        return [pytest.param(None, id="reference-data-missing")]
    return [
        pytest.param(trace, id=f"{trace.get('stub_name', 'stub')}-{trace['name']}")
        for trace in data["traces"]
    ]


def require_trace(trace: dict[str, Any] | None, filename: str) -> dict[str, Any]:
    """Return ``trace``, or skip the test if the trace file was missing at collection time."""
    if trace is None:
        pytest.skip(
            f"reference traces {reference_path(filename)} not found "
            "(expected ../shared/reference next to the repository)"
        )
    return trace


class StubGenerator:
    """A deterministic stand-in for :class:`numpy.random.Generator`.

    It follows the rule of the reference README: ``normal(loc, scale, size)`` returns
    ``loc + c_normal * scale``, ``uniform(low, high, size)`` returns
    ``low + c_uniform * (high - low)`` and ``random()`` returns ``c_random``. With ``size=None``
    and scalar arguments the result is a Python float; with array-like arguments it is the
    elementwise float64 array; with a ``size`` it is a float64 array of that shape. Every call is
    counted per method in :attr:`counts` and logged as ``(method, args)`` in :attr:`calls`.

    :param c_normal: the constant of :meth:`normal`.
    :param c_uniform: the constant of :meth:`uniform`.
    :param c_random: the value of :meth:`random`.
    """

    METHODS = ("normal", "uniform", "random")

    def __init__(self, c_normal: float, c_uniform: float, c_random: float) -> None:
        self.c_normal = float(c_normal)
        self.c_uniform = float(c_uniform)
        self.c_random = float(c_random)
        self.counts = dict.fromkeys(self.METHODS, 0)
        self.calls: list[tuple[str, tuple[Any, ...]]] = []

    @classmethod
    def from_trace(cls, trace: dict[str, Any]) -> StubGenerator:
        """The stub with a trace's ``stub`` constants ``[c_normal, c_uniform, c_random]``."""
        return cls(*trace["stub"])

    def draws(self) -> list[int]:
        """Call counts so far as ``[normal, uniform, random]``, the traces' ``draws`` layout."""
        return [self.counts[name] for name in self.METHODS]

    def reset_counts(self) -> None:
        """Zero the counts and clear the call log."""
        for name in self.METHODS:
            self.counts[name] = 0
        self.calls.clear()

    def _record(self, name: str, *args: Any) -> None:
        self.counts[name] += 1
        self.calls.append((name, args))

    @staticmethod
    def _shape(value: Any, size: int | Sequence[int] | None) -> Any:
        if size is None:
            return value if isinstance(value, np.ndarray) else float(value)
        return np.array(np.broadcast_to(value, size), dtype=np.float64)

    @staticmethod
    def _as_number(value: Any) -> Any:
        return float(value) if np.ndim(value) == 0 else np.asarray(value, dtype=np.float64)

    def normal(self, loc: Any = 0.0, scale: Any = 1.0, size: Any = None) -> Any:
        self._record("normal", loc, scale, size)
        loc, scale = self._as_number(loc), self._as_number(scale)
        return self._shape(loc + self.c_normal * scale, size)

    def uniform(self, low: Any = 0.0, high: Any = 1.0, size: Any = None) -> Any:
        self._record("uniform", low, high, size)
        low, high = self._as_number(low), self._as_number(high)
        return self._shape(low + self.c_uniform * (high - low), size)

    def random(self, size: Any = None) -> Any:
        self._record("random", size)
        return self._shape(self.c_random, size)

    def __getattr__(self, name: str) -> Any:
        # Any other Generator method would be a draw the originals never made.
        raise AttributeError(f"StubGenerator has no method {name!r}: unexpected random draw")


def assert_close(
    actual: Any,
    expected: Any,
    what: str,
    rel: float = REL_TOL,
    abs_floor: float = ABS_FLOOR,
) -> None:
    """Assert ``|actual - expected| <= abs_floor + rel * |expected|`` elementwise."""
    actual_arr = np.asarray(actual, dtype=np.float64)
    expected_arr = np.asarray(expected, dtype=np.float64)
    assert actual_arr.shape == expected_arr.shape, (
        f"{what}: shape {actual_arr.shape} != expected {expected_arr.shape}"
    )
    bad = ~(np.abs(actual_arr - expected_arr) <= abs_floor + rel * np.abs(expected_arr))
    assert not bad.any(), (
        f"{what}: mismatch at index {np.flatnonzero(bad).tolist()}: "
        f"got {actual_arr.tolist()}, expected {expected_arr.tolist()}"
    )


def _ordered_float32_bits(values: np.ndarray) -> np.ndarray:
    """Map float32 values to integers whose differences count units in the last place."""
    bits = values.astype(np.float32).view(np.int32).astype(np.int64)
    return np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)


def float32_ulp_distance(actual: Any, expected: Any) -> np.ndarray:
    """Elementwise distance in float32 units in the last place (``+0`` and ``-0`` are equal)."""
    a = np.asarray(actual, dtype=np.float32)
    b = np.asarray(expected, dtype=np.float32)
    return np.abs(_ordered_float32_bits(a) - _ordered_float32_bits(b))


def assert_float32_within_ulp(
    actual: np.ndarray, expected64: Any, what: str, ulps: int = 1
) -> None:
    """Assert float32 ``actual`` is within ``ulps`` ulps of ``expected64`` rounded to float32."""
    assert actual.dtype == np.float32, f"{what}: dtype {actual.dtype}, expected float32"
    expected32 = np.asarray(expected64, dtype=np.float64).astype(np.float32)
    distance = float32_ulp_distance(actual, expected32)
    assert (distance <= ulps).all(), (
        f"{what}: float32 values more than {ulps} ulp from the reference at index "
        f"{np.flatnonzero(distance > ulps).tolist()}: got {actual.tolist()}, "
        f"expected {expected32.tolist()}"
    )


def check_random_policy_statistics(
    env_id: str, bounds: Sequence[tuple[np.ndarray, np.ndarray]], row: dict, n_episodes: int
) -> None:
    """Play ``n_episodes`` of the uniform random policy that a reference statistics ``row``
    was recorded with (``k`` uniform over three actions, each parameter uniform within
    ``bounds``) and check that the mean return, length and frames of an episode are within 4
    combined standard errors of the reference's."""
    rng = np.random.default_rng(12345)
    env = gym.make(env_id)
    returns, lengths, frames = [], [], []
    for episode in range(n_episodes):
        env.reset(seed=episode)
        episode_return, episode_length, episode_frames = 0.0, 0, 0
        while True:
            k = int(rng.integers(0, 3))
            parameters = [rng.uniform(low, high) for low, high in bounds]
            _, reward, terminated, truncated, info = env.step((k, parameters))
            episode_return += reward
            episode_length += 1
            episode_frames += info["frames"]
            if terminated or truncated:
                break
        returns.append(episode_return)
        lengths.append(episode_length)
        frames.append(episode_frames)
    for name, values in (("return", returns), ("length", lengths), ("frames", frames)):
        mean = float(np.mean(values))
        se = float(np.std(values, ddof=1)) / math.sqrt(len(values))
        combined_se = math.hypot(se, row[f"{name}_se"])
        assert abs(mean - row[f"{name}_mean"]) <= 4 * combined_se, (
            f"{env_id}: mean episode {name} {mean:.5f} vs reference "
            f"{row[f'{name}_mean']:.5f}: more than 4 combined standard errors "
            f"({combined_se:.5f})"
        )
