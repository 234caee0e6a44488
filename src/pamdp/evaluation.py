"""Evaluating a PAMDP policy, and the ``eval.csv`` log of periodic evaluations."""

from __future__ import annotations

import csv
import io
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pamdp.checks import positive_int
from pamdp.evaluation_types import EvaluatedAgent, Evaluation, EvaluationCallback
from pamdp.save_util import atomic_write_text

__all__ = [
    "EVAL_COLUMNS",
    "EvalLog",
    "Evaluation",
    "PeriodicEvaluation",
    "evaluate_pamdp_policy",
    "read_eval_csv",
]

#: The columns of ``eval.csv``, in order.
EVAL_COLUMNS = (
    "timesteps",
    "mean_return",
    "std_return",
    "success_rate",
    "mean_length",
    "wall_time_s",
)


def evaluate_pamdp_policy(
    act: Callable[[Any], Any], env: gym.Env, n_episodes: int, seed: int | None = None
) -> Evaluation:
    """Run ``n_episodes`` complete episodes of ``act(obs) -> PAMDP action`` in ``env``.

    :param act: the policy, called on one observation at a time.
    :param env: a single (not vectorised) PAMDP environment.
    :param n_episodes: how many episodes; at least 1.
    :param seed: seed of the first reset; ``None`` continues the environment's own stream.
    """
    n_episodes = positive_int("n_episodes", n_episodes)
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


#: The columns every ``eval.csv`` must have; the others may be missing or empty (NaN).
REQUIRED_EVAL_COLUMNS = ("timesteps", "mean_return")


def read_eval_csv(path: str | os.PathLike) -> list[dict[str, float]]:
    """The rows of an ``eval.csv``, every value a float (an empty cell is NaN).

    :raises ValueError: naming the file and line of a malformed row (too few or too many
        cells, a value that is not a number, a missing or non-finite ``timesteps`` or
        ``mean_return``) or a header without the :data:`REQUIRED_EVAL_COLUMNS`.
    """
    with open(path, newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    if not lines:
        return []
    header = lines[0]
    missing = [c for c in REQUIRED_EVAL_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{path}: the header lacks the column(s) {', '.join(missing)}.")
    rows = []
    for number, cells in enumerate(lines[1:], start=2):
        if not cells:
            continue  # a blank line
        if len(cells) != len(header):
            raise ValueError(
                f"{path}, line {number}: {len(cells)} values for {len(header)} columns "
                f"({','.join(cells)!r}; a truncated or hand-edited row)."
            )
        row = {}
        for column, cell in zip(header, cells):
            try:
                row[column] = float(cell) if cell.strip() else math.nan
            except ValueError:
                raise ValueError(
                    f"{path}, line {number}: {column}={cell!r} is not a number."
                ) from None
        for column in REQUIRED_EVAL_COLUMNS:
            if not math.isfinite(row[column]):
                cell = cells[header.index(column)]
                raise ValueError(f"{path}, line {number}: {column} is {cell!r}, not a number.")
        rows.append(row)
    return rows


class EvalLog:
    """The rows of ``eval.csv``, rewritten atomically after every evaluation.

    Opening an existing log keeps its rows (a resumed run appends to them).

    :param path: the CSV file.
    :raises ValueError: if the existing file has a malformed row (:func:`read_eval_csv`).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.rows: list[dict[str, float]] = read_eval_csv(self.path) if self.path.exists() else []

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


class PeriodicEvaluation:
    """Greedy evaluation of ``agent`` every ``eval_freq`` PAMDP steps, into
    ``agent.eval_history``, ``eval.csv`` and ``best_model.zip`` (the best so far).

    A log that already has rows (a resumed run) is appended to, and its best and wall time
    carry on.

    :param agent: the agent; its ``eval_history`` is restarted.
    :param env: the evaluation environment.
    :param eval_freq: PAMDP steps between evaluations.
    :param n_episodes: episodes per evaluation.
    :param log_path: directory for ``eval.csv`` and ``best_model.zip``, or ``None``.
    :param callback: see :class:`pamdp.evaluation_types.EvaluationCallback`.
    :param record: also called with ``(timesteps, evaluation)``, e.g. to log to TensorBoard.
    """

    def __init__(
        self,
        agent: EvaluatedAgent,
        env: gym.Env,
        eval_freq: int,
        n_episodes: int,
        log_path: str | os.PathLike | None,
        callback: EvaluationCallback | None = None,
        record: Callable[[int, Evaluation], None] | None = None,
    ) -> None:
        eval_freq = positive_int("eval_freq", eval_freq)
        self.agent, self.env, self.freq, self.n_episodes = agent, env, eval_freq, n_episodes
        self.callback, self.record = callback, record
        self.log_path = Path(log_path) if log_path is not None else None
        self.log = EvalLog(self.log_path / "eval.csv") if self.log_path is not None else None
        rows = self.log.rows if self.log is not None else []
        self.last = rows[-1]["timesteps"] if rows else None
        self.best = max((row["mean_return"] for row in rows), default=-math.inf)
        self.started = time.perf_counter() - (rows[-1]["wall_time_s"] if rows else 0.0)
        self._seed = None if agent.seed is None else agent.seed + 10_000
        self.stopped = False
        agent.eval_history = []

    def maybe_evaluate(self, force: bool = False) -> None:
        """Evaluate if ``eval_freq`` steps have passed (or, with ``force``, if any have)."""
        now = self.agent.num_timesteps
        due = self.last is None or now - self.last >= self.freq
        if not (due or (force and now != self.last)):
            return
        self.last = now
        result = evaluate_pamdp_policy(
            lambda obs: self.agent.predict(obs, True)[0], self.env, self.n_episodes, self._seed
        )
        self._seed = None  # seed the evaluation stream once, then let it continue
        self.agent.eval_history.append((now, result))
        if self.record is not None:
            self.record(now, result)
        if self.log is not None:
            self.log.append(now, result, time.perf_counter() - self.started)
        if result.mean_return > self.best:
            self.best = result.mean_return
            if self.log_path is not None:
                self.agent.save(self.log_path / "best_model.zip")
        if self.callback is not None and self.callback(self.agent, now, result) is False:
            self.stopped = True
