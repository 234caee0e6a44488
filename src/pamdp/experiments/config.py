"""The configuration of ``pamdp train``: the schema Hydra checks the YAML against, the presets
filled into it, and the checks of values the schema's types let through.

What each key means is written beside its default in ``conf/train.yaml``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
from omegaconf import MISSING, DictConfig, OmegaConf

from pamdp.algos import Pair
from pamdp.checks import positive_int
from pamdp.envs import find_spec
from pamdp.experiments.methods import METHODS, Method, uses_pair
from pamdp.presets import PRESETS, env_factory, load_preset, sb3_arguments
from pamdp.save_util import import_object


# --- the schema -----------------------------------------------------------------------------
@dataclasses.dataclass
class EnvConfig:
    """The environment: a registered Gymnasium id (``"module:Id"`` imports ``module`` first)
    and keyword arguments for ``gymnasium.make``."""

    id: str = MISSING
    kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: ``"module:Class"`` of a Gymnasium wrapper applied to every environment of the run.
    wrapper: str | None = None


@dataclasses.dataclass
class AgentConfig:
    """One SB3 agent of a hybrid pair: its registered name and its constructor's arguments."""

    name: str = MISSING
    kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class AlgoConfig:
    """The method: ``name`` selects it in :data:`~pamdp.experiments.methods.METHODS`,
    ``label`` names it in output paths, ``kwargs`` are the method's own arguments."""

    name: str = MISSING
    label: str = MISSING
    kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class TrainConfig:
    """The top-level keys of ``pamdp train`` (values and their meaning: ``conf/train.yaml``)."""

    env: EnvConfig = MISSING
    algo: AlgoConfig = MISSING
    discrete: AgentConfig = MISSING
    continuous: AgentConfig = MISSING
    name: str = MISSING
    preset: str = MISSING
    seed: int = MISSING
    total_timesteps: int | None = None
    turn_steps: Any = None
    partner_exploration: str | None = None
    partner_epsilon: Any = None
    reward_scale: float | None = None
    normalize: Any = None
    share_experience: bool | None = None
    greedy_targets: bool | None = None
    n_envs: int | None = None
    eval_freq: int | None = None
    n_eval_episodes: int = MISSING
    device: str = MISSING
    torch_threads: int = MISSING
    include_action: bool = MISSING
    save_replay_buffer: bool = MISSING
    verbose: int = MISSING


class ConfigError(ValueError):
    """A configuration value that cannot be trained with."""


def sb3_kwargs(node: Any) -> dict[str, Any]:
    """A node of keyword arguments (``discrete.kwargs``, ``env.kwargs``, ...) ready for a
    constructor (:func:`pamdp.presets.sb3_arguments`)."""
    return sb3_arguments(OmegaConf.to_container(node, resolve=True) if node is not None else {})


# --- presets --------------------------------------------------------------------------------
#: PAMDP steps of a run when neither ``total_timesteps`` nor the preset gives a budget.
DEFAULT_TIMESTEPS = 100_000
#: ``eval_freq: null`` evaluates about this many times per run, and never less than
#: ``MIN_EVAL_FREQ`` steps apart: an evaluation of a long-episode domain (Moving's episodes last
#: up to 201 steps) costs as much as thousands of training steps.
DEFAULT_EVALUATIONS = 10
MIN_EVAL_FREQ = 10_000
#: The :class:`pamdp.HybridPolicy` options a preset may set (each a top-level key here).
PRESET_OPTIONS = (
    "turn_steps", "partner_exploration", "partner_epsilon", "reward_scale", "normalize",
    "share_experience", "greedy_targets", "n_envs",
)


def apply_preset(cfg: DictConfig) -> DictConfig:
    """The run's configuration with its preset (:mod:`pamdp.presets`) filled in.

    What the command line or the YAML sets explicitly wins: the preset only fills
    ``discrete.kwargs`` and ``continuous.kwargs`` (merged key by key under the given ones),
    the pairing keys left ``null`` (``turn_steps``, ``partner_exploration``,
    ``partner_epsilon``, ``reward_scale``, ``normalize``, ``share_experience``,
    ``greedy_targets``, ``n_envs``), ``env.wrapper`` and ``total_timesteps``; ``eval_freq``
    left ``null`` becomes a tenth of the budget (at least 10,000 steps). Methods other than
    the hybrid pair have no presets; for them only the defaults of the budget and ``n_envs``
    apply.

    :raises ConfigError: for an unknown preset, a missing or malformed preset file, or a preset
        option ``pamdp train`` does not know.
    """
    resolved = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    name, path = resolved.preset, None
    if str(name).endswith((".yaml", ".yml")):
        name, path = "tuned", name  # a preset file of one's own, e.g. a study's best.yaml
    elif name not in PRESETS:
        raise ConfigError(
            f"preset={name!r} is unknown; choose one of {list(PRESETS)} or give a preset file "
            "(a path ending in .yaml)."
        )
    total_timesteps = None
    if uses_pair(resolved.algo.name):
        pair = Pair(resolved.discrete.name, resolved.continuous.name).id
        try:
            preset = load_preset(resolved.env.id, pair, name, path=path)
        except ValueError as e:
            raise ConfigError(f"preset={resolved.preset}: {e}") from e
        if path is not None and not preset.tuned_pair:
            raise ConfigError(f"preset={path}: the file has no block for the pair {pair!r}.")
        unknown = sorted(set(preset.hybrid) - set(PRESET_OPTIONS))
        if unknown:
            raise ConfigError(
                f"preset={resolved.preset} ({preset.source}) sets hybrid.{unknown[0]}, which "
                f"pamdp train does not take from presets (it takes {list(PRESET_OPTIONS)})."
            )
        for role in ("discrete", "continuous"):
            given = resolved[role].kwargs
            resolved[role].kwargs = OmegaConf.merge(getattr(preset, role), given)
        for key in PRESET_OPTIONS:
            if resolved[key] is None and key in preset.hybrid:
                resolved[key] = preset.hybrid[key]
        if resolved.env.get("wrapper") is None and preset.env_wrapper is not None:
            resolved.env.wrapper = preset.env_wrapper
        total_timesteps = preset.total_timesteps
    if resolved.total_timesteps is None:
        resolved.total_timesteps = total_timesteps or DEFAULT_TIMESTEPS
    if resolved.n_envs is None:
        resolved.n_envs = 1
    if resolved.eval_freq is None:
        resolved.eval_freq = max(MIN_EVAL_FREQ, resolved.total_timesteps // DEFAULT_EVALUATIONS)
    return resolved


# --- validation -----------------------------------------------------------------------------
def check_config(cfg: DictConfig) -> None:
    """Reject values the schema's types let through but training cannot use.

    :raises ConfigError: naming the key and the accepted values.
    """
    _check_keys(cfg)
    positive = ("total_timesteps", "n_envs", "eval_freq", "n_eval_episodes", "torch_threads")
    for key in positive:
        if cfg[key] is None:
            raise ConfigError(f"{key} is not set (apply_preset fills it in from the preset).")
        try:
            positive_int(key, cfg[key])
        except ValueError as e:
            raise ConfigError(str(e)) from None
    if cfg.seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {cfg.seed}.")
    steps = cfg.turn_steps
    pair = OmegaConf.to_container(steps) if OmegaConf.is_list(steps) else None
    valid = (
        steps is None
        or (isinstance(steps, int) and not isinstance(steps, bool) and steps >= 1)
        or (
            pair is not None
            and len(pair) == 2
            and all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in pair)
        )
    )
    if not valid:
        raise ConfigError(
            "turn_steps must be null, a positive integer or a pair [discrete, continuous] of "
            f"positive integers, got {OmegaConf.to_container(steps) if pair else steps!r}."
        )
    if cfg.normalize is not None:
        from pamdp.hybrid.normalization import Normalization  # imports SB3: only when needed

        normalize = cfg.normalize
        try:
            Normalization.parse(
                OmegaConf.to_container(normalize) if OmegaConf.is_config(normalize) else normalize
            )
        except ValueError as e:
            raise ConfigError(str(e)) from None
    get_method(cfg.algo.name)


def _check_keys(cfg: DictConfig) -> None:
    # `+key=value` bypasses the schema's struct flag, so check the keys themselves.
    schemas = {
        "": TrainConfig,
        "env": EnvConfig,
        "algo": AlgoConfig,
        "discrete": AgentConfig,
        "continuous": AgentConfig,
    }
    for path, schema in schemas.items():
        node = cfg[path] if path else cfg
        names = [f.name for f in dataclasses.fields(schema)]
        unknown = [key for key in node if key not in names]
        if unknown:
            where = f"{path}." if path else ""
            raise ConfigError(
                f"Unknown key {where}{unknown[0]}; {path or 'the top level'} has the keys "
                f"{', '.join(names)}."
            )


def get_method(name: str) -> Method:
    """The registered :class:`~pamdp.experiments.methods.Method` called ``name``.

    :raises ConfigError: for an unknown name.
    """
    try:
        return METHODS[name]
    except KeyError:
        raise ConfigError(
            f"algo.name={name!r} is not a registered method; choose one of {sorted(METHODS)}."
        ) from None


def make_env_factory(cfg: DictConfig) -> Callable[[], Any]:
    """A picklable function making one environment of the run.

    :raises ConfigError: if ``env.id`` is not a registered environment.
    """
    try:
        find_spec(cfg.env.id)
    except (gym.error.Error, ImportError) as e:
        raise ConfigError(f"env.id={cfg.env.id!r}: {e}") from e
    wrapper = cfg.env.get("wrapper")
    if wrapper is not None:
        try:
            import_object(wrapper)
        except ValueError as e:
            raise ConfigError(f"env.wrapper: {e}") from e
    return env_factory(cfg.env.id, wrapper, sb3_kwargs(cfg.env.kwargs))


# --- what identifies a run ------------------------------------------------------------------
#: Keys that change how fast a run goes but not its numbers; they may differ on resume.
RESUMABLE_CHANGES = frozenset({"device", "torch_threads", "verbose", "save_replay_buffer"})


def fingerprint(cfg: DictConfig) -> dict[str, Any]:
    """What identifies a run: its resolved configuration without :data:`RESUMABLE_CHANGES`
    (``checkpoint.json`` keeps it; a resumed run must have the same)."""
    config = OmegaConf.to_container(cfg, resolve=True)
    return {k: v for k, v in config.items() if k not in RESUMABLE_CHANGES}


#: The configuration keys that say which run it is, in the order a difference is reported.
IDENTITY_KEYS = ("env.id", "algo.name", "discrete.name", "continuous.name", "seed")


def differences(old: Mapping[str, Any], new: Mapping[str, Any], prefix: str = "") -> list[str]:
    """``key: old there, new here`` for every key whose value differs, nested keys dotted.

    What identifies a run comes first (:data:`IDENTITY_KEYS`), then shallow keys before nested
    ones: a message that shows only the first few names the difference that matters most. A key
    one side lacks and the other has at ``None`` is no difference: a key added to the schema
    since the run started, left at its null default, does not stop it from resuming.
    """
    found = []
    for key in sorted(set(old) | set(new), key=str):
        if (key not in old and new[key] is None) or (key not in new and old[key] is None):
            continue
        a, b = old.get(key, "<unset>"), new.get(key, "<unset>")
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            found += differences(a, b, f"{prefix}{key}.")
        elif a != b:
            found.append(f"{prefix}{key}: {a!r} there, {b!r} here")
    def rank(change: str) -> tuple[int, int]:
        key = change.partition(":")[0]
        identity = IDENTITY_KEYS.index(key) if key in IDENTITY_KEYS else len(IDENTITY_KEYS)
        return identity, key.count(".")

    return sorted(found, key=rank)
