"""What every pamdp agent is: :class:`PamdpAgent` (the ``learn``/``predict``/``evaluate``/
``save`` contract of :class:`pamdp.HybridPolicy` and the baselines), the evaluation callback
protocol, and the small pieces every agent's constructor and ``learn`` use."""

from __future__ import annotations

import numbers
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from pamdp.evaluation import Evaluation, evaluate_pamdp_policy
from pamdp.wrappers.adapters import as_pamdp_env

#: An environment as agents take it: a registered id, an instance, or a function making one.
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
        raise TypeError(
            f"Expected an environment id, a gymnasium.Env or a factory, got {env!r}."
        )
    return as_pamdp_env(made)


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


def make_progress_bar(total: int, unit: str = "step") -> Any:
    """A tqdm bar over ``total`` PAMDP steps (``unit="step"``) or episodes
    (``unit="episode"``).

    :raises ImportError: if tqdm is not installed.
    """
    try:
        from tqdm.auto import tqdm
    except ImportError as e:
        raise ImportError("progress_bar=True needs tqdm: `pip install 'pamdp[progress]'`.") from e
    return tqdm(total=total, unit=unit, desc="PAMDP steps" if unit == "step" else "episodes")


class EvaluationCallback(Protocol):
    """``callback(agent, timesteps, evaluation)`` after each evaluation; ``False`` stops."""

    def __call__(self, agent: Any, timesteps: int, evaluation: Evaluation) -> bool | None: ...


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
