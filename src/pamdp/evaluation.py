"""Evaluating a PAMDP policy, and the ``eval.csv`` log of periodic evaluations."""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

#: The columns of ``eval.csv``, in order.
EVAL_COLUMNS = (
    "timesteps",
    "mean_return",
    "std_return",
    "success_rate",
    "mean_length",
    "wall_time_s",
)


@dataclass(frozen=True)
class Evaluation:
    """The outcome of evaluating a policy for a number of episodes.

    ``success_rate`` is the fraction of episodes whose last ``info`` had a true
    ``"is_success"`` (the SB3 convention), or NaN if the environment never reports it.
    """

    returns: np.ndarray
    lengths: np.ndarray
    successes: np.ndarray

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std_return(self) -> float:
        return float(np.std(self.returns))

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.successes)) if self.successes.size else float("nan")

    @property
    def mean_length(self) -> float:
        return float(np.mean(self.lengths))


def evaluate_pamdp_policy(
    act: Callable[[Any], Any], env: gym.Env, n_episodes: int, seed: int | None = None
) -> Evaluation:
    """Run ``n_episodes`` complete episodes of ``act(obs) -> PAMDP action`` in ``env``.

    :param act: the policy, called on one observation at a time.
    :param env: a single (not vectorised) PAMDP environment.
    :param n_episodes: how many episodes; at least 1.
    :param seed: seed of the first reset; ``None`` continues the environment's own stream.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be at least 1, got {n_episodes}.")
    returns, lengths, successes = [], [], []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        total, length, done, info = 0.0, 0, False, {}
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            length += 1
            done = terminated or truncated
        returns.append(total)
        lengths.append(length)
        if "is_success" in info:
            successes.append(float(bool(info["is_success"])))
    return Evaluation(np.array(returns), np.array(lengths), np.array(successes))


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old or the new file, never half."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class EvalLog:
    """The rows of ``eval.csv``, rewritten atomically after every evaluation.

    Opening an existing log keeps its rows (a resumed run appends to them).

    :param path: the CSV file.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.rows: list[dict[str, float]] = []
        if self.path.exists():
            with open(self.path, newline="", encoding="utf-8") as f:
                self.rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]

    def append(self, timesteps: int, evaluation: Evaluation, wall_time_s: float) -> None:
        self.rows.append(
            {
                "timesteps": timesteps,
                "mean_return": evaluation.mean_return,
                "std_return": evaluation.std_return,
                "success_rate": evaluation.success_rate,
                "mean_length": evaluation.mean_length,
                "wall_time_s": wall_time_s,
            }
        )
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=EVAL_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow({k: (int(v) if k == "timesteps" else v) for k, v in row.items()})
        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.path, buffer.getvalue())
