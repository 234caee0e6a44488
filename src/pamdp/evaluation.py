"""Evaluating a PAMDP policy, and the ``eval.csv`` log of periodic evaluations."""

from __future__ import annotations

import csv
import io
import math
import numbers
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from pamdp.wrappers.adapters import as_pamdp_env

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


def positive_int(name: str, value: Any) -> int:
    """``value`` as an ``int`` if it is a positive whole number (``100``, ``np.int64(100)``,
    ``1e5``; not ``1.5``, ``True`` or ``"100"``).

    :raises ValueError: naming ``name`` and the value otherwise.
    """
    if (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and float(value).is_integer()
        and value >= 1
    ):
        return int(value)
    raise ValueError(f"{name} must be a positive integer, got {value!r}.")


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


EnvSpec = str | gym.Env | Callable[[], gym.Env]


def make_env(env: EnvSpec) -> gym.Env:
    """An environment from a registered id, an instance, or a function returning one.

    An environment with a Gymnasium ``OneOf`` action space comes back wrapped in
    :class:`pamdp.OneOfParameters` (:func:`pamdp.as_pamdp_env`), so every agent that makes its
    environments here accepts it.
    """
    if isinstance(env, str):
        made = gym.make(env)
    elif isinstance(env, gym.Env):
        made = env
    elif callable(env):
        made = env()
    else:
        raise TypeError(f"Expected an environment id, a gymnasium.Env or a factory, got {env!r}.")
    return as_pamdp_env(made)


class PamdpAgent:
    """What every pamdp agent shares: evaluation in terms of its ``predict``.

    Subclasses (:class:`pamdp.HybridPolicy`, the baselines) implement
    ``predict(observation, deterministic) -> (action, None)`` and ``save``, and keep
    ``eval_history``, the ``(timesteps, Evaluation)`` pairs of the last ``learn`` call.
    """

    eval_history: list[tuple[int, Evaluation]]
    seed: int | None
    num_timesteps: int  # PAMDP steps trained so far

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]:
        raise NotImplementedError

    def save(self, path: str | Path) -> None:
        raise NotImplementedError

    def _observation_batch(self, observation: Any) -> tuple[np.ndarray, bool]:
        """``observation`` as a float32 batch ``(n, obs_dim)``, and whether it was one state.

        :raises ValueError: for a shape other than ``(obs_dim,)`` or ``(n, obs_dim)``, an empty
            batch, or values that are NaN or infinite.
        """
        shape = tuple(self.observation_space.shape)
        try:
            obs = np.asarray(observation, np.float32)
        except (TypeError, ValueError) as e:
            raise ValueError(f"predict: the observation is not an array of numbers: {e}") from e
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if batch.ndim != 2 or batch.shape[1:] != shape:
            raise ValueError(
                f"predict: expected an observation of shape {shape} or a batch (n, {shape[0]}),"
                f" got shape {obs.shape}."
            )
        if len(batch) == 0:
            raise ValueError(f"predict: the batch of observations is empty (shape {obs.shape}).")
        bad = ~np.isfinite(batch)
        if bad.any():
            row, column = np.argwhere(bad)[0]
            where = f"entry {column}" if single else f"row {row}, entry {column}"
            raise ValueError(
                f"predict: the observation has a non-finite value ({batch[row, column]} at "
                f"{where})."
            )
        return batch, single

    def evaluate(
        self,
        env: EnvSpec,
        n_episodes: int = 10,
        deterministic: bool = True,
        seed: int | None = None,
    ) -> tuple[float, float]:
        """Mean and standard deviation of the return over ``n_episodes`` episodes."""
        result = self.evaluate_episodes(env, n_episodes, deterministic, seed)
        return result.mean_return, result.std_return

    def evaluate_episodes(
        self,
        env: EnvSpec,
        n_episodes: int = 10,
        deterministic: bool = True,
        seed: int | None = None,
    ) -> Evaluation:
        """Like :meth:`evaluate`, returning every episode's return, length and success."""
        return evaluate_pamdp_policy(
            lambda obs: self.predict(obs, deterministic)[0], make_env(env), n_episodes, seed
        )


class EvaluationCallback(Protocol):
    """``callback(agent, timesteps, evaluation)`` after each evaluation; ``False`` stops."""

    def __call__(self, agent: Any, timesteps: int, evaluation: Evaluation) -> bool | None: ...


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
    :param callback: see :class:`EvaluationCallback`.
    :param record: also called with ``(timesteps, evaluation)``, e.g. to log to TensorBoard.
    """

    def __init__(
        self,
        agent: PamdpAgent,
        env: gym.Env,
        eval_freq: int,
        n_episodes: int,
        log_path: str | os.PathLike | None,
        callback: EvaluationCallback | None = None,
        record: Callable[[int, Evaluation], None] | None = None,
    ) -> None:
        if eval_freq < 1:
            raise ValueError(f"eval_freq must be positive, got {eval_freq}.")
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
