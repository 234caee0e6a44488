"""Studies around the preset block: tune a few of its parameters and keep the rest.

``pamdp tune --params discrete.gamma,continuous.ent_coef`` samples only the named parameters of
the search space. Everything else a trial trains is the pair's current block, exactly as trial
0 trains it (:mod:`pamdp.experiments.tune.preset`), including what the space cannot express:
shared replay, learning-rate schedules, values off the space's grids. So a study can refine a
hand-set block without losing what was hand-set.

A parameter *owns* the keyword arguments that change when it does (``discrete.train_freq``
owns ``train_freq`` and ``gradient_steps``, ``hybrid.discrete_turn`` owns ``turn_steps``);
a trial overwrites only those keys of the block.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

from optuna.trial import BaseTrial

from pamdp.experiments.tune.preset import flatten_kwargs, space_params
from pamdp.experiments.tune.spaces import sample_hyperparams

_Path = tuple[str, ...]
_MISSING = object()


class _PartialTrial:
    """A stand-in for a trial: the parameters in ``tuned`` are suggested by ``trial``, every
    other one takes its value in ``fixed`` (the first value of its range where ``fixed`` has
    none). It records the range of every parameter it is asked for in ``ranges``."""

    def __init__(
        self, trial: BaseTrial | None, tuned: Sequence[str], fixed: Mapping[str, Any]
    ) -> None:
        self.trial, self.tuned, self.fixed = trial, set(tuned), fixed
        self.ranges: dict[str, list[Any]] = {}

    def suggest_categorical(self, name: str, choices: Sequence[Any]) -> Any:
        self.ranges[name] = list(choices)
        if name in self.tuned and self.trial is not None:
            return self.trial.suggest_categorical(name, choices)
        return self.fixed.get(name, choices[0])

    def suggest_float(self, name: str, low: float, high: float, **kw: Any) -> float:
        self.ranges[name] = [low, high]
        if name in self.tuned and self.trial is not None:
            return self.trial.suggest_float(name, low, high, **kw)
        return self.fixed.get(name, low)

    def suggest_int(self, name: str, low: int, high: int, **kw: Any) -> int:
        self.ranges[name] = [low, high]
        if name in self.tuned and self.trial is not None:
            return self.trial.suggest_int(name, low, high, **kw)
        return self.fixed.get(name, low)


def space_parameters(pair: str) -> list[str]:
    """The names of the search space's parameters for ``pair``, in the order it samples them."""
    probe = _PartialTrial(None, (), {})
    sample_hyperparams(probe, pair)  # type: ignore[arg-type]
    return list(probe.ranges)


def check_params(pair: str, params: Sequence[str]) -> list[str]:
    """``params``, checked against the space of ``pair``.

    :raises ValueError: for an empty list or a name the space does not have, listing its names.
    """
    names = space_parameters(pair)
    params = [name for name in (str(p).strip() for p in params) if name]
    if not params:
        raise ValueError(f"params must name at least one parameter of {pair}'s space.")
    unknown = [p for p in params if p not in names]
    if unknown:
        raise ValueError(
            f"{pair}'s search space has no parameter {', '.join(map(repr, unknown))}; "
            f"it has {', '.join(names)}."
        )
    return list(dict.fromkeys(params))


def owned_keys(pair: str, name: str, fixed: Mapping[str, Any]) -> set[tuple[str, _Path]]:
    """The ``(role, key path)`` of every keyword argument that the parameter ``name`` changes,
    the other parameters held at ``fixed``."""
    probe = _PartialTrial(None, (), fixed)
    sample_hyperparams(probe, pair)  # type: ignore[arg-type]
    values = probe.ranges[name]
    outcomes = []
    for value in values:
        trial = _PartialTrial(None, (), {**fixed, name: value})
        outcomes.append(_flat(sample_hyperparams(trial, pair)))  # type: ignore[arg-type]
    keys = set().union(*outcomes)
    return {
        key for key in keys if any(o.get(key, _MISSING) != outcomes[0].get(key, _MISSING)
                                   for o in outcomes)
    }


def around_preset(
    trial: BaseTrial, pair: str, block: Mapping[str, Mapping[str, Any]], params: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """The kwargs of ``trial`` (``{"hybrid": ..., "discrete": ..., "continuous": ...}``):
    ``block`` with the keys that the parameters ``params`` own set to ``trial``'s values."""
    fixed, _ = space_params(pair, block)
    sampled = _flat(sample_hyperparams(_PartialTrial(trial, params, fixed), pair))
    hyper = {role: copy.deepcopy(dict(kwargs)) for role, kwargs in block.items()}
    for name in params:
        for key in owned_keys(pair, name, fixed):
            role, path = key
            node = hyper.setdefault(role, {})
            for part in path[:-1]:
                node = node.setdefault(part, {})
            if key in sampled:
                node[path[-1]] = copy.deepcopy(sampled[key])
            else:
                node.pop(path[-1], None)
    return hyper


def _flat(hyper: Mapping[str, Mapping[str, Any]]) -> dict[tuple[str, _Path], Any]:
    """Every leaf of ``hyper`` by ``(role, key path)``."""
    return {
        (role, path): value
        for role, kwargs in hyper.items()
        for path, value in flatten_kwargs(kwargs).items()
    }
