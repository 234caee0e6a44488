"""Hyperparameter presets for :class:`pamdp.HybridPolicy`, as data (rl-zoo3 style).

A preset says, for one environment and one pair, everything a run needs beyond the choice of
algorithms: the SB3 keyword arguments of each agent, the pair's coordination (turns, which
partner explores) and the step budget it was tuned for. Four presets exist:

- ``"tuned"``: read from ``pamdp/hyperparams/<env id>.yaml``. Each file names the environment's
  ``default_pair`` (what ``pamdp train`` trains when no pair is named), has a ``default:`` block
  that applies to every pair of that environment and one block per pair (``ppo-sac:``), merged
  over the default key by key. Keys of a block: ``total_timesteps``, ``env_wrapper`` (a
  ``module:Class`` wrapper applied to every environment of the run), ``hybrid``
  (:class:`pamdp.HybridPolicy` keyword arguments), ``discrete`` and ``continuous`` (SB3
  keyword arguments). ``pamdp tune`` writes blocks in this format. A pair block at the top
  level has met its floor on fresh seeds (the docs' results page has the figures).
- ``"experimental"``: the blocks under the file's ``experimental:`` key, which have not (yet) met
  a floor on fresh seeds; a pair without one falls back to its ``"tuned"`` block.
- ``"paper"``: the protocol of the paper's reference implementation, for every environment and
  pair: SB3's defaults, both partners sampling (``partner_exploration="both"``) and equal
  turns of 2048 steps.
- ``"none"``: nothing; pamdp's and SB3's defaults.

Example::

    >>> import pamdp
    >>> preset = pamdp.load_preset("Platform-v0", "dqn-sac")
    >>> agent = pamdp.HybridPolicy("Platform-v0", **preset.policy_kwargs(), seed=0)
    >>> agent.learn(preset.total_timesteps)                                  # doctest: +SKIP
"""

from __future__ import annotations

import copy
import importlib
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from pamdp.algos import Pair
from pamdp.checks import positive_int
from pamdp.save_util import import_object

if TYPE_CHECKING:
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.utils import LinearSchedule

#: The names :func:`load_preset` accepts.
PRESETS = ("tuned", "experimental", "paper", "none")
#: The keys a preset block may have.
BLOCK_KEYS = ("total_timesteps", "env_wrapper", "hybrid", "discrete", "continuous")
#: The top-level keys of a preset file that are not blocks.
FILE_KEYS = ("default_pair", "experimental")
#: The pair ``pamdp train`` trains on an environment whose preset file names none.
DEFAULT_PAIR = "ppo-sac"
#: The preset file of the environments without one of their own, in :func:`preset_directory`:
#: blocks meant to work across domains (each is checked on domains it was not chosen on; the
#: docs' results page has the figures).
GENERIC_PRESET_FILE = "generic.yaml"
_PAPER: dict[str, Any] = {
    "hybrid": {"partner_exploration": "both", "turn_steps": 2048},
}


@dataclass(frozen=True)
class Preset:
    """The settings of one pair on one environment (see the module docstring).

    :param name: which preset (``"tuned"``, ``"experimental"``, ``"paper"``, ``"none"``).
    :param env_id: the environment.
    :param pair: ``"<discrete>-<continuous>"``, e.g. ``"ppo-sac"``.
    :param total_timesteps: the PAMDP-step budget the preset was made for, or ``None``.
    :param env_wrapper: ``"module:Class"`` of a wrapper for every environment, or ``None``.
    :param hybrid: :class:`pamdp.HybridPolicy` keyword arguments.
    :param discrete: SB3 keyword arguments of the discrete agent.
    :param continuous: SB3 keyword arguments of the continuous agent.
    :param source: the file it was read from, or ``None``.
    :param tuned_pair: whether the file has a block for this pair in the preset's section
        (otherwise only its ``default:`` block applied).
    """

    name: str
    env_id: str
    pair: str
    total_timesteps: int | None = None
    env_wrapper: str | None = None
    hybrid: dict[str, Any] = field(default_factory=dict)
    discrete: dict[str, Any] = field(default_factory=dict)
    continuous: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None
    tuned_pair: bool = False

    @property
    def n_timesteps(self) -> int | None:
        """Deprecated name of :attr:`total_timesteps`."""
        warnings.warn("Preset.n_timesteps is now Preset.total_timesteps.", DeprecationWarning,
                      stacklevel=2)
        return self.total_timesteps

    @property
    def algorithms(self) -> tuple[str, str]:
        pair = Pair.parse(self.pair)
        return pair.discrete, pair.continuous

    def policy_kwargs(
        self,
        discrete: Mapping[str, Any] | None = None,
        continuous: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Keyword arguments of :class:`pamdp.HybridPolicy`: ``discrete``, ``continuous`` (as
        ``(name, kwargs)``) and the coordination options.

        :param discrete: SB3 keyword arguments that replace the preset's of the same name.
        :param continuous: likewise for the continuous agent.
        """
        names = self.algorithms
        kwargs = {k: _tuples(v) if k == "turn_steps" else v for k, v in self.hybrid.items()}
        for name, role, extra in zip(names, ("discrete", "continuous"), (discrete, continuous)):
            merged = {**getattr(self, role), **(extra or {})}
            kwargs[role] = (name, sb3_arguments(merged))
        return kwargs

    def make_env(self, **kwargs: Any) -> gym.Env:
        """One environment of this preset: ``gym.make(env_id)`` with its ``env_wrapper``."""
        return self.env_factory(**kwargs)()

    def env_factory(self, **kwargs: Any) -> Callable[[], gym.Env]:
        """A picklable function making :meth:`make_env`'s environment."""
        return env_factory(self.env_id, self.env_wrapper, kwargs)


@dataclass(frozen=True)
class _EnvFactory:
    env_id: str
    wrapper: str | None
    kwargs: Mapping[str, Any]

    def __call__(self) -> gym.Env:
        importlib.import_module("pamdp")  # registers the environments in a fresh process
        env = gym.make(self.env_id, **self.kwargs)
        return import_object(self.wrapper)(env) if self.wrapper else env


def env_factory(
    env_id: str, wrapper: str | None = None, kwargs: Mapping[str, Any] | None = None
) -> Callable[[], gym.Env]:
    """A picklable function making ``gym.make(env_id, **kwargs)``, wrapped in ``wrapper``
    (``"module:Class"``) if given."""
    return _EnvFactory(env_id, wrapper, dict(kwargs or {}))


def preset_directory() -> Path:
    """The folder of the packaged tuned-preset files, one ``<env id>.yaml`` per environment."""
    return Path(str(resources.files("pamdp") / "hyperparams"))


def preset_file(env_id: str) -> Path:
    """The tuned-preset file of ``env_id`` (it need not exist)."""
    return preset_directory() / f"{env_id}.yaml"


def generic_preset_file() -> Path:
    """The preset file of every environment that has none of its own
    (:data:`GENERIC_PRESET_FILE`)."""
    return preset_directory() / GENERIC_PRESET_FILE


def env_preset_file(env_id: str) -> Path:
    """The preset file ``preset=tuned`` reads for ``env_id``: its own
    (``<env id>.yaml``; a ``"module:Id"`` is looked up by its ``Id``), else the generic one."""
    own = preset_file(env_id.rpartition(":")[2])
    return own if own.exists() else generic_preset_file()


def load_preset(
    env_id: str, pair: str, name: str = "tuned", path: str | Path | None = None
) -> Preset:
    """The preset ``name`` for ``pair`` on ``env_id``.

    :param env_id: a registered environment id (``"Platform-v0"``).
    :param pair: ``"<discrete>-<continuous>"`` (``"ppo-sac"``).
    :param name: ``"tuned"``, ``"experimental"``, ``"paper"`` or ``"none"``.
    :param path: read the preset from this file instead of the packaged one.
    :raises ValueError: for an unknown preset name, a malformed pair, a missing tuned-preset
        file, or a file whose blocks have unknown keys or values of the wrong type.
    """
    if name not in PRESETS:
        raise ValueError(f"Unknown preset {name!r}; choose one of {list(PRESETS)}.")
    pair = Pair.parse(pair).id
    if name == "none":
        return Preset(name, env_id, pair)
    if name == "paper":
        return Preset(name, env_id, pair, **copy.deepcopy(_PAPER))
    source = Path(path) if path is not None else env_preset_file(env_id)
    blocks = read_preset_file(source)
    block = blocks.get(pair)
    if name == "experimental":
        block = experimental_blocks(source).get(pair, block)
    merged = _merge(blocks.get("default", {}), block or {})
    return Preset(name, env_id, pair, **merged, source=source, tuned_pair=block is not None)


def default_pair(env_id: str) -> str:
    """The pair ``pamdp train`` trains on ``env_id`` when none is named: the ``default_pair``
    of its packaged preset file, else :data:`DEFAULT_PAIR`.

    :raises ValueError: if the preset file is malformed.
    """
    return _read_file(env_preset_file(env_id)).get("default_pair", DEFAULT_PAIR)


def read_preset_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """The ``default`` block and the pair blocks (``"tuned"``) of a preset file, checked.

    :raises ValueError: naming the file and the problem.
    """
    document = _read_file(path)
    return {key: block for key, block in document.items() if key not in FILE_KEYS}


def experimental_blocks(path: str | Path) -> dict[str, dict[str, Any]]:
    """The pair blocks under a preset file's ``experimental:`` key, checked."""
    return _read_file(path).get("experimental", {})


def _read_file(path: str | Path) -> dict[str, Any]:
    import yaml

    path = Path(path)
    if not path.exists():
        if path.parent.resolve() != preset_directory().resolve():
            raise ValueError(f"The preset file {path} does not exist.")
        available = sorted(p.stem for p in preset_directory().glob("*.yaml"))
        raise ValueError(
            f"No tuned preset for this environment: {path} does not exist (presets exist for "
            f"{available}). Use preset=paper or preset=none, or write one with `pamdp tune`."
        )
    try:
        blocks = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as e:
        raise ValueError(f"{path} is not valid YAML: {e}") from e
    if not isinstance(blocks, dict):
        raise ValueError(f"{path} must map 'default' and pair names to blocks.")
    pair = blocks.get("default_pair", DEFAULT_PAIR)
    try:
        Pair.parse(pair)
    except ValueError as e:
        raise ValueError(f"{path}, default_pair: {e}") from None
    experimental = blocks.setdefault("experimental", {}) or {}
    blocks["experimental"] = experimental
    if not isinstance(experimental, dict):
        raise ValueError(f"{path}, experimental: must map pair names to blocks.")
    for name, block in blocks.items():
        if name not in FILE_KEYS:
            _check_block(path, name, block)
    for name, block in experimental.items():
        _check_block(path, f"experimental.{name}", block)
    return blocks


def _rename(mapping: dict[str, Any], old: str, new: str, where: str, section: str = "") -> None:
    """Read ``mapping[old]``, a deprecated name, as ``mapping[new]`` (with a warning); refuse
    a mapping that sets both."""
    if old not in mapping:
        return
    if new in mapping:
        sets = f"{section} sets" if section else "sets"
        raise ValueError(f"{where}: {sets} {new} and its deprecated name {old}; keep {new}.")
    prefix = f"{section}." if section else ""
    warnings.warn(f"{where}: {prefix}{old} is now {prefix}{new}.", DeprecationWarning,
                  stacklevel=3)
    mapping[new] = mapping.pop(old)


def _check_block(path: Path, pair: str, block: Any) -> None:
    where = f"{path}, block {pair!r}"
    if not isinstance(block, dict):
        raise ValueError(f"{where}: must be a mapping of {list(BLOCK_KEYS)}.")
    _rename(block, "n_timesteps", "total_timesteps", where)  # rl-zoo3's name, pamdp's before 0.2
    unknown = sorted(set(block) - set(BLOCK_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; a block has {list(BLOCK_KEYS)}.")
    for key in ("hybrid", "discrete", "continuous"):
        if not isinstance(block.get(key, {}), dict):
            raise ValueError(f"{where}: {key} must be a mapping of keyword arguments.")
    _rename(block.get("hybrid") or {}, "cycle_steps", "turn_steps", where, "hybrid")
    if block.get("total_timesteps") is not None:
        try:  # 1e5 in a file is a float; the budget goes on as an int
            block["total_timesteps"] = positive_int("total_timesteps", block["total_timesteps"])
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
    wrapper = block.get("env_wrapper")
    if wrapper is not None and (not isinstance(wrapper, str) or ":" not in wrapper):
        raise ValueError(f"{where}: env_wrapper must be 'module:Class', got {wrapper!r}.")


def _merge(default: Mapping[str, Any], block: Mapping[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(dict(default))
    for key, value in block.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **copy.deepcopy(value)}
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _tuples(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


#: SB3 arguments that take a schedule, written ``lin_<start>`` or ``anneal_<start>_<fraction>``
#: in presets and configurations. ``ent_coef`` takes one only for the on-policy agents (PPO,
#: A2C) of a :class:`pamdp.HybridPolicy`, which applies it itself (SB3 takes a number there).
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf", "ent_coef")


def sb3_arguments(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments read from YAML, ready for SB3: YAML has no tuples, and SB3 wants some
    top-level arguments (``train_freq``) as tuples, so top-level lists become tuples; and
    ``"lin_<start>"`` for a schedule (:data:`SCHEDULE_KEYS`, rl-zoo3's notation) becomes a
    linear decay from ``start`` to 0 over the run (over the agent's share of a
    :meth:`pamdp.HybridPolicy.learn` call, whose schedules run over the whole call);
    ``"anneal_<start>_<fraction>"`` holds ``start`` and decays linearly to 0 over the last
    ``fraction`` of the run (:class:`AnnealSchedule`).

    :raises ValueError: for a ``lin_`` or ``anneal_`` value that does not parse.
    """
    arguments = {}
    for key, value in kwargs.items():
        if key in SCHEDULE_KEYS and isinstance(value, str) and value.startswith("lin_"):
            value = linear_schedule(key, value)
        elif key in SCHEDULE_KEYS and isinstance(value, str) and value.startswith("anneal_"):
            value = AnnealSchedule.parse(key, value)
        arguments[key] = _tuples(copy.deepcopy(value))
    return arguments


def _positive_number_after(prefix: str, value: str) -> float | None:
    """The positive finite number that follows ``prefix`` in ``value``, or ``None``."""
    try:
        number = float(value.removeprefix(prefix)) if value.startswith(prefix) else math.nan
    except ValueError:
        return None
    return number if math.isfinite(number) and number > 0 else None


def linear_schedule(key: str, value: str) -> LinearSchedule:
    """``"lin_<start>"`` as SB3's linear schedule from ``start`` to 0.

    :raises ValueError: naming ``key`` if ``start`` is not a positive finite number.
    """
    from stable_baselines3.common.utils import LinearSchedule  # not on `import pamdp` (torch)

    start = _positive_number_after("lin_", value)
    if start is None:
        raise ValueError(
            f"{key}={value!r}: a schedule is written 'lin_<start>' with a positive start, e.g. "
            "'lin_3e-4' (a linear decay to 0 over the run)."
        )
    return LinearSchedule(start, 0.0, 1.0)


def action_noise(value: str, shape: tuple[int, ...]) -> NormalActionNoise:
    """``"normal_<sigma>"`` as SB3's Gaussian action noise of standard deviation ``sigma`` on
    every dimension of an action of ``shape``, in the agent's normalised ``[-1, 1]`` action
    units: what an off-policy continuous agent (TD3, DDPG, and SAC on top of its own sampling)
    adds to the actions it collects, not to the ones it evaluates or plays as a partner.

    >>> action_noise("normal_0.2", (3,))
    NormalActionNoise(mu=[0. 0. 0.], sigma=[0.2 0.2 0.2])

    :raises ValueError: unless ``sigma`` is a positive finite number.
    """
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise

    sigma = _positive_number_after("normal_", value)
    if sigma is None:
        raise ValueError(
            f"action_noise={value!r}: action noise is written 'normal_<sigma>' with a positive "
            "sigma, e.g. 'normal_0.1' (Gaussian noise of that standard deviation in [-1, 1] "
            "units)."
        )
    return NormalActionNoise(np.zeros(shape), np.full(shape, sigma))


@dataclass(frozen=True)
class AnnealSchedule:
    """An SB3 schedule that holds ``start`` and decays linearly to 0 over the last ``fraction``
    of the run, written ``"anneal_<start>_<fraction>"``: a learning rate that lets the policy
    settle at the end of training instead of moving until the last update.

    >>> schedule = AnnealSchedule.parse("learning_rate", "anneal_3e-4_0.25")
    >>> schedule(1.0), schedule(0.25), schedule(0.125), schedule(0.0)
    (0.0003, 0.0003, 0.00015, 0.0)
    """

    start: float
    fraction: float

    def __call__(self, progress_remaining: float) -> float:
        return self.start * min(1.0, max(0.0, progress_remaining) / self.fraction)

    @classmethod
    def parse(cls, key: str, value: str) -> AnnealSchedule:
        """``"anneal_<start>_<fraction>"``.

        :raises ValueError: naming ``key`` unless ``start > 0`` and ``0 < fraction <= 1``.
        """
        try:
            start, fraction = (float(part) for part in value[len("anneal_"):].split("_"))
        except ValueError:
            start = fraction = math.nan
        if not (math.isfinite(start) and start > 0 and 0 < fraction <= 1):
            raise ValueError(
                f"{key}={value!r}: an annealed schedule is written 'anneal_<start>_<fraction>' "
                "with a positive start and a fraction in (0, 1], e.g. 'anneal_3e-4_0.25' (3e-4, "
                "decaying to 0 over the last quarter of the run)."
            )
        return cls(start, fraction)
