"""``pamdp train``: the Hydra app that trains one run, or with ``-m`` a sweep of runs, into
resumable run directories.

A run directory holds

- ``.hydra/`` -- the composed configuration (Hydra's own files);
- ``eval.csv`` -- one row per periodic evaluation (:data:`pamdp.evaluation.EVAL_COLUMNS`);
- ``monitor/`` -- SB3 ``Monitor`` CSVs of the PAMDP training episodes, one per environment copy;
- ``tb/`` -- TensorBoard logs, one run per agent and session;
- ``best_model.zip`` (best evaluation so far), ``final_model.zip`` (end of training);
- ``checkpoint.zip`` and ``checkpoint.json`` -- the state after the latest evaluation: the
  agent, the number of PAMDP steps, the wall time so far, the Python/NumPy/torch random states
  and the run's configuration (and, with ``save_replay_buffer=true``, ``replay_<role>.pkl``);
- ``summary.json`` -- the run's status and results (:func:`summarize`), read by
  ``pamdp report``.

Every file is replaced atomically (written aside, then renamed), so a killed run never leaves a
half-written file. Running a configuration again in the same directory skips it if
``summary.json`` says ``finished``, and otherwise continues from the checkpoint: the agent, its
step count and schedules, the random states and the evaluation log carry on (the ``Monitor``
CSVs are cut back to the episodes the checkpoint covers, and their time column carries on).
Ctrl-C ends a run with ``status: interrupted`` and one line saying where it will resume; a
damaged checkpoint, or a directory holding another configuration's run, is refused and left as
it was. A resumed run is
not bit-identical to an uninterrupted one: the environments restart their episodes from the
seed, the turn that was in flight restarts, and on-policy rollouts or (without
``save_replay_buffer``) off-policy replay buffers collected before the checkpoint are lost; an
on-policy agent that resumes mid-rollout collects whole rollouts again, so its run can end up to
one rollout past ``total_timesteps``.

New algorithms plug in through :data:`ALGORITHMS`: one function that builds (or restores) the
agent, registered under the ``name`` of a YAML file in ``conf/algo/``.
"""

from __future__ import annotations

import base64
import contextlib
import csv
import dataclasses
import io
import json
import logging
import math
import os
import platform
import random
import shutil
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import hydra
import numpy as np
import stable_baselines3
import torch
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import MISSING, DictConfig, OmegaConf

from pamdp import __version__
from pamdp.evaluation import EVAL_COLUMNS, EvalLog
from pamdp.experiments import callbacks as sweep
from pamdp.hybrid import HybridPolicy
from pamdp.save_util import atomic_write_text

try:
    import fcntl
except ImportError:  # Windows: run directories are not locked
    fcntl = None

log = logging.getLogger(__name__)

CHECKPOINT_FORMAT = 1
#: Keys that change how fast a run goes but not its numbers; they may differ on resume.
_RESUMABLE_CHANGES = frozenset({"device", "torch_threads", "verbose", "save_replay_buffer"})


# --- configuration schema -------------------------------------------------------------------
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
    """The method: ``name`` selects the builder in :data:`ALGORITHMS`, ``label`` names the
    method in output paths, ``kwargs`` are the method's own arguments."""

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
    cycle_steps: Any = None
    partner_exploration: str | None = None
    partner_epsilon: Any = None
    reward_scale: float | None = None
    n_envs: int | None = None
    eval_freq: int = MISSING
    n_eval_episodes: int = MISSING
    device: str = MISSING
    torch_threads: int = MISSING
    include_action: bool = MISSING
    save_replay_buffer: bool = MISSING
    verbose: int = MISSING


ConfigStore.instance().store(name="train_schema", node=TrainConfig)
if not OmegaConf.has_resolver("pamdp_variant"):
    OmegaConf.register_new_resolver(
        "pamdp_variant",
        lambda *, _root_: sweep.variant_dir(_root_.hydra.sweep.dir, _root_.hydra.overrides.task),
    )


class ConfigError(ValueError):
    """A configuration value that cannot be trained with."""


class RunDirConflict(ValueError):
    """The run directory holds what this run cannot continue from: a run of another
    configuration, or a damaged checkpoint. The directory is left as it was."""


# --- algorithms -----------------------------------------------------------------------------
class Agent(Protocol):
    """What the runner needs from an agent (:class:`pamdp.HybridPolicy` is one)."""

    @property
    def num_timesteps(self) -> int: ...

    def learn(self, total_timesteps: int, **kwargs: Any) -> Any: ...

    def save(self, path: str | Path) -> None: ...

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]: ...


@dataclasses.dataclass(frozen=True)
class AgentContext:
    """Everything an :class:`Algorithm` builder may use.

    :param cfg: the run's configuration (:class:`TrainConfig`).
    :param env: a function making one environment of the run, or ``None`` when the agent is
        only loaded to act (``pamdp enjoy``).
    :param checkpoint: a file written by the agent's ``save`` to restore from, or ``None`` to
        build a new agent.
    :param tensorboard_log: directory for TensorBoard logs, or ``None``.
    :param monitor_dir: directory for the training episodes' ``Monitor`` CSVs, or ``None``.
    """

    cfg: DictConfig
    env: Callable[[], Any] | None
    checkpoint: Path | None
    tensorboard_log: str | None = None
    monitor_dir: str | None = None


@dataclasses.dataclass(frozen=True)
class Algorithm:
    """A method ``pamdp train`` can run.

    :param make: builds a new agent (``ctx.checkpoint is None``) or restores one; the agent's
        ``learn`` takes :meth:`pamdp.HybridPolicy.learn`'s keyword arguments ``eval_env``,
        ``eval_freq``, ``n_eval_episodes``, ``eval_log_path`` and ``callback``.
    :param uses_pair: whether the method is made of the ``discrete`` and ``continuous`` agents
        (otherwise ``summary.json`` records them as ``null``).
    """

    make: Callable[[AgentContext], Agent]
    uses_pair: bool = False


def _sb3_kwargs(node: Any) -> dict[str, Any]:
    from pamdp.presets import sb3_arguments

    return sb3_arguments(OmegaConf.to_container(node, resolve=True) if node is not None else {})


def make_hybrid(ctx: AgentContext) -> Agent:
    """Build or restore a :class:`pamdp.HybridPolicy` from the run's configuration."""
    cfg = ctx.cfg
    if ctx.env is None:
        return HybridPolicy.load(ctx.checkpoint, device=cfg.device)
    common = {
        "n_envs": cfg.n_envs,
        "seed": cfg.seed,
        "device": cfg.device,
        "tensorboard_log": ctx.tensorboard_log,
        "verbose": cfg.verbose,
    }
    if ctx.checkpoint is not None:
        return HybridPolicy.load(ctx.checkpoint, env=ctx.env, monitor_dir=ctx.monitor_dir, **common)
    cycle_steps = cfg.cycle_steps
    if cycle_steps is not None and not isinstance(cycle_steps, int):
        cycle_steps = tuple(cycle_steps)
    coordination = {
        key: cfg[key]
        for key in ("partner_exploration", "partner_epsilon", "reward_scale")
        if cfg[key] is not None
    }
    return HybridPolicy(
        ctx.env,
        discrete=(cfg.discrete.name, _sb3_kwargs(cfg.discrete.kwargs)),
        continuous=(cfg.continuous.name, _sb3_kwargs(cfg.continuous.kwargs)),
        cycle_steps=cycle_steps,
        include_action=cfg.include_action,
        monitor_dir=ctx.monitor_dir,
        **coordination,
        **common,
    )


def make_baseline(ctx: AgentContext) -> Agent:
    """Build or restore a baseline (:mod:`pamdp.baselines`) with the published
    hyperparameters for the run's environment, updated by ``algo.kwargs``
    (``domain_specific: false`` selects the vanilla variant)."""
    from pamdp.baselines import BASELINES, BaselineAgent, published_hyperparameters

    cfg = ctx.cfg
    if ctx.checkpoint is not None:
        return BaselineAgent.load(ctx.checkpoint, env=ctx.env, device=cfg.device)
    overrides = _sb3_kwargs(cfg.algo.kwargs)
    domain_specific = bool(overrides.pop("domain_specific", True))
    hyperparameters = published_hyperparameters(
        cfg.algo.name, cfg.env.id, domain_specific=domain_specific
    )
    hyperparameters.update(overrides)
    cls = BASELINES[cfg.algo.name]
    try:
        return cls(ctx.env, seed=cfg.seed, device=cfg.device, verbose=cfg.verbose,
                   **hyperparameters)
    except TypeError as e:
        raise ConfigError(f"algo.kwargs: invalid argument for {cls.__name__}: {e}") from e


#: ``algo.name`` -> how to build it. A new method is one entry here plus ``conf/algo/NAME.yaml``
#: (with ``name: NAME``, ``label: ...`` and ``kwargs: {...}``).
ALGORITHMS: dict[str, Algorithm] = {
    "hybrid": Algorithm(make_hybrid, uses_pair=True),
    **{name: Algorithm(make_baseline) for name in ("pdqn", "mpdqn", "paddpg", "qpamdp")},
}


def get_algorithm(name: str) -> Algorithm:
    """The registered :class:`Algorithm` called ``name``.

    :raises ConfigError: for an unknown name.
    """
    try:
        return ALGORITHMS[name]
    except KeyError:
        raise ConfigError(
            f"algo.name={name!r} is not a registered algorithm; choose one of {sorted(ALGORITHMS)}."
        ) from None


# --- presets --------------------------------------------------------------------------------
#: PAMDP steps of a run when neither ``total_timesteps`` nor the preset gives a budget.
DEFAULT_TIMESTEPS = 100_000
#: The :class:`pamdp.HybridPolicy` options a preset may set (each a top-level key here).
_PRESET_OPTIONS = (
    "cycle_steps", "partner_exploration", "partner_epsilon", "reward_scale", "n_envs"
)


def apply_preset(cfg: DictConfig) -> DictConfig:
    """The run's configuration with its preset (:mod:`pamdp.presets`) filled in.

    What the command line or the YAML sets explicitly wins: the preset only fills
    ``discrete.kwargs`` and ``continuous.kwargs`` (merged key by key under the given ones),
    the pairing keys left ``null`` (``cycle_steps``, ``partner_exploration``,
    ``partner_epsilon``, ``reward_scale``, ``n_envs``), ``env.wrapper`` and
    ``total_timesteps``. Methods other than the hybrid pair have no presets; for them only the
    defaults of the budget and ``n_envs`` apply.

    :raises ConfigError: for an unknown preset, a missing or malformed preset file, or a preset
        option ``pamdp train`` does not know.
    """
    from pamdp.presets import PRESETS, load_preset

    resolved = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    if resolved.preset not in PRESETS:
        raise ConfigError(f"preset={resolved.preset!r} is unknown; choose one of {list(PRESETS)}.")
    uses_pair = resolved.algo.name not in ALGORITHMS or ALGORITHMS[resolved.algo.name].uses_pair
    n_timesteps = None
    if uses_pair:
        pair = f"{resolved.discrete.name}-{resolved.continuous.name}"
        try:
            preset = load_preset(resolved.env.id, pair, resolved.preset)
        except ValueError as e:
            raise ConfigError(f"preset={resolved.preset}: {e}") from e
        unknown = sorted(set(preset.hybrid) - set(_PRESET_OPTIONS))
        if unknown:
            raise ConfigError(
                f"preset={resolved.preset} ({preset.source}) sets hybrid.{unknown[0]}, which "
                f"pamdp train does not take from presets (it takes {list(_PRESET_OPTIONS)})."
            )
        for role in ("discrete", "continuous"):
            given = resolved[role].kwargs
            resolved[role].kwargs = OmegaConf.merge(getattr(preset, role), given)
        for key in _PRESET_OPTIONS:
            if resolved[key] is None and key in preset.hybrid:
                resolved[key] = preset.hybrid[key]
        if resolved.env.get("wrapper") is None and preset.env_wrapper is not None:
            resolved.env.wrapper = preset.env_wrapper
        n_timesteps = preset.n_timesteps
    if resolved.total_timesteps is None:
        resolved.total_timesteps = n_timesteps or DEFAULT_TIMESTEPS
    if resolved.n_envs is None:
        resolved.n_envs = 1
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
        if cfg[key] < 1:
            raise ConfigError(f"{key} must be a positive integer, got {cfg[key]}.")
    if cfg.seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {cfg.seed}.")
    steps = cfg.cycle_steps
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
            "cycle_steps must be null, a positive integer or a pair [discrete, continuous] of "
            f"positive integers, got {OmegaConf.to_container(steps) if pair else steps!r}."
        )
    get_algorithm(cfg.algo.name)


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


def _fingerprint(cfg: DictConfig) -> dict[str, Any]:
    config = OmegaConf.to_container(cfg, resolve=True)
    return {k: v for k, v in config.items() if k not in _RESUMABLE_CHANGES}


def _differences(old: Mapping[str, Any], new: Mapping[str, Any], prefix: str = "") -> list[str]:
    found = []
    for key in sorted(set(old) | set(new), key=str):
        a, b = old.get(key, "<unset>"), new.get(key, "<unset>")
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            found += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            found.append(f"{prefix}{key}: {a!r} there, {b!r} here")
    return found


# --- run directory --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RunFiles:
    """The files of one run directory."""

    root: Path

    @property
    def summary(self) -> Path:
        return self.root / "summary.json"

    @property
    def config(self) -> Path:
        """The run's whole configuration, its preset applied (``.hydra/`` has it as given)."""
        return self.root / "config.yaml"

    @property
    def eval_csv(self) -> Path:
        return self.root / "eval.csv"

    @property
    def checkpoint(self) -> Path:
        return self.root / "checkpoint.zip"

    @property
    def checkpoint_meta(self) -> Path:
        return self.root / "checkpoint.json"

    @property
    def best_model(self) -> Path:
        return self.root / "best_model.zip"

    @property
    def final_model(self) -> Path:
        return self.root / "final_model.zip"

    @property
    def monitor(self) -> Path:
        return self.root / "monitor"

    @property
    def tensorboard(self) -> Path:
        return self.root / "tb"

    @property
    def error(self) -> Path:
        return self.root / "error.txt"

    @property
    def hydra(self) -> Path:
        """Hydra's files: the configuration as given, Hydra's own and the overrides."""
        return self.root / ".hydra"

    def replay_buffer(self, role: str) -> Path:
        return self.root / f"replay_{role}.pkl"

    def results(self) -> list[Path]:
        """The files of an earlier attempt that hold results."""
        names = (self.eval_csv, self.checkpoint, self.best_model, self.final_model)
        return [path for path in names if path.exists()]

    def holds_run(self) -> bool:
        """Whether an earlier attempt left a run here (not only Hydra's files)."""
        return bool(self.results()) or self.summary.exists() or self.checkpoint_meta.exists()

    def clear(self) -> None:
        """Remove what an earlier, unresumable attempt left (never Hydra's files)."""
        for path in (
            self.eval_csv,
            self.best_model,
            self.final_model,
            self.checkpoint,
            self.checkpoint_meta,
            self.error,
            *self.root.glob("replay_*.pkl"),
        ):
            path.unlink(missing_ok=True)
        for directory in (self.monitor, self.tensorboard):
            shutil.rmtree(directory, ignore_errors=True)


def read_json(path: Path) -> dict[str, Any] | None:
    """The JSON object in ``path``, or ``None`` if it is missing or unreadable."""
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


#: What ``checkpoint.json`` holds besides ``format``.
_CHECKPOINT_KEYS = {"num_timesteps": int, "wall_time_s": float, "rng": dict, "config": dict}


def read_checkpoint_meta(files: RunFiles) -> dict[str, Any] | None:
    """The run's ``checkpoint.json``, or ``None`` if there is none.

    :raises RunDirConflict: if it is unreadable or incomplete, or ``checkpoint.zip`` is
        missing: resuming is impossible, and starting over would discard the run's results.
    """
    path = files.checkpoint_meta
    if not path.exists():
        return None
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        problem = f"is unreadable ({' '.join(str(e).split())})"
    else:
        problem = _checkpoint_meta_problem(meta)
    if problem is None and not files.checkpoint.exists():
        problem = f"vouches for {files.checkpoint.name}, which is missing"
    if problem is not None:
        raise RunDirConflict(
            f"{path} {problem}, so the run in {files.root} cannot resume; delete {files.root} "
            "to start it over (its results are lost), or choose another output directory."
        )
    return meta


def _checkpoint_meta_problem(meta: Any) -> str | None:
    if not isinstance(meta, dict):
        return f"holds a JSON {type(meta).__name__}, not an object"
    if meta.get("format") != CHECKPOINT_FORMAT:
        return f"has format {meta.get('format')!r}, not {CHECKPOINT_FORMAT}"
    for key, kind in _CHECKPOINT_KEYS.items():
        value = meta.get(key)
        valid = isinstance(value, int | float) if kind is float else isinstance(value, kind)
        if key not in meta or isinstance(value, bool) or not valid:
            return f"has no valid {key!r} (a {kind.__name__})"
    return None


def write_json(path: Path, value: Mapping[str, Any]) -> None:
    """Write ``value`` as strict JSON (non-finite numbers as ``null``), atomically."""
    atomic_write_text(path, json.dumps(_finite(value), indent=2, allow_nan=False) + "\n")


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def read_eval_rows(path: Path) -> list[dict[str, float]]:
    """The rows of an ``eval.csv`` (none if it does not exist)."""
    return EvalLog(path).rows if path.exists() else []


def _truncate_eval_log(path: Path, timesteps: int) -> None:
    """Drop evaluations after ``timesteps`` (written after the checkpoint the run resumes
    from), so that the resumed run's evaluations follow on in order."""
    rows = read_eval_rows(path)
    kept = [row for row in rows if row["timesteps"] <= timesteps]
    if len(kept) == len(rows):
        return
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=EVAL_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in kept:
        writer.writerow({k: int(v) if k == "timesteps" else v for k, v in row.items()})
    atomic_write_text(path, buffer.getvalue())


def _truncate_monitor_logs(directory: Path, steps_per_env: int) -> None:
    """Drop the training episodes that ended after ``steps_per_env`` steps of their
    environment copy (they belong to the steps the resumed run discards), so that the
    ``Monitor`` CSVs add up to the steps the run trained.

    The files are cut in place: the resumed run's ``Monitor`` has them open for appending.
    """
    for path in sorted(directory.glob("*.monitor.csv")):
        data = path.read_bytes()
        lines = data.splitlines(keepends=True)
        keep = sum(len(line) for line in lines[:2])  # the JSON header and the column names
        steps = 0
        for line in lines[2:]:
            try:
                steps += int(line.decode("utf-8").split(",")[1])
            except (IndexError, ValueError):
                break  # a line cut by a kill: drop it and what follows
            if steps > steps_per_env:
                break
            keep += len(line)
        if keep < len(data):
            os.truncate(path, keep)


def versions() -> dict[str, str]:
    """Versions of Python and the libraries that determine a run's numbers."""
    return {
        "python": platform.python_version(),
        "pamdp": __version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
    }


def summarize(
    cfg: DictConfig,
    status: str,
    timesteps: int,
    wall_time_s: float,
    rows: Sequence[Mapping[str, float]],
    error: str | None = None,
) -> dict[str, Any]:
    """The ``summary.json`` of a run.

    ``total_timesteps`` is the PAMDP steps trained, ``requested_timesteps`` the budget asked
    for (turns are whole rollouts, so an on-policy agent may train up to one rollout more).
    ``best_*`` is the evaluation with the highest mean return (the earliest of ties), its
    success rate included; ``final_*`` the last evaluation. Unknown values are ``null``.
    """
    uses_pair = ALGORITHMS[cfg.algo.name].uses_pair if cfg.algo.name in ALGORITHMS else True
    best = max(rows, key=lambda r: r["mean_return"]) if rows else {}
    final = rows[-1] if rows else {}
    summary: dict[str, Any] = {
        "algo": cfg.algo.name,
        "env": cfg.env.id,
        "discrete": cfg.discrete.name if uses_pair else None,
        "continuous": cfg.continuous.name if uses_pair else None,
        "seed": int(cfg.seed),
        "preset": cfg.get("preset") if uses_pair else None,
        "status": status,
        "total_timesteps": int(timesteps),
        "requested_timesteps": None if cfg.total_timesteps is None else int(cfg.total_timesteps),
        "best_mean_return": best.get("mean_return"),
        "final_mean_return": final.get("mean_return"),
        "best_success_rate": best.get("success_rate"),
        "final_success_rate": final.get("success_rate"),
        "wall_time_s": round(float(wall_time_s), 3),
        "steps_per_s": round(timesteps / wall_time_s, 3) if wall_time_s > 0 else None,
        "versions": versions(),
    }
    if error is not None:
        summary["error"] = error
    return summary


# --- random states --------------------------------------------------------------------------
# SB3 seeds (and draws from) the legacy global NumPy state, so that is the state to keep.
def _rng_state() -> dict[str, Any]:
    name, keys, pos, has_gauss, cached = np.random.get_state()  # noqa: NPY002
    version, internal, gauss = random.getstate()
    return {
        "python": [version, list(internal), gauss],
        "numpy": [name, keys.tolist(), int(pos), int(has_gauss), float(cached)],
        "torch": base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode("ascii"),
    }


def _set_rng_state(state: Mapping[str, Any]) -> None:
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    name, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((name, np.asarray(keys, np.uint32), pos, has_gauss, cached))  # noqa: NPY002
    raw = bytearray(base64.b64decode(state["torch"]))
    torch.set_rng_state(torch.frombuffer(raw, dtype=torch.uint8).clone())


def _replay_models(agent: Agent) -> dict[str, Any]:
    models = getattr(agent, "models", {})
    return {r: m for r, m in models.items() if getattr(m, "replay_buffer", None) is not None}


def _save_replay_buffers(agent: Agent, files: RunFiles) -> None:
    for role, model in _replay_models(agent).items():
        target = files.replay_buffer(role)
        tmp = target.with_name(f".{target.stem}.tmp.pkl")
        model.save_replay_buffer(tmp)
        os.replace(tmp, target)


def _load_replay_buffers(agent: Agent, files: RunFiles) -> None:
    for role, model in _replay_models(agent).items():
        if files.replay_buffer(role).exists():
            model.load_replay_buffer(files.replay_buffer(role))


# --- one run --------------------------------------------------------------------------------
@dataclasses.dataclass
class RunOutcome:
    """How a call of :func:`train_run` ended: ``finished`` (trained to the end now) or
    ``skipped`` (it had finished before), with the run's summary and, for a resumed run, the
    step it resumed from."""

    status: str
    summary: dict[str, Any]
    resumed_from: int | None = None


def make_env_factory(cfg: DictConfig) -> Callable[[], Any]:
    """A picklable function making one environment of the run.

    :raises ConfigError: if ``env.id`` is not a registered environment.
    """
    from pamdp.presets import env_factory
    from pamdp.save_util import import_object

    try:
        gym.spec(cfg.env.id)
    except gym.error.Error as e:
        raise ConfigError(f"env.id={cfg.env.id!r}: {e}") from e
    wrapper = cfg.env.get("wrapper")
    if wrapper is not None:
        try:
            import_object(wrapper)
        except ValueError as e:
            raise ConfigError(f"env.wrapper: {e}") from e
    return env_factory(cfg.env.id, wrapper, _sb3_kwargs(cfg.env.kwargs))


class _Session:
    """One invocation's training of a run: the agent, the clock, and what each evaluation
    writes (checkpoint, ``checkpoint.json``, a ``running`` summary)."""

    def __init__(
        self, cfg: DictConfig, files: RunFiles, agent: Agent, config: dict, wall_before: float
    ) -> None:
        self.cfg, self.files, self.agent, self.config = cfg, files, agent, config
        self.wall_before = wall_before
        self.started = time.perf_counter()

    def wall_time(self) -> float:
        return self.wall_before + time.perf_counter() - self.started

    def write_summary(self, status: str) -> dict[str, Any]:
        rows = read_eval_rows(self.files.eval_csv)
        summary = summarize(self.cfg, status, self.agent.num_timesteps, self.wall_time(), rows)
        write_json(self.files.summary, summary)
        return summary

    def on_evaluation(self, agent: Agent, timesteps: int, evaluation: Any) -> None:
        log.info(
            "step %d: mean return %.3f, success %s (%s)",
            timesteps,
            evaluation.mean_return,
            _percent(evaluation.success_rate),
            _duration(self.wall_time()),
        )
        agent.save(self.files.checkpoint)
        if self.cfg.save_replay_buffer:
            _save_replay_buffers(agent, self.files)
        # Written last: it vouches for the files before it.
        meta = {
            "format": CHECKPOINT_FORMAT,
            "num_timesteps": int(timesteps),
            "wall_time_s": self.wall_time(),
            "rng": _rng_state(),
            "config": self.config,
        }
        write_json(self.files.checkpoint_meta, meta)
        self.write_summary("running")


def train_run(
    cfg: DictConfig, run_dir: str | Path, on_accept: Callable[[], None] | None = None
) -> RunOutcome:
    """Train the run described by ``cfg`` in ``run_dir``, resuming or skipping as needed.

    Nothing is written to ``run_dir`` before the run is *accepted*: its configuration is
    valid, the directory is new, holds a finished run (skipped) or one of this configuration
    to resume, and the agent is built. A refused run leaves the directory as it was.

    :param on_accept: called once the run is accepted, before anything is written (``pamdp
        train`` writes Hydra's files then).
    :raises ConfigError: for an invalid value.
    :raises RunDirConflict: if ``run_dir`` holds a run of another configuration, or a run
        that cannot resume (a damaged ``checkpoint.json``, a missing ``checkpoint.zip``).
    :raises Exception: whatever building or training the agent raises (e.g. ``TypeError`` for
        an SB3 keyword argument that does not exist).
    """
    cfg = apply_preset(cfg)
    check_config(cfg)
    files = RunFiles(Path(run_dir))
    with _exclusive(files.root):
        return _train_run(cfg, files, on_accept)


@contextlib.contextmanager
def _exclusive(directory: Path) -> Iterator[None]:
    """Hold ``directory`` for this process (an advisory ``flock`` on the directory itself,
    released when the process ends, however it ends; nothing is written into it).

    :raises RunDirConflict: if another process holds it: two jobs of a sweep that share a run
        directory, or a run started twice.
    """
    directory.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunDirConflict(
                f"{directory} is in use by another pamdp train process (a run started twice, "
                "or two jobs of a sweep that share a run directory); wait for it to end, or "
                "choose another output directory."
            ) from None
        yield
    finally:
        os.close(fd)


def _train_run(
    cfg: DictConfig, files: RunFiles, on_accept: Callable[[], None] | None
) -> RunOutcome:
    config = _fingerprint(cfg)
    meta = read_checkpoint_meta(files)
    if meta is not None and meta["config"] != config:
        changes = _differences(meta["config"], config)
        raise RunDirConflict(
            f"{files.root} holds a run of another configuration ({'; '.join(changes[:3])}); "
            "choose another output directory (hydra.run.dir=... or name=...) or delete it."
        )
    previous = read_json(files.summary)
    if previous is not None and previous.get("status") == "finished":
        return RunOutcome("skipped", previous)
    resume = meta is not None
    if not resume and previous is None and files.results():
        raise RunDirConflict(
            f"{files.root} holds results ({', '.join(p.name for p in files.results())}) but "
            f"no readable {files.summary.name} or {files.checkpoint_meta.name}, so it cannot "
            f"resume; delete {files.root} to start over, or choose another output directory."
        )
    algorithm = get_algorithm(cfg.algo.name)
    env = make_env_factory(cfg)
    torch.set_num_threads(cfg.torch_threads)
    if not resume and files.holds_run():
        files.clear()  # an earlier attempt that never reached a checkpoint
    context = AgentContext(
        cfg,
        env,
        files.checkpoint if resume else None,
        tensorboard_log=str(files.tensorboard),
        monitor_dir=str(files.monitor),
    )
    agent = algorithm.make(context)
    if on_accept is not None:
        on_accept()
    atomic_write_text(files.config, OmegaConf.to_yaml(cfg))
    try:
        resumed_from = None
        if resume:
            resumed_from = agent.num_timesteps
            _set_rng_state(meta["rng"])
            _load_replay_buffers(agent, files)
            _truncate_eval_log(files.eval_csv, resumed_from)
            _truncate_monitor_logs(files.monitor, resumed_from // cfg.n_envs)
        session = _Session(cfg, files, agent, config, float(meta["wall_time_s"]) if resume else 0.0)
        session.write_summary("running")
        log.info(
            "%s %s on %s (seed %d) %s %d PAMDP steps in %s",
            "resuming" if resume else "training",
            cfg.algo.label,
            cfg.env.id,
            cfg.seed,
            f"at step {resumed_from} of" if resume else "for",
            cfg.total_timesteps,
            files.root,
        )
        remaining = cfg.total_timesteps - agent.num_timesteps
        if remaining > 0:
            agent.learn(
                remaining,
                eval_env=env,
                eval_freq=cfg.eval_freq,
                n_eval_episodes=cfg.n_eval_episodes,
                eval_log_path=str(files.root),
                callback=session.on_evaluation,
            )
        agent.save(files.final_model)
        if agent.num_timesteps != cfg.total_timesteps:
            log.info(
                "trained %d PAMDP steps for total_timesteps=%d: turns are whole rollouts "
                "(summary.json: total_timesteps, requested_timesteps)",
                agent.num_timesteps,
                cfg.total_timesteps,
            )
        return RunOutcome("finished", session.write_summary("finished"), resumed_from)
    finally:
        close = getattr(agent, "close", None)
        if close is not None:
            close()


# --- results table --------------------------------------------------------------------------
def _duration(seconds: Any) -> str:
    if not _known(seconds):
        return "—"
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes}m {secs:02d}s" if minutes else f"{secs}s"


def _known(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def _number(value: Any, digits: int = 3) -> str:
    return f"{value:.{digits}f}" if _known(value) else "—"


def _percent(value: Any) -> str:
    return f"{100 * value:.0f}%" if _known(value) else "—"


def method_name(summary: Mapping[str, Any]) -> str:
    """``dqn-sac`` for a hybrid pair, the algorithm's name otherwise."""
    if summary.get("discrete") and summary.get("continuous"):
        return f"{summary['discrete']}-{summary['continuous']}"
    return str(summary.get("algo", "?"))


def results_table(summaries: Sequence[Mapping[str, Any]]) -> str:
    """A Markdown table of runs' summaries (one row each)."""
    header = (
        "| pair | env | seed | status | steps | wall time | steps/s | best return | "
        "final return | best success | final success |"
    )
    lines = [header, "|" + "|".join("---" for _ in range(header.count("|") - 1)) + "|"]
    for s in summaries:
        cells = [
            method_name(s),
            str(s.get("env", "?")),
            str(s.get("seed", "?")),
            str(s.get("status", "?")),
            str(s.get("total_timesteps", "—")),
            _duration(s.get("wall_time_s")),
            _number(s.get("steps_per_s"), 0),
            _number(s.get("best_mean_return")),
            _number(s.get("final_mean_return")),
            _percent(s.get("best_success_rate")),
            _percent(s.get("final_success_rate")),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# --- the Hydra task -------------------------------------------------------------------------
#: Runs that failed in this process (single runs, or a multirun's end-of-sweep check).
FAILED_RUNS: list[str] = []


def one_line(error: BaseException) -> str:
    """``error`` as one line: its message with whitespace collapsed, after its type unless it
    is one of ours."""
    message = " ".join(str(error).split())
    if isinstance(error, ConfigError | RunDirConflict):
        return message
    return f"{type(error).__name__}: {message}" if message else type(error).__name__


def _stopped_summary(
    cfg: DictConfig, files: RunFiles, status: str, error: str | None = None
) -> dict[str, Any]:
    """The summary of a run that stopped before its end: as far as its checkpoint goes."""
    try:
        meta = read_checkpoint_meta(files) or {}
    except RunDirConflict:
        meta = {}
    try:
        rows = read_eval_rows(files.eval_csv)
    except ValueError:  # a malformed eval.csv: the error says so
        rows = []
    return summarize(
        cfg,
        status,
        int(meta.get("num_timesteps", 0)),
        float(meta.get("wall_time_s", 0.0)),
        rows,
        error=error,
    )


def _write_hydra_files(cfg: DictConfig, files: RunFiles) -> None:
    """What Hydra would write to ``.hydra/`` (``hydra.output_subdir`` is ``null`` in
    ``conf/train.yaml``, so that a refused run does not overwrite another run's)."""
    files.hydra.mkdir(parents=True, exist_ok=True)
    atomic_write_text(files.hydra / "config.yaml", OmegaConf.to_yaml(cfg))
    atomic_write_text(files.hydra / "hydra.yaml", OmegaConf.to_yaml(HydraConfig.instance().cfg))
    overrides = HydraConfig.get().overrides.task
    atomic_write_text(files.hydra / "overrides.yaml", OmegaConf.to_yaml(overrides))


def run_task(cfg: DictConfig) -> dict[str, Any] | None:
    """Hydra's task function: one run, which never raises (a failure is recorded in the run's
    ``summary.json``, the sweep's job marker and :data:`FAILED_RUNS`) so that one failing job of
    a sweep does not stop the others. A run refused because its directory holds another run
    (:func:`train_run`) is recorded only in the sweep's marker and :data:`FAILED_RUNS`."""
    hydra_cfg = HydraConfig.get()
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    run_dir = Path(hydra_cfg.runtime.output_dir)
    files = RunFiles(run_dir)
    sweep_dir = Path(hydra_cfg.sweep.dir)
    token = sweep.read_sweep_token(sweep_dir) if multirun else None
    accepted = False

    def accept() -> None:
        nonlocal accepted
        accepted = True
        _write_hydra_files(cfg, files)

    try:
        outcome = train_run(cfg, run_dir, on_accept=accept)
    except KeyboardInterrupt:
        message = "interrupted before training started"
        if accepted:
            summary = _stopped_summary(cfg, files, "interrupted")
            write_json(files.summary, summary)
            message = (
                f"interrupted at step {summary['total_timesteps']}; run the same command to "
                "resume"
            )
        print(f"pamdp train: {message}" + (f" ({run_dir})" if multirun else "."), file=sys.stderr)
        if multirun:
            raise  # the launcher stops the sweep
        raise SystemExit(130) from None
    except Exception as e:
        message = one_line(e)
        if accepted or not (isinstance(e, RunDirConflict) or files.holds_run()):
            summary = _stopped_summary(cfg, files, "failed", message)
            if not accepted:
                accept()
            atomic_write_text(files.error, traceback.format_exc())
            write_json(files.summary, summary)
        else:  # refused: the directory belongs to another run, leave it as it is
            summary = None
        if multirun:  # SweepSummary reports the failures at the end of the sweep
            sweep.write_job_marker(sweep_dir, token, hydra_cfg.job.num, run_dir, "failed", message)
        else:
            FAILED_RUNS.append(f"{run_dir}: {message}")
        # Not logged: the job's log file may be the refused run's.
        print(f"pamdp train: error: {message}" + (f" ({run_dir})" if multirun else ""),
              file=sys.stderr)
        return summary
    if multirun:
        sweep.write_job_marker(sweep_dir, token, hydra_cfg.job.num, run_dir, outcome.status, None)
    if outcome.status == "skipped":
        log.info("skipped %s: it has finished already (summary.json)", run_dir)
    elif outcome.resumed_from is not None:
        log.info("resumed %s at step %d and finished", run_dir, outcome.resumed_from)
    if not multirun:
        if outcome.status == "skipped":
            print(f"Skipped: {run_dir} has finished already.")
        print(results_table([outcome.summary]))
        print(f"Run directory: {run_dir}")
    return outcome.summary


#: The YAML configuration (package data). An absolute path, so that Hydra reads it from the
#: files and ``conf/`` needs no ``__init__.py``.
CONFIG_DIR = Path(__file__).resolve().parent / "conf"
_app = hydra.main(config_path=str(CONFIG_DIR), config_name="train", version_base="1.3")(run_task)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pamdp train`` with the Hydra command line ``argv`` (default: ``sys.argv[1:]``).

    :return: 0, or 1 if a run failed (Hydra itself exits with 1 on configuration errors).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    FAILED_RUNS.clear()
    saved = sys.argv
    sys.argv = [saved[0] if saved else "pamdp", *argv]
    try:
        _app()
    finally:
        sys.argv = saved
    return 1 if FAILED_RUNS else 0


if __name__ == "__main__":
    sys.exit(main())
