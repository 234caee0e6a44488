"""Turning what users give as an agent (a name, an SB3 class, or either with kwargs) into an
SB3 class and its kwargs, checked against the half it plays (names: :data:`pamdp.algos.ALGOS`)."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from pamdp.algos import ALGOS, Algorithm, Role, algorithm_names

__all__ = ["AlgorithmSpec", "Role", "algorithm_name", "algorithm_names", "is_on_policy",
           "resolve_algorithm"]

#: An algorithm as users give it: an SB3 class, a registered name, or (class or name, kwargs).
AlgorithmSpec = type[BaseAlgorithm] | str | tuple[type[BaseAlgorithm] | str, dict[str, Any]]


def resolve_algorithm(
    spec: AlgorithmSpec, role: Role
) -> tuple[type[BaseAlgorithm], dict[str, Any]]:
    """Turn an :data:`AlgorithmSpec` into ``(class, kwargs)``, checking it can play ``role``.

    :raises ValueError: for an unknown name.
    :raises ImportError: for an sb3-contrib algorithm without sb3-contrib installed.
    :raises TypeError: for something that is not an SB3 algorithm, or an algorithm that cannot
        act in the view's action space (e.g. SAC given as the discrete agent).
    """
    kwargs: dict[str, Any] = {}
    if isinstance(spec, tuple):
        if len(spec) != 2 or not isinstance(spec[1], dict):
            raise TypeError(
                f"An algorithm given as a tuple must be (class or name, kwargs dict), got {spec!r}."
            )
        spec, kwargs = spec[0], dict(spec[1])
    if isinstance(spec, str):
        cls = _load(spec.lower(), role)
    elif isinstance(spec, type) and issubclass(spec, BaseAlgorithm):
        cls = spec
    else:
        raise TypeError(
            f"The {role} algorithm must be a Stable-Baselines3 algorithm class, one of the names "
            f"{algorithm_names(role)}, or (class or name, kwargs); got {spec!r}."
        )
    algo = _registered(cls)
    if algo is not None and role not in algo.roles:
        other = "continuous" if role == "discrete" else "discrete"
        raise TypeError(
            f"{cls.__name__} cannot be the {role} agent: it only acts in {other} action spaces. "
            f"Choose one of {algorithm_names(role)} as {role}=."
        )
    return cls, kwargs


def _load(name: str, role: Role) -> type[BaseAlgorithm]:
    if name not in ALGOS:
        raise ValueError(
            f"Unknown algorithm {name!r}; the {role} agent can be one of {algorithm_names(role)} "
            "or any Stable-Baselines3 algorithm class."
        )
    return ALGOS[name].load()


def algorithm_name(cls: type[BaseAlgorithm]) -> str:
    """The registered name of ``cls`` (``"dqn"``), or its class name in lower case."""
    algo = _registered(cls)
    return algo.name if algo is not None else cls.__name__.lower()


def _registered(cls: type[BaseAlgorithm]) -> Algorithm | None:
    package = cls.__module__.split(".")[0]
    for algo in ALGOS.values():
        if cls.__name__ == algo.class_name and package == algo.module:
            return algo
    return None


def is_on_policy(cls: type[BaseAlgorithm]) -> bool:
    return issubclass(cls, OnPolicyAlgorithm)
