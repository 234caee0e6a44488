"""Exploration of the off-policy baselines: Ornstein–Uhlenbeck parameter noise, the
reference's per-episode ε schedule and DI-engine's per-step exponential one."""

from __future__ import annotations

import math

import numpy as np


class OrnsteinUhlenbeckNoise:
    """``X ← X + θ(μ − X) + σ·N(0, I)`` on every :meth:`sample`, starting at ``X = μ``.

    As in the reference, the process is never reset, not even between episodes.
    """

    def __init__(self, dim: int, theta: float, sigma: float, mu: float = 0.0) -> None:
        self.theta, self.sigma, self.mu = theta, sigma, mu
        self.state = np.full(dim, mu, np.float64)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        self.state = (
            self.state
            + self.theta * (self.mu - self.state)
            + self.sigma * rng.standard_normal(self.state.shape)
        )
        return self.state.copy()


def epsilon_at(episodes_done: int, final: float, episodes: int) -> float:
    """The reference's per-episode ε schedule: 1 in the first episode, then linear to ``final``
    over ``episodes`` completed episodes, ``final`` afterwards."""
    if episodes_done >= episodes:
        return final
    return 1.0 - (1.0 - final) * episodes_done / episodes


def epsilon_decayed(steps_done: int, final: float, decay_steps: int) -> float:
    """DI-engine's ``exp`` ε schedule: ``final + (1 − final)·exp(−steps_done / decay_steps)``,
    1 at the first step."""
    return final + (1.0 - final) * math.exp(-steps_done / decay_steps)
