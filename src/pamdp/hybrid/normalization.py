"""Observation and reward normalisation of the two views, as Stable-Baselines3's
``VecNormalize`` does for one agent.

Each view has its own running statistics (:class:`ViewStatistics`): the mean and variance of the
state ``s`` it observes and the variance of its discounted return. They are updated only while
that view's agent learns, by :class:`ViewNormalize`, the ``VecNormalize`` each agent learns
through; the other agent's partner queries and :meth:`pamdp.HybridPolicy.predict` normalise with
them (:func:`normalize_observation`) and never update them. The one-hot of ``k`` that the
parameter view appends to ``s`` is passed through unnormalised: its statistics would follow the
discrete agent's action frequencies, and an action it rarely takes would be scaled by up to
``1 / sqrt(epsilon)`` (then clipped) instead of being a 1.

Example::

    >>> import pamdp
    >>> agent = pamdp.HybridPolicy("PamdpBandit-v0", "ppo", "sac", normalize=True, seed=0)
    >>> agent.learn(2_000)                                               # doctest: +SKIP
    >>> agent.statistics["continuous"].obs.mean.shape   # the state's 3 features, not the one-hot
    (3,)
    >>> agent.save("agent.zip")          # the statistics go with it  # doctest: +SKIP

Reference: Stable-Baselines3's ``VecNormalize`` (the running statistics and the reward scaling
by the standard deviation of the discounted return), after OpenAI Baselines.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from pamdp.algos import ROLES, Role


@dataclasses.dataclass(frozen=True)
class Normalization:
    """What :class:`pamdp.HybridPolicy` normalises, with ``VecNormalize``'s meaning and
    defaults.

    :param norm_obs: normalise the state each agent observes by its view's running mean and
        standard deviation.
    :param norm_reward: divide the rewards each agent learns from by the running standard
        deviation of its view's discounted return (discounted with that agent's ``gamma``).
    :param clip_obs: bound of the normalised state features.
    :param clip_reward: bound of the normalised rewards.
    :param epsilon: added to the variances before the square root.
    """

    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0
    epsilon: float = 1e-8

    @classmethod
    def parse(cls, value: Any) -> Normalization | None:
        """The normalisation ``normalize=value`` asks for, or ``None`` for none.

        :param value: ``False`` or ``None`` (none), ``True`` (observations and rewards),
            ``"obs"``, ``"reward"``, or a mapping of this class's fields (the others keep
            their defaults).
        :raises ValueError: for any other value, naming it.
        """
        if value is None or value is False:
            return None
        if value is True:
            return cls()
        if value == "obs":
            return cls(norm_reward=False)
        if value == "reward":
            return cls(norm_obs=False)
        if not isinstance(value, Mapping):
            raise ValueError(
                "normalize must be true, false, 'obs', 'reward' or a mapping of "
                f"{[f.name for f in dataclasses.fields(cls)]}, got {value!r}."
            )
        names = [f.name for f in dataclasses.fields(cls)]
        for key in value:
            if key == "gamma":
                raise ValueError(
                    "normalize.gamma is not an option: each view discounts its return with its "
                    "own agent's gamma (set the agent's gamma instead)."
                )
            if key not in names:
                raise ValueError(f"normalize has no key {key!r}; its keys are {names}.")
        for key in ("norm_obs", "norm_reward"):
            if not isinstance(value.get(key, True), bool):
                raise ValueError(f"normalize.{key} must be true or false, got {value[key]!r}.")
        for key in ("clip_obs", "clip_reward", "epsilon"):
            number = value.get(key, 1.0)
            if isinstance(number, bool) or not isinstance(number, int | float) or not (
                math.isfinite(number) and number > 0
            ):
                raise ValueError(
                    f"normalize.{key} must be a positive finite number, got {number!r}."
                )
        settings = cls(**{k: float(v) if k not in ("norm_obs", "norm_reward") else v
                          for k, v in value.items()})
        return settings if settings.norm_obs or settings.norm_reward else None

    def to_meta(self) -> dict[str, Any]:
        """The JSON form (:meth:`parse` reads it back)."""
        return dataclasses.asdict(self)


class StateStatistics(RunningMeanStd):
    """SB3's ``RunningMeanStd`` of the first ``n_features`` of each observation (the state
    ``s``); the features after them (the parameter view's one-hot of ``k``) do not count."""

    def __init__(self, n_features: int) -> None:
        super().__init__(shape=(n_features,))

    def update(self, arr: np.ndarray) -> None:
        super().update(np.asarray(arr)[..., : self.mean.shape[0]])


@dataclasses.dataclass
class ViewStatistics:
    """The running statistics of one view.

    :param obs: of the state the view's agent observes.
    :param ret: of the view's discounted return (only its variance scales the rewards).
    """

    obs: StateStatistics
    ret: RunningMeanStd

    @classmethod
    def new(cls, n_features: int) -> ViewStatistics:
        return cls(StateStatistics(n_features), RunningMeanStd(shape=()))

    def to_meta(self) -> dict[str, Any]:
        """The JSON form (floats survive JSON exactly)."""
        return {
            "obs_mean": self.obs.mean.tolist(),
            "obs_var": self.obs.var.tolist(),
            "obs_count": float(self.obs.count),
            "return_mean": float(self.ret.mean),
            "return_var": float(self.ret.var),
            "return_count": float(self.ret.count),
        }

    @classmethod
    def from_meta(cls, meta: Any, n_features: int, where: str) -> ViewStatistics:
        """The statistics :meth:`to_meta` wrote.

        :param where: the file, member and key they come from, named in the message.
        :raises ValueError: naming the key whose value is missing, of the wrong shape, not
            finite, a negative variance or a count that is not positive.
        """
        if not isinstance(meta, Mapping):
            raise ValueError(f"{where} must be a JSON object of running statistics.")
        shapes = {"obs_mean": (n_features,), "obs_var": (n_features,), "obs_count": (),
                  "return_mean": (), "return_var": (), "return_count": ()}
        values = {}
        for key, shape in shapes.items():
            if key not in meta:
                raise ValueError(f"{where}.{key} is missing.")
            try:
                value = np.asarray(meta[key], dtype=np.float64)
            except (TypeError, ValueError):
                value = None
            if value is None or value.shape != shape:
                got = "not numbers" if value is None else f"shape {value.shape}"
                raise ValueError(f"{where}.{key} must have shape {shape}, got {got}.")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{where}.{key} must be finite, got {meta[key]!r}.")
            if key.endswith("_var") and np.any(value < 0):
                raise ValueError(f"{where}.{key} is a variance and cannot be negative.")
            if key.endswith("_count") and value <= 0:
                raise ValueError(f"{where}.{key} must be positive, got {meta[key]!r}.")
            values[key] = value
        statistics = cls.new(n_features)
        statistics.obs.mean, statistics.obs.var = values["obs_mean"], values["obs_var"]
        statistics.obs.count = float(values["obs_count"])
        statistics.ret.mean, statistics.ret.var = values["return_mean"], values["return_var"]
        statistics.ret.count = float(values["return_count"])
        return statistics


def normalize_observation(
    obs: np.ndarray, statistics: RunningMeanStd, settings: Normalization
) -> np.ndarray:
    """``obs`` (one or a batch) with its first features, the state, normalised by
    ``statistics`` and clipped; the rest unchanged. The statistics are not updated."""
    n = statistics.mean.shape[0]
    out = np.array(obs, dtype=np.float32)
    scale = np.sqrt(statistics.var + settings.epsilon)
    out[..., :n] = np.clip((out[..., :n] - statistics.mean) / scale, -settings.clip_obs,
                           settings.clip_obs)
    return out


class ViewNormalize(VecNormalize):
    """The ``VecNormalize`` one agent learns through: its view, with the view's statistics.

    SB3's algorithms recognise it as their ``VecNormalize`` (off-policy agents store raw
    observations and rewards and normalise replay samples with the current statistics).

    :param view: the agent's view.
    :param settings: what to normalise.
    :param statistics: the view's statistics, shared with :class:`pamdp.HybridPolicy`.
    """

    def __init__(self, view: VecEnv, settings: Normalization, statistics: ViewStatistics):
        super().__init__(
            view,
            norm_obs=settings.norm_obs,
            norm_reward=settings.norm_reward,
            clip_obs=settings.clip_obs,
            clip_reward=settings.clip_reward,
            epsilon=settings.epsilon,
        )
        self.settings = settings
        self.obs_rms, self.ret_rms = statistics.obs, statistics.ret

    def hand_over(self) -> None:
        """Start the discounted returns afresh: the other agent stepped the environments since
        this view last did, so its running returns belong to episodes that went on without it."""
        self.returns = np.zeros(self.num_envs)

    def _normalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        return normalize_observation(obs, obs_rms, self.settings)

    def _unnormalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        n = obs_rms.mean.shape[0]
        out = np.array(obs, dtype=np.float64)
        out[..., :n] = out[..., :n] * np.sqrt(obs_rms.var + self.epsilon) + obs_rms.mean
        return out


def normalization_from_meta(
    meta: Any, n_features: int
) -> tuple[Normalization | None, dict[Role, ViewStatistics]]:
    """The ``normalization`` entry of ``hybrid.json`` (``None`` or absent in a checkpoint
    saved without normalisation, or before it existed)."""
    if meta is None:
        return None, {role: ViewStatistics.new(n_features) for role in ROLES}
    if not isinstance(meta, dict) or "settings" not in meta:
        raise ValueError("normalization must be null or an object with 'settings'.")
    try:
        settings = Normalization.parse(meta["settings"])
    except ValueError as e:
        raise ValueError(f"normalization.settings: {e}") from None
    if settings is None:
        raise ValueError("normalization.settings normalise nothing; save them as null.")
    statistics = {
        role: ViewStatistics.from_meta(meta.get(role), n_features, f"normalization.{role}")
        for role in ROLES
    }
    return settings, statistics
