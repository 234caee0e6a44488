"""Tests of ``PamdpToMdp``: Proposition 1 made executable, and the wrapper's behaviour.

Proposition 1. For a PAMDP with discount γ, the decomposed MDP (states ``s`` and ``(s, k)``;
the discrete step gives reward 0 and moves to ``(s, k)``; the parameter step gives reward
``γ^{-1/2} r(s, k, θ)`` and moves to ``s' ~ P(·|s, k, θ)``; discount ``γ^{1/2}`` on every step)
has the PAMDP's value function at every state ``s``, for the optimal value and for every fixed
policy.

The PAMDP below is finite: each action's parameters are snapped to the nearest point of a small
candidate set, and the next state is drawn from a table row by inverse CDF on one
``np_random.random()``. The decomposed model is then read off the wrapper itself: reset to each
state, step, and enumerate the random outcomes by installing a generator whose ``random()``
returns a point inside each outcome's CDF interval. The env's tables are used only to weight
those outcomes; next states and rewards come from the wrapper's outputs, and the discount from
``env.discount``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FlattenObservation

import one_of_envs  # noqa: F401  (registers the OneOf versions)
import pamdp  # noqa: F401  (registers Platform-v0)
from pamdp.wrappers.decomposed import PamdpToMdp

N_STATES = 5
BOXES = (
    spaces.Box(np.array([-1.0, 0.0], np.float32), np.array([1.0, 2.0], np.float32)),
    spaces.Box(0.0, 1.0, (0,), np.float32),
    spaces.Box(-3.0, 3.0, (2, 2), np.float32),
)
K = len(BOXES)
# The finite parameter set Θ_k of each action (float32-exact values, inside the boxes).
CANDIDATES: tuple[tuple[np.ndarray, ...], ...] = (
    tuple(np.array(p, np.float32) for p in ([-1.0, 0.0], [0.0, 1.0], [0.5, 2.0])),
    (np.zeros(0, np.float32),),
    tuple(
        np.array(p, np.float32)
        for p in ([[0.0, 0.0], [0.0, 0.0]], [[3.0, -3.0], [1.0, 1.0]], [[-2.0, 2.5], [-1.0, 0.5]])
    ),
)
N_CANDIDATES = max(len(c) for c in CANDIDATES)
GAMMAS = (0.5, 0.9, 0.99)
VALUE_TOL = 1e-10


class FinitePamdp(gym.Env):
    """A finite PAMDP with one-hot observations and stochastic transitions.

    ``r(s, k, j)`` and ``P(·|s, k, j)`` are random tables, ``j`` the candidate of ``Θ_k`` nearest
    to the submitted parameters. The only random draw is ``np_random.random()``: one per step
    (the next state, by inverse CDF) and one per reset without ``options={"state": s}``.
    """

    def __init__(self, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.rewards = rng.uniform(0.0, 1.0, (N_STATES, K, N_CANDIDATES))
        self.transitions = rng.dirichlet(np.full(N_STATES, 0.7), (N_STATES, K, N_CANDIDATES))
        self.observation_space = spaces.Box(0.0, 1.0, (N_STATES,), np.float32)
        self.action_space = spaces.Tuple((spaces.Discrete(K), spaces.Tuple(BOXES)))
        self.state = 0
        self.received: list[tuple[int, tuple[np.ndarray, ...]]] = []

    def _obs(self) -> np.ndarray:
        return np.eye(N_STATES, dtype=np.float32)[self.state]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options and "state" in options:
            self.state = int(options["state"])
        else:
            self.state = min(int(self.np_random.random() * N_STATES), N_STATES - 1)
        return self._obs(), {"state": self.state}

    @staticmethod
    def candidate(k: int, theta: np.ndarray) -> int:
        theta = np.asarray(theta, np.float64).ravel()
        return int(np.argmin([np.linalg.norm(theta - c.ravel()) for c in CANDIDATES[k]]))

    def step(self, action: Any):
        k, params = action
        k = int(k)
        self.received.append((k, tuple(np.array(p, copy=True) for p in params)))
        j = self.candidate(k, params[k])
        reward = float(self.rewards[self.state, k, j])
        cdf = np.cumsum(self.transitions[self.state, k, j])
        u = self.np_random.random()
        self.state = min(int(np.searchsorted(cdf, u, side="right")), N_STATES - 1)
        return self._obs(), reward, False, False, {"state": self.state}


class FixedDraw:
    """A stand-in for ``np_random`` whose ``random()`` returns ``u`` (and that has no other
    method, so any other draw fails loudly)."""

    def __init__(self, u: float = 0.5) -> None:
        self.u = u
        self.calls = 0

    def random(self) -> float:
        self.calls += 1
        return self.u


def outcome_draws(row: np.ndarray) -> list[tuple[float, float]]:
    """``(u, weight)`` for each outcome of an inverse-CDF draw on ``row``: ``u`` the midpoint of
    the outcome's interval of ``[0, 1)``, ``weight`` the interval's length."""
    upper = np.cumsum(row)
    upper[-1] = 1.0
    lower = np.concatenate([[0.0], upper[:-1]])
    return [((a + b) / 2, b - a) for a, b in zip(lower, upper)]


def decode(obs: np.ndarray) -> tuple[int, int]:
    """``(phase, state)`` of a decomposed observation ``[phase, *one_hot(state)]``."""
    phase = float(obs[0])
    assert phase == round(phase), obs
    one_hot = obs[1:]
    assert sorted(one_hot.tolist()) == [0.0] * (N_STATES - 1) + [1.0], obs
    return int(phase), int(np.argmax(one_hot))


def augmented(phase: int, state: int) -> int:
    """Index of an augmented state: ``s`` (phase −1) is ``s``, ``(s, k)`` is ``(k+1)·n + s``."""
    return (phase + 1) * N_STATES + state


def decomposed_model(gamma: float | None) -> tuple[np.ndarray, ...]:
    """``(R, T, valid, discount)`` of the decomposed MDP, built by stepping ``PamdpToMdp``.

    ``R[x, a]`` is the expected reward, ``T[x, a, y]`` the transition probability and
    ``valid[x, a]`` whether ``a`` is an action of ``x``: ``k`` at ``s``, the candidate index
    ``j`` of ``Θ_k`` at ``(s, k)``.
    """
    base = FinitePamdp()
    env = PamdpToMdp(base, gamma=gamma)
    draw = FixedDraw()
    env.unwrapped.np_random = draw
    n_aug, n_act = N_STATES * (K + 1), max(K, N_CANDIDATES)
    R, T = np.zeros((n_aug, n_act)), np.zeros((n_aug, n_act, n_aug))
    valid = np.zeros((n_aug, n_act), bool)

    def to_phase(s: int, k: int) -> tuple[int, np.ndarray]:
        obs, _ = env.reset(options={"state": s})
        assert decode(obs) == (-1, s)
        obs, reward, terminated, truncated, _ = env.step(k)
        assert not (terminated or truncated)
        x = augmented(*decode(obs))
        return x, reward

    for s in range(N_STATES):
        for k in range(K):
            x_k, reward = to_phase(s, k)
            R[s, k] = reward
            T[s, k, x_k] = 1.0
            valid[s, k] = True
            for j, theta in enumerate(CANDIDATES[k]):
                valid[x_k, j] = True
                for u, weight in outcome_draws(base.transitions[s, k, j]):
                    assert to_phase(s, k)[0] == x_k
                    draw.u, calls = u, draw.calls
                    obs, reward, terminated, truncated, _ = env.step(theta)
                    assert draw.calls == calls + 1
                    assert not (terminated or truncated)
                    y = augmented(*decode(obs))
                    T[x_k, j, y] += weight
                    R[x_k, j] += weight * reward
    np.testing.assert_allclose(T.sum(axis=2)[valid], 1.0, rtol=0, atol=1e-12)
    assert not T[~valid].any()
    return R, T, valid, env.discount


def pamdp_model(env: FinitePamdp) -> tuple[np.ndarray, ...]:
    """``(R, T, valid)`` of the PAMDP, straight from its tables; action ``a = k·J + j``."""
    R = env.rewards.reshape(N_STATES, K * N_CANDIDATES)
    T = env.transitions.reshape(N_STATES, K * N_CANDIDATES, N_STATES)
    valid = np.zeros((N_STATES, K, N_CANDIDATES), bool)
    for k, cands in enumerate(CANDIDATES):
        valid[:, k, : len(cands)] = True
    return R, T, valid.reshape(N_STATES, K * N_CANDIDATES)


def value_iteration(R, T, valid, discount, tol=1e-13, max_iter=200_000):
    """Optimal ``(V, Q)`` by value iteration, iterated until the sup-norm change is < ``tol``."""
    V = np.zeros(T.shape[0])
    for _ in range(max_iter):
        Q = np.where(valid, R + discount * T @ V, -np.inf)
        V_new = Q.max(axis=1)
        if np.max(np.abs(V_new - V)) < tol:
            return V_new, Q
        V = V_new
    raise AssertionError(f"value iteration did not converge in {max_iter} iterations")


def evaluate(R, T, discount, policy) -> np.ndarray:
    """``V^π`` of a deterministic policy (one action index per state) by a linear solve."""
    rows = np.arange(T.shape[0])
    return np.linalg.solve(np.eye(T.shape[0]) - discount * T[rows, policy], R[rows, policy])


@pytest.fixture(scope="module")
def models() -> dict[float, tuple[np.ndarray, ...]]:
    return {gamma: decomposed_model(gamma) for gamma in GAMMAS}


# ---------------------------------------------------------------- Proposition 1


@pytest.mark.parametrize("gamma", GAMMAS)
def test_optimal_values_agree(models, gamma: float) -> None:
    R_d, T_d, valid_d, discount = models[gamma]
    assert discount == pytest.approx(gamma**0.5, rel=1e-15)
    R_p, T_p, valid_p = pamdp_model(FinitePamdp())
    V_p, Q_p = value_iteration(R_p, T_p, valid_p, gamma)
    V_d, _ = value_iteration(R_d, T_d, valid_d, discount)
    # V_PAMDP(s) == V_decomposed(s, phase −1) for every s.
    np.testing.assert_allclose(V_d[:N_STATES], V_p, rtol=0, atol=VALUE_TOL)
    # The value of (s, k), discounted by γ^{1/2}, is the PAMDP's Q(s, k) = max_θ [r + γ Σ P V].
    Q_k = Q_p.reshape(N_STATES, K, N_CANDIDATES).max(axis=2)
    for k in range(K):
        x_k = [augmented(k, s) for s in range(N_STATES)]
        np.testing.assert_allclose(discount * V_d[x_k], Q_k[:, k], rtol=0, atol=VALUE_TOL)
    # The problem is not degenerate: the choice of action matters.
    assert np.ptp(Q_k, axis=1).min() > 1e-3


@pytest.mark.parametrize("gamma", GAMMAS)
def test_fixed_policy_values_agree(models, gamma: float) -> None:
    R_d, T_d, _, discount = models[gamma]
    R_p, T_p, _ = pamdp_model(FinitePamdp())
    rng = np.random.default_rng(int(gamma * 1000))
    values = []
    for _ in range(6):
        ks = rng.integers(K, size=N_STATES)
        js = np.array([rng.integers(len(CANDIDATES[k])) for k in ks])
        V_p = evaluate(R_p, T_p, gamma, ks * N_CANDIDATES + js)
        # The decomposed policy: k_s at s, j_s at (s, k_s); any candidate elsewhere.
        policy_d = np.zeros(N_STATES * (K + 1), np.int64)
        policy_d[:N_STATES] = ks
        for s, (k, j) in enumerate(zip(ks, js)):
            policy_d[augmented(k, s)] = j
        V_d = evaluate(R_d, T_d, discount, policy_d)
        np.testing.assert_allclose(V_d[:N_STATES], V_p, rtol=0, atol=VALUE_TOL)
        # and (s, k_s) is worth Q^π(s, k_s, θ_j) = r + γ Σ P V^π, discounted by γ^{1/2}.
        q = R_p[np.arange(N_STATES), ks * N_CANDIDATES + js]
        q = q + gamma * T_p[np.arange(N_STATES), ks * N_CANDIDATES + js] @ V_p
        x = [augmented(k, s) for s, k in enumerate(ks)]
        np.testing.assert_allclose(discount * V_d[x], q, rtol=0, atol=VALUE_TOL)
        values.append(V_p)
    assert np.ptp(np.array(values), axis=0).max() > 1e-3  # the policies do differ in value


@pytest.mark.parametrize("gamma", GAMMAS)
def test_without_reward_scaling_values_differ(gamma: float) -> None:
    """Negative control: γ^{1/2} per step but unscaled rewards breaks the equality."""
    R_d, T_d, valid_d, discount = decomposed_model(None)
    assert discount is None
    R_p, T_p, valid_p = pamdp_model(FinitePamdp())
    V_p, _ = value_iteration(R_p, T_p, valid_p, gamma)
    V_d, _ = value_iteration(R_d, T_d, valid_d, gamma**0.5)
    assert np.max(np.abs(V_d[:N_STATES] - V_p)) > 1e-3
    # Unscaled, each PAMDP step's reward arrives one γ^{1/2} step late: V_d = γ^{1/2} V_p.
    np.testing.assert_allclose(V_d[:N_STATES], gamma**0.5 * V_p, rtol=0, atol=VALUE_TOL)


def test_stub_enumeration_matches_sampling() -> None:
    """The enumerated outcome weights are the env's real transition frequencies."""
    env = FinitePamdp()
    env.reset(seed=123)
    counts = np.zeros(N_STATES)
    theta = CANDIDATES[2][1]
    params = (CANDIDATES[0][0], CANDIDATES[1][0], theta)
    n = 4000
    for _ in range(n):
        env.reset(options={"state": 3})
        obs, *_ = env.step((2, params))
        counts[np.argmax(obs)] += 1
    weights = [w for _, w in outcome_draws(env.transitions[3, 2, 1])]
    np.testing.assert_allclose(counts / n, weights, atol=0.03)


# ---------------------------------------------------------------- wrapper behaviour


def test_observation_space() -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base, gamma=0.9)
    space = env.observation_space
    assert isinstance(space, spaces.Box)
    assert space.shape == (1 + N_STATES,)
    assert space.dtype == np.float32
    assert space.low[0] == -1.0 and space.high[0] == K - 1
    np.testing.assert_array_equal(space.low[1:], base.observation_space.low)
    np.testing.assert_array_equal(space.high[1:], base.observation_space.high)
    assert env.action_space == base.action_space


def test_reset_discrete_and_parameter_steps() -> None:
    gamma = 0.81
    base = FinitePamdp()
    env = PamdpToMdp(base, gamma=gamma)
    obs, info = env.reset(seed=0, options={"state": 2})
    assert obs.dtype == np.float32 and obs in env.observation_space
    assert decode(obs) == (-1, 2) and info["phase"] == -1
    for k in range(K):
        env.reset(options={"state": 2})
        obs, reward, terminated, truncated, info = env.step(k)
        assert (reward, terminated, truncated) == (0.0, False, False)
        assert decode(obs) == (k, 2) and info["phase"] == k
        assert obs in env.observation_space
        assert base.received == []  # nothing reached the PAMDP yet
        for j, theta in enumerate(CANDIDATES[k]):
            env.reset(options={"state": 2})
            env.step(k)
            env.unwrapped.np_random = FixedDraw(0.4)
            obs, reward, terminated, truncated, info = env.step(theta)
            assert info["phase"] == -1 and not (terminated or truncated)
            assert reward == pytest.approx(base.rewards[2, k, j] / gamma**0.5, rel=1e-12)
            # The next state is the PAMDP's own, from the same draw.
            plain = FinitePamdp()
            plain.reset(options={"state": 2})
            plain.np_random = FixedDraw(0.4)
            expected, plain_reward, *_ = plain.step((k, full_params(k, theta)))
            assert plain_reward == base.rewards[2, k, j]
            assert decode(obs) == (-1, int(np.argmax(expected)))
        base.received.clear()


def full_params(k: int, theta: np.ndarray) -> tuple[np.ndarray, ...]:
    """A full nested parameter tuple with ``theta`` for action ``k``, arbitrary others."""
    return tuple(theta if i == k else c[-1] for i, c in enumerate(CANDIDATES))


def test_without_gamma_rewards_pass_through() -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base)
    assert env.discount is None
    env.reset(options={"state": 4})
    env.step(0)
    _, reward, *_ = env.step(CANDIDATES[0][2])
    assert reward == base.rewards[4, 0, 2]


def test_gamma_one_is_accepted() -> None:
    env = PamdpToMdp(FinitePamdp(), gamma=1.0)
    assert env.discount == 1.0
    env.reset(options={"state": 1})
    env.step(1)
    _, reward, *_ = env.step(np.zeros(0, np.float32))
    assert reward == env.unwrapped.rewards[1, 1, 0]


def test_unselected_parameters_are_within_their_boxes() -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base, gamma=0.9)
    for k in range(K):
        for theta in CANDIDATES[k]:
            env.reset(options={"state": 0})
            env.step(k)
            env.step(theta)
            got_k, params = base.received[-1]
            assert got_k == k
            assert base.action_space.contains((got_k, params))
            np.testing.assert_array_equal(params[k], theta)
            for j, (p, b) in enumerate(zip(params, BOXES)):
                assert p.shape == b.shape and p.dtype == b.dtype, j
                assert b.contains(p), (j, p)


@pytest.mark.parametrize("action", [np.int64(2), np.array(2), np.array([1]), np.uint8(0)])
def test_discrete_phase_accepts_numpy_integers(action: Any) -> None:
    env = PamdpToMdp(FinitePamdp())
    env.reset(options={"state": 0})
    obs, *_ = env.step(action)
    assert decode(obs) == (int(np.asarray(action).reshape(())), 0)


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (1.0, "must be one integer"),
        (np.float32(2.0), "must be one integer"),
        (np.array([0, 1]), "must be one integer"),
        (CANDIDATES[0][0], "must be one integer"),
        (3, "out of range"),
        (-1, "out of range"),
    ],
)
def test_discrete_phase_rejects_bad_actions(action: Any, match: str) -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base)
    env.reset(options={"state": 0})
    with pytest.raises(ValueError, match=match) as info:
        env.step(action)
    assert f"[0, {K})" in str(info.value)
    assert env.phase == -1  # still waiting for a discrete action
    obs, *_ = env.step(1)
    assert decode(obs) == (1, 0)


@pytest.mark.parametrize(
    ("k", "theta"),
    [
        (0, np.zeros(3, np.float32)),
        (0, 0.5),
        (0, np.zeros((1, 2), np.float32)),
        (1, np.zeros(1, np.float32)),
        (2, np.zeros(4, np.float32)),
        (2, np.zeros((2, 2, 1), np.float32)),
    ],
)
def test_parameter_phase_rejects_wrong_shape(k: int, theta: Any) -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base)
    env.reset(options={"state": 0})
    env.step(k)
    with pytest.raises(ValueError, match="shape") as info:
        env.step(theta)
    assert str(BOXES[k].shape) in str(info.value)
    assert base.received == []  # the PAMDP was not stepped
    obs, *_ = env.step(CANDIDATES[k][0])  # still in the parameter phase of k
    assert decode(obs)[0] == -1
    assert base.received[-1][0] == k


def test_step_before_reset_raises() -> None:
    env = PamdpToMdp(FinitePamdp())
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


class SharedBoxPamdp(FinitePamdp):
    def __init__(self) -> None:
        super().__init__()
        self.action_space = spaces.Tuple((spaces.Discrete(K), spaces.Box(-1.0, 1.0, (2,))))


class DictObsPamdp(FinitePamdp):
    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Dict({"state": spaces.Box(0.0, 1.0, (N_STATES,))})

    def _obs(self) -> dict[str, np.ndarray]:
        return {"state": super()._obs()}


class ImageObsPamdp(FinitePamdp):
    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Box(0.0, 1.0, (N_STATES, 1), np.float32)


@pytest.mark.parametrize("make", [lambda: gym.make("CartPole-v1"), SharedBoxPamdp])
def test_rejects_non_pamdp_env(make) -> None:
    with pytest.raises(TypeError, match=r"Tuple\(Discrete\(K\), Tuple\(Box_0"):
        PamdpToMdp(make())


@pytest.mark.parametrize("cls", [DictObsPamdp, ImageObsPamdp])
def test_rejects_non_flat_box_observations(cls) -> None:
    with pytest.raises(TypeError, match="FlattenObservation"):
        PamdpToMdp(cls())


def test_flattened_dict_observations_are_accepted() -> None:
    env = PamdpToMdp(FlattenObservation(DictObsPamdp()))
    obs, _ = env.reset(options={"state": 3})
    assert decode(obs) == (-1, 3)


@pytest.mark.parametrize("gamma", [0.0, -0.5, 1.0001, 2.0, float("nan")])
def test_rejects_gamma_outside_unit_interval(gamma: float) -> None:
    with pytest.raises(ValueError, match="gamma"):
        PamdpToMdp(FinitePamdp(), gamma=gamma)


def test_platform_matches_plain_env() -> None:
    gamma = 0.9
    wrapped = PamdpToMdp(gym.make("Platform-v0"), gamma=gamma)
    plain = gym.make("Platform-v0")
    obs_w, _ = wrapped.reset(seed=7)
    obs_p, _ = plain.reset(seed=7)
    assert obs_w[0] == -1
    np.testing.assert_array_equal(obs_w[1:], obs_p)
    plain.action_space.seed(0)
    plan = [(0, 20.0), (0, 5.0), (1, 300.0), (0, 30.0), (2, 400.0), (1, 650.0), (0, 12.0)]
    steps = 0
    for k, value in plan:
        obs_w, reward, terminated, truncated, info = wrapped.step(k)
        assert info["phase"] == k
        assert (obs_w[0], reward, terminated, truncated) == (k, 0.0, False, False)
        np.testing.assert_array_equal(obs_w[1:], obs_p)  # the state does not move
        theta = np.array([value], np.float32)
        others = plain.action_space[1].sample()  # what the unselected actions get is irrelevant
        params = tuple(theta if i == k else others[i] for i in range(3))
        obs_w, reward_w, term_w, trunc_w, info_w = wrapped.step(theta)
        obs_p, reward_p, term_p, trunc_p, info_p = plain.step((k, params))
        steps += 1
        assert obs_w[0] == -1 and info_w["phase"] == -1
        np.testing.assert_array_equal(obs_w[1:], obs_p)
        assert reward_w == pytest.approx(reward_p / gamma**0.5, rel=1e-12, abs=1e-15)
        assert (term_w, trunc_w) == (term_p, trunc_p)
        assert info_w["frames"] == info_p["frames"]
        if term_p or trunc_p:
            break
    assert steps >= 2


# ---------------------------------------------------------------- Gymnasium's contract

ENV_IDS = (
    "Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0", "PamdpBandit-v0", "Navigation-v0",
    "LastGap-v0",
)
ONE_OF_IDS = ("OneOfPlatform-v0", "OneOfBandit-v0")
#: What check_env may say about any PamdpToMdp: that it is a wrapper, and that the PAMDP's own
#: parameter boxes are not in [-1, 1]; and, for Goal, that observations may leave their box.
EXPECTED_WARNINGS = (
    "is different from the unwrapped version",
    "we recommend using a symmetric and normalized space",
    "is not within the observation space",
)


@pytest.mark.parametrize("env_id", ENV_IDS + ONE_OF_IDS)
def test_check_env_passes(env_id: str, recwarn: pytest.WarningsRecorder) -> None:
    check_env(PamdpToMdp(gym.make(env_id), gamma=0.99))
    unexpected = [
        str(w.message) for w in recwarn if not any(e in str(w.message) for e in EXPECTED_WARNINGS)
    ]
    assert unexpected == []


@pytest.mark.parametrize("env_id", ENV_IDS + ONE_OF_IDS)
def test_sampled_actions_step_like_their_short_forms(env_id: str) -> None:
    """A sampled ``(k, (θ_0, ..))`` is read as ``k`` in the discrete phase and as ``θ_k`` in the
    parameter phase of ``k``: the same transitions as the short forms."""
    sampled, short = (PamdpToMdp(gym.make(env_id), gamma=0.9) for _ in range(2))
    sampled.reset(seed=5)
    short.reset(seed=5)
    sampled.action_space.seed(5)
    pamdp_steps = 0
    for _ in range(60):
        action = sampled.action_space.sample()
        assert action in sampled.action_space
        k = short.phase
        short_form = action[0] if k == -1 else action[1][k]
        step_s = sampled.step(action)
        step_c = short.step(short_form)
        np.testing.assert_array_equal(step_s[0], step_c[0])
        assert step_s[1:4] == step_c[1:4]
        pamdp_steps += k != -1
        if step_s[2] or step_s[3]:
            sampled.reset(seed=6)
            short.reset(seed=6)
    assert pamdp_steps == 30


def test_sampled_pair_parameter_phase_reads_only_its_own_parameters() -> None:
    base = FinitePamdp()
    env = PamdpToMdp(base)
    env.reset(options={"state": 0})
    env.step((2, full_params(0, CANDIDATES[0][1])))  # k = 2; the parameters are ignored
    assert env.phase == 2 and base.received == []
    theta = CANDIDATES[2][2]
    env.step((0, full_params(2, theta)))  # k = 0 is ignored in the parameter phase of 2
    k, params = base.received[-1]
    assert k == 2
    np.testing.assert_array_equal(params[2], theta)


@pytest.mark.parametrize(
    "action",
    ["two", None, [1, [2, 3]], (True, full_params(0, CANDIDATES[0][0])), np.arange(40.0)],
)
def test_wrong_actions_get_one_line_errors_naming_the_phase(action: Any) -> None:
    env = PamdpToMdp(FinitePamdp())
    env.reset(options={"state": 0})
    with pytest.raises(ValueError, match=r"^In the discrete phase ") as info:
        env.step(action)
    assert "\n" not in str(info.value)
    env.step(0)
    with pytest.raises(ValueError, match=r"^In the parameter phase of action 0 ") as info:
        env.step(action)
    assert "\n" not in str(info.value)
    assert "(2,)" in str(info.value)
