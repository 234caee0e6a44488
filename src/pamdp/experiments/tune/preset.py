"""Trial 0 of every study: the environment's current preset block, so that every report says
whether tuning beat it.

:func:`enqueue_preset` queues the pair's ``preset=tuned`` block (the ``default:`` block of
``pamdp/hyperparams/<env id>.yaml`` merged with the pair's block) as the study's first trial.
Its parameters are the block's values mapped onto the search space (:func:`space_params`):
for each parameter, the value whose kwargs agree with the block on the most keys, where keys
the block leaves out count at the algorithm's default. Whatever the space cannot express
(a value off its grid, a key it has no parameter for) is *fixed*: that trial trains the block
exactly, and its ``preset`` user attr lists the fixed keys.

The study's ``env_wrapper`` and ``reward_scale`` apply to this trial as to every other (by
default they are the preset's), and its budget is the study's, not the block's
``total_timesteps``.
"""

from __future__ import annotations

import copy
import inspect
import itertools
import logging
from collections.abc import Callable, Mapping
from typing import Any

import optuna

from pamdp.experiments.tune.spaces import (
    BASELINE_SAMPLERS,
    SAMPLERS,
    Sampler,
    is_baseline,
    parse_pair,
    sample_hybrid,
)
from pamdp.presets import Preset, env_preset_file, load_preset

#: The user attr of the trial that trains the preset block: ``{"source", "hyperparams",
#: "fixed"}``; retries of the trial keep it.
PRESET_ATTR = "preset"
_log = logging.getLogger("pamdp.tune")
_Path = tuple[str, ...]


def preset_block(env_id: str, pair: str) -> tuple[Preset, str] | None:
    """The pair's ``preset=tuned`` block on ``env_id`` (its ``experimental`` block where it
    has no tuned one, the ``default:`` block where it has neither) and what it is (``"block
    dqn-sac"``); ``None`` if there is no preset file. An environment without a file of its own
    gets the generic one's (:func:`pamdp.presets.env_preset_file`), as ``preset=tuned`` does.

    :raises ValueError: if the preset file is malformed.
    """
    path = env_preset_file(env_id)
    if not path.exists():
        return None
    preset, section = load_preset(env_id, pair, "tuned", path=path), "block"
    if not preset.tuned_pair:  # the pair's current block may be an experimental one
        experimental = load_preset(env_id, pair, "experimental", path=path)
        if experimental.tuned_pair:
            preset, section = experimental, "experimental block"
    block = f"{section} {pair}" if preset.tuned_pair else f"default block (no {pair} block)"
    return preset, block


def preset_hyperparams(env_id: str, pair: str) -> tuple[dict[str, dict[str, Any]], str] | None:
    """The kwargs of :func:`preset_block` as a trial takes them
    (``{"hybrid": ..., "discrete": ..., "continuous": ...}``), and where they come from;
    ``None`` if there is no preset file.

    :raises ValueError: if the preset file is malformed.
    """
    found = preset_block(env_id, pair)
    if found is None:
        return None
    preset, block = found
    hybrid = {k: v for k, v in preset.hybrid.items() if k != "reward_scale"}  # the study's
    hyper = {
        "hybrid": copy.deepcopy(hybrid),
        "discrete": copy.deepcopy(preset.discrete),
        "continuous": copy.deepcopy(preset.continuous),
    }
    return hyper, f"{preset.source.name}, {block}"


def space_params(pair: str, hyper: Mapping[str, Mapping[str, Any]]) -> tuple[dict, dict]:
    """The search space's parameters closest to ``hyper`` (see the module docstring), and the
    keys of ``hyper`` they do not reproduce.

    :return: ``(params, fixed)``: ``params`` by parameter name (``"discrete.learning_rate"``),
        ``fixed`` by dotted key (``"continuous.ent_coef"``) with the value the trial trains
        with, ``None`` for "the algorithm's default".
    """
    from pamdp.hybrid import HybridPolicy
    from pamdp.hybrid.algorithms import resolve_algorithm

    discrete, continuous = parse_pair(pair)
    spaces: dict[str, tuple[Sampler, Callable]] = {"hybrid": (sample_hybrid, HybridPolicy)}
    for role, name in (("discrete", discrete), ("continuous", continuous)):
        try:
            cls: Callable = resolve_algorithm(name, role)[0]
        except (ImportError, ValueError, TypeError):  # e.g. sb3-contrib missing
            cls = _no_defaults
        spaces[role] = (SAMPLERS[name], cls)
    params: dict[str, Any] = {}
    fixed: dict[str, Any] = {}
    for role, (sampler, cls) in spaces.items():
        given = flatten_kwargs(hyper.get(role, {}))
        target = {**flatten_kwargs(_defaults(cls)), **given}
        role_params, produced = _closest(sampler, role, target)
        params.update(role_params)
        for path, value in given.items():
            if not _same(produced.get(path, _MISSING), value):
                fixed[".".join((role, *path))] = value
        for path, value in produced.items():
            if path not in given and not _same(value, target.get(path, _MISSING)):
                fixed[".".join((role, *path))] = None
    return params, fixed


def enqueue_preset(study: optuna.Study, env_id: str, pair: str) -> bool:
    """Queue the preset block of ``pair`` on ``env_id`` (for a baseline: its published
    settings) as the next trial of ``study``.

    :return: whether there was a preset to queue.
    """
    if is_baseline(pair):
        return _enqueue_published(study, env_id, pair)
    found = preset_hyperparams(env_id, pair)
    if found is None:
        _log.info(f"{env_id} has no preset file; the study has no preset trial.")
        return False
    hyper, source = found
    params, fixed = space_params(pair, hyper)
    attr = {"source": source, "hyperparams": hyper, "fixed": fixed}
    study.enqueue_trial(params, user_attrs={PRESET_ATTR: attr}, skip_if_exists=True)
    _log.info(
        f"The first trial is the preset ({source}); {len(fixed)} of its keys are outside the "
        "search space and fixed for it."
    )
    return True


def _enqueue_published(study: optuna.Study, env_id: str, algo: str) -> bool:
    """Trial 0 of a baseline's study: its published settings on ``env_id``
    (:func:`pamdp.baselines.published_hyperparameters`), which it trains exactly."""
    from pamdp.baselines import published_hyperparameters

    published = published_hyperparameters(algo, env_id)
    params, produced = _closest(BASELINE_SAMPLERS[algo], "algo", flatten_kwargs(published))
    fixed = {
        ".".join(("algo", *path)): published.get(path[0])
        for path, value in produced.items()
        if not _same(value, published.get(path[0], _MISSING))
    }
    source = f"the published settings of {algo} on {env_id}"
    attr = {"source": source, "hyperparams": {"algo": {}}, "fixed": fixed}
    study.enqueue_trial(params, user_attrs={PRESET_ATTR: attr}, skip_if_exists=True)
    _log.info(f"The first trial is {source}; {len(fixed)} of its keys are off the search space.")
    return True


# --- mapping kwargs onto a search space -----------------------------------------------------
_MISSING = object()


def _no_defaults() -> None:
    pass


def _defaults(cls: Callable) -> dict[str, Any]:
    """The keyword defaults of ``cls`` that a preset could state (``None`` means "derived")."""
    return {
        name: p.default
        for name, p in inspect.signature(cls).parameters.items()
        if p.default is not inspect.Parameter.empty and p.default is not None
    }


def flatten_kwargs(kwargs: Mapping[str, Any], prefix: _Path = ()) -> dict[_Path, Any]:
    """Every leaf of nested ``kwargs`` by its key path (a list is a leaf)."""
    flat: dict[_Path, Any] = {}
    for key, value in kwargs.items():
        if isinstance(value, Mapping):
            flat.update(flatten_kwargs(value, (*prefix, key)))
        else:
            flat[(*prefix, key)] = value
    return flat


def _plain(value: Any) -> Any:
    return [_plain(v) for v in value] if isinstance(value, list | tuple) else value


def _same(a: Any, b: Any) -> bool:
    if a is _MISSING or b is _MISSING:
        return False
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    return _plain(a) == _plain(b)


class _Probe:
    """A stand-in trial: answers each ``suggest_*`` from ``values`` (else the first choice,
    or the lower bound) and records the candidate values of every parameter it was asked."""

    def __init__(self, values: Mapping[str, Any], target: Mapping[_Path, Any]) -> None:
        self.values, self.target = values, target
        self.candidates: dict[str, list[Any]] = {}

    def suggest_categorical(self, name: str, choices: Any) -> Any:
        self.candidates[name] = list(choices)
        return self.values.get(name, choices[0])

    def suggest_float(
        self, name: str, low: float, high: float, *, step: float | None = None, log: bool = False
    ) -> float:
        self.candidates[name] = [*self._given(name, low, high, step), low]
        return self.values.get(name, low)

    def suggest_int(
        self, name: str, low: int, high: int, *, step: int = 1, log: bool = False
    ) -> int:
        given = [int(v) for v in self._given(name, low, high, step) if float(v).is_integer()]
        self.candidates[name] = [*given, low]
        return self.values.get(name, low)

    def _given(self, name: str, low: float, high: float, step: float | None) -> list[float]:
        """The target's value of the key named like the parameter, if the range holds it."""
        leaf = name.rsplit(".", 1)[-1]
        found = [v for path, v in self.target.items() if path[-1] == leaf]
        return [
            v
            for v in found[:1]
            if isinstance(v, int | float) and not isinstance(v, bool) and low <= v <= high
            and (step is None or abs((v - low) / step - round((v - low) / step)) < 1e-9)
        ]


def _closest(
    sampler: Sampler, prefix: str, target: Mapping[_Path, Any]
) -> tuple[dict[str, Any], dict[_Path, Any]]:
    """The parameters whose kwargs equal the target's on the most keys, and those kwargs.

    Parameters that share a kwarg (DQN's ``gradient_steps = train_freq // subsample_steps``,
    the pair's ``turn_steps``) are searched together, every combination of their candidates;
    the others one at a time.
    """

    def run(values: Mapping[str, Any]) -> tuple[_Probe, dict[_Path, Any]]:
        probe = _Probe(values, target)
        return probe, flatten_kwargs(sampler(probe, prefix))  # type: ignore[arg-type]

    candidates = run({})[0].candidates
    base = {name: options[0] for name, options in candidates.items()}
    # The kwargs each parameter changes, seen from both ends of the space (from the first only,
    # DQN's subsample_steps would change nothing: train_freq 1 // anything is 1).
    touches: dict[str, set[_Path]] = {name: set() for name in candidates}
    for start in (base, {name: options[-1] for name, options in candidates.items()}):
        start_kwargs = run(start)[1]
        for name, options in candidates.items():
            for option in options:
                changed = run({**start, name: option})[1]
                touches[name] |= {
                    path
                    for path, value in changed.items()
                    if not _same(value, start_kwargs.get(path, _MISSING))
                }
    groups: list[tuple[list[str], set[_Path]]] = []
    for name in candidates:
        members, paths = [name], set(touches[name])
        for group in [g for g in groups if g[1] & paths]:
            groups.remove(group)
            members, paths = [*group[0], *members], paths | group[1]
        groups.append((members, paths))
    params = dict(base)
    for members, paths in groups:

        def score(values: tuple[Any, ...], members: list[str] = members, paths=paths) -> int:
            produced = run({**base, **dict(zip(members, values))})[1]
            return sum(_same(produced.get(p, _MISSING), target.get(p, _MISSING)) for p in paths)

        best = max(itertools.product(*(candidates[m] for m in members)), key=score)
        params.update(zip(members, best))
    return params, run(params)[1]
