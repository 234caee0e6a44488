"""Q-PAMDP: alternate Sarsa(λ) on the discrete actions (with fixed parameter policies) and
episodic natural actor-critic (eNAC) updates of linear-Gaussian parameter policies (with a
fixed, greedy discrete policy).

W. Masson, P. Ranchod and G. Konidaris (2016), "Reinforcement Learning with Parameterized
Actions", AAAI. Implemented as in cycraig/MP-DQN's ``QPAMDPAgent`` / ``SarsaLambdaAgent`` and
their Platform and Goal run scripts (:func:`pamdp.baselines.published_hyperparameters`).

**Discrete part.** ``Q(s, k) = ω_k·ψ(s)`` with a Fourier basis ``ψ`` (:class:`FourierBasis`);
softmax exploration ``p(k) ∝ exp(Q_k/T)`` (greedy for ``T ≈ 0``), ``T ← T·cooling`` after every
learning episode; accumulating traces and the per-feature step sizes ``α/h`` of Konidaris et
al.'s Fourier basis, with Dabney & Barto's adaptive ``α`` (:meth:`QPAMDP.sarsa_update`).

**Parameter part.** Per action, ``x_k ~ N(W_k·φ_k(s), v_k)`` with ``φ_k(s) = [1; s_idx]``. As in
the reference, ``v_k`` is the standard deviation of a 1-D parameter but the variance
(covariance ``v_k·I``) of a multi-dimensional one, while the log-policy gradient
``(x − W_kφ_k)·φ_kᵀ/v_k`` divides by ``v_k`` in both cases. An eNAC update runs ``rollouts``
episodes with the greedy discrete policy (no Sarsa learning), and solves
``[g; b] = pinv([G | Φ0])·R`` from each rollout's summed log-gradient ``G_i``, its initial-state
features ``φ0(s_0)`` and its undiscounted return ``R_i``; then ``θ ← θ + α·g`` (or ``α·g/‖g‖``).

**Schedule.** ``initial_episodes`` Sarsa episodes; then repeatedly ``parameter_updates`` eNAC
updates (``T = 0``) and ``relearn_episodes`` Sarsa episodes (``T`` reset to its initial value).
Every episode counts toward the budget, checked after each Sarsa episode and each whole eNAC
update. Evaluation uses ``T = 0`` and the mean parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import combinations, product
from typing import Any

import numpy as np
import torch

from pamdp.baselines.common.base import BaselineAgent
from pamdp.baselines.common.preprocessing import StackConfig

#: The largest basis built (features per action).
MAX_BASIS_FEATURES = 200_000
_PHASES = ("init", "enac", "relearn")


@dataclass(frozen=True)
class QPAMDPConfig(StackConfig):
    """Hyperparameters of Q-PAMDP.

    The defaults are the reference's Platform settings (cycraig/MP-DQN's run script) without
    the domain-specific pieces: the Fourier basis is on *all* state variables (the Platform
    script uses ``basis_dims=(0, 1, 2, 3)``), the exploration is one ``v`` for every action and
    the parameter weights start at zero. See :func:`pamdp.baselines.published_hyperparameters`.
    """

    # --- Sarsa(λ) with a Fourier basis
    sarsa_alpha: float = 1.0
    #: Dabney & Barto's adaptive step size (α only decreases)
    adaptive_alpha: bool = True
    gamma: float = 0.999
    #: discount by ``γ^frames`` with ``frames = info[frames_info_key]`` (1 if absent)
    frame_discount: bool = True
    frames_info_key: str = "frames"
    #: λ of the accumulating traces (the decay is ``γλ`` with the plain γ)
    trace_decay: float = 0.5
    temperature: float = 1.0
    cooling: float = 0.995
    #: state variables of the basis (``None``: all)
    basis_dims: tuple[int, ...] | None = None
    basis_order: int = 6
    #: at most this many non-zero coefficients per feature (``None``: the full basis)
    basis_max_nonzero: int | None = None
    #: the shrink ``h = ‖c‖`` includes the π factor of the frequencies (the Goal basis)
    shrink_includes_pi: bool = False
    # --- linear-Gaussian parameter policies
    #: per action, the state variables of ``φ_k = [1; s_idx]`` (``None``: all, for every action)
    parameter_features: tuple[tuple[int, ...], ...] | None = None
    #: ``v_k``: one value for every action, or one per action
    exploration: float | tuple[float, ...] = 0.1
    #: per action, the initial ``W_k`` of shape ``(m_k, 1 + len(φ_k indices))`` (``None``: 0)
    initial_parameter_weights: tuple[tuple[tuple[float, ...], ...], ...] | None = None
    # --- eNAC
    enac_alpha: float = 1.0
    normalize_gradient: bool = False
    rollouts: int = 50
    #: ``φ0(s_0) = [1, s_i, s_i², …, s_i^baseline_order]`` with ``i = baseline_state_index``,
    #: or ``[1]`` if ``None``
    baseline_state_index: int | None = None
    baseline_order: int = 2
    # --- alternation (in episodes; an eNAC update is ``rollouts`` episodes)
    initial_episodes: int = 10_000
    parameter_updates: int = 180
    relearn_episodes: int = 1000
    # --- what the agent sees (pamdp.baselines.common.preprocessing); the reference runs unscaled
    scale_state: bool = False
    #: act in ``[-1, 1]`` parameter units (the reference's ``--scale``) instead of env units
    scale_parameters: bool = False
    max_episode_steps: int | None = 201


class FourierBasis:
    """Fourier features ``cos(π·c·s̃)`` of selected state variables (Konidaris, Osentoski &
    Thomas 2011), with ``s̃`` each variable scaled to ``[0, 1]`` by its bounds.

    The coefficient vectors are all ``c ∈ {0, …, order}^d`` with at most ``max_nonzero``
    non-zero entries (all of them if ``None``: ``(order + 1)^d`` features). The shrink vector
    (per-feature step-size divisor) is ``h = ‖c‖``, times π if ``shrink_includes_pi``, and 1
    for ``c = 0``.

    :param low: lower bounds of the whole state.
    :param high: upper bounds of the whole state.
    :param order: the largest coefficient.
    :param dims: the state variables used (``None``: all).
    :param max_nonzero: coupling limit (``None``: the full basis).
    :param shrink_includes_pi: measure ``‖c‖`` including the π of the frequencies.
    """

    def __init__(
        self,
        low: np.ndarray,
        high: np.ndarray,
        order: int,
        dims: tuple[int, ...] | None = None,
        max_nonzero: int | None = None,
        shrink_includes_pi: bool = False,
    ) -> None:
        low, high = np.asarray(low, np.float64), np.asarray(high, np.float64)
        self.dims = np.arange(low.size) if dims is None else np.asarray(dims, np.int64)
        if self.dims.size and (self.dims.min() < 0 or self.dims.max() >= low.size):
            raise ValueError(f"basis_dims {self.dims.tolist()} out of range for {low.size} dims.")
        self.low, self.high = low[self.dims], high[self.dims]
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise ValueError("The Fourier basis needs finite bounds on its state variables.")
        d = self.dims.size
        most = d if max_nonzero is None else min(max_nonzero, d)
        count = sum(math.comb(d, r) * order**r for r in range(most + 1))
        if count > MAX_BASIS_FEATURES:
            raise ValueError(
                f"A Fourier basis of order {order} on {d} variables has {count} features; "
                "choose fewer basis_dims, a lower basis_order or basis_max_nonzero."
            )
        rows = []
        for r in range(most + 1):
            for chosen in combinations(range(d), r):
                for values in product(range(1, order + 1), repeat=r):
                    c = np.zeros(d, np.int64)
                    c[list(chosen)] = values
                    rows.append(c)
        self.coefficients = np.array(rows, np.int64).reshape(-1, d)
        self.frequencies = math.pi * self.coefficients.astype(np.float64)
        norms = np.linalg.norm(self.coefficients.astype(np.float64), axis=1)
        if shrink_includes_pi:
            norms = norms * math.pi
        self.shrink = np.where(norms > 0, norms, 1.0)
        width = self.high - self.low
        self._width = np.where(width > 0, width, 1.0)

    @property
    def size(self) -> int:
        """The number of features."""
        return int(self.coefficients.shape[0])

    def __call__(self, state: np.ndarray) -> np.ndarray:
        scaled = (np.asarray(state, np.float64)[self.dims] - self.low) / self._width
        return np.cos(self.frequencies @ scaled)


class QPAMDP(BaselineAgent):
    """Q-PAMDP (Masson, Ranchod & Konidaris 2016) as in cycraig/MP-DQN.

    :param env: the plain PAMDP environment (id, instance or factory).
    :param seed: seed of the exploration and of the training environment's first reset.
    :param device: unused (Q-PAMDP is NumPy only); accepted for a uniform API.
    :param hyperparameters: fields of :class:`QPAMDPConfig`.
    """

    algorithm_name = "qpamdp"
    config_class = QPAMDPConfig
    config: QPAMDPConfig

    @property
    def scaled_parameters(self) -> bool:  # type: ignore[override]
        return self.config.scale_parameters

    def _build(self) -> None:
        c, space, layout = self.config, self.pipeline.space, self.layout
        n_actions, dim = layout.n_actions, self.pipeline.dim
        if c.parameter_updates < 0 or c.relearn_episodes < 0 or c.initial_episodes < 0:
            raise ValueError(
                "initial_episodes, parameter_updates and relearn_episodes must be >= 0."
            )
        if c.parameter_updates == 0 and c.relearn_episodes == 0:
            raise ValueError("parameter_updates and relearn_episodes cannot both be 0.")
        if c.rollouts < 1:
            raise ValueError(f"rollouts must be positive, got {c.rollouts}.")
        self.basis = FourierBasis(
            space.low,
            space.high,
            c.basis_order,
            c.basis_dims,
            c.basis_max_nonzero,
            c.shrink_includes_pi,
        )
        self.weights = np.zeros((n_actions, self.basis.size))
        self.traces = np.zeros_like(self.weights)
        self.alpha = c.sarsa_alpha
        self.temperature = c.temperature
        # parameter policies
        if c.parameter_features is None:
            self.feature_index = [np.arange(dim) for _ in range(n_actions)]
        else:
            if len(c.parameter_features) != n_actions:
                raise ValueError(
                    f"parameter_features needs one index tuple per action ({n_actions}), got "
                    f"{len(c.parameter_features)}."
                )
            self.feature_index = [np.asarray(ix, np.int64) for ix in c.parameter_features]
            for ix in self.feature_index:
                if ix.size and (ix.min() < 0 or ix.max() >= dim):
                    raise ValueError(f"parameter_features {ix.tolist()} out of range ({dim}).")
        v = c.exploration
        self.variances = np.full(n_actions, float(v)) if np.isscalar(v) else np.asarray(v, float)
        if self.variances.shape != (n_actions,) or np.any(self.variances < 0):
            raise ValueError(f"exploration must be >= 0, one value or {n_actions}, got {v!r}.")
        if c.parameter_updates > 0 and any(
            v == 0 and size > 0 for v, size in zip(self.variances, layout.sizes)
        ):
            raise ValueError("eNAC needs exploration v_k > 0 for every action with parameters.")
        self.parameter_weights = [
            np.zeros((size, 1 + ix.size)) for size, ix in zip(layout.sizes, self.feature_index)
        ]
        if c.initial_parameter_weights is not None:
            if len(c.initial_parameter_weights) != n_actions:
                raise ValueError("initial_parameter_weights needs one matrix per action.")
            for k, w in enumerate(c.initial_parameter_weights):
                w = np.asarray(w, np.float64).reshape(self.parameter_weights[k].shape)
                self.parameter_weights[k] = w.copy()
        self.phase, self.phase_count = "init", 0

    # --- the discrete policy and Sarsa(λ) -------------------------------------------------
    def q_values(self, features: np.ndarray) -> np.ndarray:
        """``Q(s, ·) = ω·ψ(s)`` for the basis features ``ψ(s)``."""
        return self.weights @ features

    def _choose_action(self, features: np.ndarray, temperature: float) -> int:
        q = self.q_values(features)
        self._check_finite("Q-values", q)
        if temperature < 1e-16:
            return int(np.argmax(q))
        p = np.exp((q - q.max()) / temperature)
        p /= p.sum()
        return int(min(np.searchsorted(np.cumsum(p), self.rng.random(), side="right"), q.size - 1))

    def sarsa_update(
        self,
        features: np.ndarray,
        k: int,
        reward: float,
        next_features: np.ndarray,
        next_k: int,
        terminated: bool,
        frames: int = 1,
    ) -> float:
        """One Sarsa(λ) step on ``(ψ(s), k, r, ψ(s'), k')``; returns the TD error δ.

        1. traces: ``e ← γλ·e``, ``e_k ← e_k + ψ(s)``;
        2. ``γ' = γ^frames`` with ``frame_discount``, else γ;
        3. adaptive α: ``b = −e_k·(ψ(s)/h) + [not done]·γ'·e_{k'}·(ψ(s')/h)``; if ``b < 0``,
           ``α ← min(α, 1/|b|)``;
        4. ``δ = r + [not done]·γ'·ω_{k'}·ψ(s') − ω_k·ψ(s)``;
        5. ``ω ← ω + α·δ·e/h`` (every action row).
        """
        c, h = self.config, self.basis.shrink
        self.traces *= c.gamma * c.trace_decay
        self.traces[k] += features
        gamma = c.gamma**frames if c.frame_discount else c.gamma
        if c.adaptive_alpha:
            bound = -self.traces[k] @ (features / h)
            if not terminated:
                bound += gamma * self.traces[next_k] @ (next_features / h)
            if bound < 0.0:
                self.alpha = min(self.alpha, 1.0 / abs(bound))
        delta = reward - self.weights[k] @ features
        if not terminated:
            delta += gamma * self.weights[next_k] @ next_features
        self.weights += self.alpha * delta * self.traces / h
        self._check_finite("Sarsa weights", self.weights)
        return float(delta)

    # --- the parameter policies -----------------------------------------------------------
    def _phi(self, state: np.ndarray, k: int) -> np.ndarray:
        return np.concatenate([[1.0], state[self.feature_index[k]]])

    def parameter_means(self, state: np.ndarray) -> np.ndarray:
        """The flat vector of every action's mean parameters ``W_k·φ_k(s)``."""
        means = np.concatenate(
            [self.parameter_weights[k] @ self._phi(state, k) for k in range(self.layout.n_actions)]
        )
        self._check_finite("parameter means", means)
        return means

    def _sample_parameters(self, state: np.ndarray, k: int, explore: bool) -> np.ndarray:
        """Means for every action; action ``k``'s are sampled (see the module docstring)."""
        params = self.parameter_means(state)
        v, s = self.variances[k], self.layout.slices[k]
        size = s.stop - s.start
        if explore and v > 0 and size > 0:
            scale = math.sqrt(v) if size > 1 else v  # the reference's variance/std quirk
            params[s] = params[s] + scale * self.rng.standard_normal(size)
        return params

    def log_gradient(self, state: np.ndarray, k: int, params: np.ndarray) -> np.ndarray:
        """``∇_θ log π(x | s, k)``: ``(x_k − W_kφ_k)·φ_kᵀ/v_k`` in action ``k``'s block, 0
        elsewhere; ``θ`` is the concatenation of the flattened ``W_k``."""
        blocks = [np.zeros(w.size) for w in self.parameter_weights]
        phi = self._phi(state, k)
        residual = params[self.layout.slices[k]] - self.parameter_weights[k] @ phi
        blocks[k] = np.outer(residual, phi / self.variances[k]).ravel()
        return np.concatenate(blocks)

    def _theta(self) -> np.ndarray:
        return np.concatenate([w.ravel() for w in self.parameter_weights])

    def _set_theta(self, theta: np.ndarray) -> None:
        start = 0
        for k, w in enumerate(self.parameter_weights):
            self.parameter_weights[k] = theta[start : start + w.size].reshape(w.shape)
            start += w.size

    def _phi0(self, state: np.ndarray) -> np.ndarray:
        i = self.config.baseline_state_index
        if i is None:
            return np.ones(1)
        return np.asarray(state[i], np.float64) ** np.arange(self.config.baseline_order + 1)

    # --- episodes -------------------------------------------------------------------------
    def _rollout(self, learn: bool) -> tuple[np.ndarray, np.ndarray, float]:
        """One episode: Sarsa-learning (``learn``) or an eNAC rollout. Returns the summed
        log-gradient (eNAC rollouts only), ``φ0(s_0)`` and the return (reward-scaled)."""
        c = self.config
        obs, _ = self._reset_env()
        phi0 = self._phi0(obs)
        features = self.basis(obs)
        k = self._choose_action(features, self.temperature)
        grad = np.zeros(0 if learn else self._theta().size)
        total = 0.0
        if learn:
            self.traces[:] = 0.0
        while True:
            params = self._sample_parameters(obs, k, explore=True)
            if not learn:
                grad += self.log_gradient(obs, k, params)
            next_obs, reward, terminated, truncated, info = self._env_step(k, params)
            next_features = self.basis(next_obs)
            next_k = self._choose_action(next_features, self.temperature)
            reward *= c.reward_scale
            if learn:
                frames = int(info.get(c.frames_info_key, 1)) if c.frame_discount else 1
                self.sarsa_update(
                    features, k, reward, next_features, next_k, terminated, max(frames, 1)
                )
            total += reward
            obs, features, k = next_obs, next_features, next_k
            if terminated or truncated:
                break
        if learn:
            self.temperature *= c.cooling
        return grad, phi0, total

    def _enac_update(self) -> np.ndarray:
        """One eNAC update from ``rollouts`` episodes; returns the (normalised) gradient."""
        c = self.config
        rows, returns = [], []
        for _ in range(c.rollouts):
            grad, phi0, total = self._rollout(learn=False)
            rows.append(np.concatenate([grad, phi0]))
            returns.append(total)
        theta = self._theta()
        solution = np.linalg.pinv(np.array(rows)) @ np.array(returns)
        gradient = solution[: theta.size]
        norm = float(np.linalg.norm(gradient))
        if c.normalize_gradient and norm > 0:
            gradient = gradient / norm
        self._set_theta(theta + c.enac_alpha * gradient)
        self._check_finite("parameter weights", self._theta())
        return gradient

    def _advance_phase(self) -> None:
        c = self.config
        lengths = {
            "init": c.initial_episodes,
            "enac": c.parameter_updates,
            "relearn": c.relearn_episodes,
        }
        while self.phase_count >= lengths[self.phase]:
            self.phase = "relearn" if self.phase == "enac" else "enac"
            self.phase_count = 0
            # eNAC rollouts use the greedy discrete policy; relearning restarts from T_0
            self.temperature = 0.0 if self.phase == "enac" else c.temperature

    def _train(self, should_stop: Callable[[], bool]) -> None:
        while not should_stop():
            self._advance_phase()
            if self.phase == "enac":
                self._enac_update()
            else:
                self._rollout(learn=True)
            self.phase_count += 1

    # --- acting ---------------------------------------------------------------------------
    def _predict_normalised(
        self, obs: np.ndarray, deterministic: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        ks, params = [], []
        for state in obs:
            temperature = 0.0 if deterministic else self.temperature
            k = self._choose_action(self.basis(state), temperature)
            ks.append(k)
            params.append(self._sample_parameters(state, k, explore=not deterministic))
        return np.array(ks), np.stack(params)

    # --- persistence ----------------------------------------------------------------------
    def _state_tensors(self) -> dict[str, Any]:
        state = {"sarsa_weights": torch.from_numpy(self.weights.copy())}
        for k, w in enumerate(self.parameter_weights):
            state[f"parameter_weights_{k}"] = torch.from_numpy(w.copy())
        return state

    def _load_state_tensors(self, state: dict[str, Any]) -> None:
        weights = state["sarsa_weights"].cpu().numpy()
        if weights.shape != self.weights.shape:
            raise ValueError(
                f"Sarsa weights of shape {weights.shape}, expected {self.weights.shape}."
            )
        self.weights = weights.astype(np.float64)
        for k, w in enumerate(self.parameter_weights):
            loaded = state[f"parameter_weights_{k}"].cpu().numpy().astype(np.float64)
            self.parameter_weights[k] = loaded.reshape(w.shape)

    def _extra_meta(self) -> dict[str, Any]:
        return {
            "alpha": self.alpha,
            "temperature": self.temperature,
            "phase": self.phase,
            "phase_count": self.phase_count,
        }

    def _load_extra_meta(self, meta: dict[str, Any]) -> None:
        self.alpha = float(meta.get("alpha", self.alpha))
        self.temperature = float(meta.get("temperature", self.temperature))
        phase = meta.get("phase", "init")
        if phase not in _PHASES:
            raise ValueError(f"Unknown Q-PAMDP phase {phase!r}.")
        self.phase, self.phase_count = phase, int(meta.get("phase_count", 0))
