"""What every pamdp agent is: :class:`PamdpAgent` (the ``learn``/``predict``/``save``/``load``/
``evaluate`` contract of :class:`pamdp.HybridPolicy` and the baselines), and the small pieces
every agent's constructor and ``learn`` use."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pamdp.evaluation import evaluate_pamdp_policy
from pamdp.evaluation_types import Evaluation, EvaluationCallback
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


class PamdpAgent(ABC):
    """What every pamdp agent promises: train with :meth:`learn`, act with :meth:`predict`,
    round-trip through :meth:`save` and :meth:`load`, and be scored with :meth:`evaluate` (done
    here in terms of ``predict``).

    Subclasses (:class:`pamdp.HybridPolicy`, the baselines) implement the four abstract methods
    (and :meth:`close` where they hold something open) and keep ``eval_history``, the
    ``(timesteps, Evaluation)`` pairs of the last ``learn`` call, and ``num_timesteps``, the
    PAMDP steps trained so far. ``tests/test_agent_contract.py`` checks the contract on every
    agent.
    """

    eval_history: list[tuple[int, Evaluation]]
    seed: int | None
    num_timesteps: int  # PAMDP steps trained so far

    @abstractmethod
    def learn(
        self,
        total_timesteps: int,
        *,
        eval_env: EnvSpec | None = None,
        eval_freq: int = 10_000,
        n_eval_episodes: int = 10,
        eval_log_path: str | Path | None = None,
        callback: EvaluationCallback | None = None,
        progress_bar: bool = False,
    ) -> PamdpAgent:
        """Train for ``total_timesteps`` PAMDP steps, evaluating every ``eval_freq`` steps in
        ``eval_env`` (if given) into :attr:`eval_history` and ``eval_log_path``; ``callback``
        returning ``False`` after an evaluation stops training. Returns ``self``."""

    @abstractmethod
    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]:
        """``(action, None)``: the PAMDP action ``(k, params)`` for one observation, or a list
        of them for a batch ``(n, obs_dim)``."""

    @abstractmethod
    def save(self, path: str | Path) -> None:
        """Save the agent to one zip file that :meth:`load` reads back."""

    @classmethod
    @abstractmethod
    def load(cls, path: str | Path, env: EnvSpec | None = None, **kwargs: Any) -> PamdpAgent:
        """The agent saved at ``path``, acting (and able to go on training) in ``env``."""

    def close(self) -> None:  # noqa: B027  (a hook: most agents hold nothing to close)
        """Release what the agent holds open, such as its training environments."""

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
