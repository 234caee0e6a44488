"""Names of Stable-Baselines3 (and sb3-contrib) algorithms, and which half they can play."""

from __future__ import annotations

import importlib
from typing import Any, Literal

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

Role = Literal["discrete", "continuous"]

#: name -> (module, class name, roles it can play)
_REGISTRY: dict[str, tuple[str, str, tuple[Role, ...]]] = {
    "dqn": ("stable_baselines3", "DQN", ("discrete",)),
    "ppo": ("stable_baselines3", "PPO", ("discrete", "continuous")),
    "a2c": ("stable_baselines3", "A2C", ("discrete", "continuous")),
    "sac": ("stable_baselines3", "SAC", ("continuous",)),
    "td3": ("stable_baselines3", "TD3", ("continuous",)),
    "ddpg": ("stable_baselines3", "DDPG", ("continuous",)),
    "qrdqn": ("sb3_contrib", "QRDQN", ("discrete",)),
    "tqc": ("sb3_contrib", "TQC", ("continuous",)),
    "crossq": ("sb3_contrib", "CrossQ", ("continuous",)),
    "trpo": ("sb3_contrib", "TRPO", ("discrete", "continuous")),
}

#: An algorithm as users give it: an SB3 class, a registered name, or (class or name, kwargs).
AlgorithmSpec = type[BaseAlgorithm] | str | tuple[type[BaseAlgorithm] | str, dict[str, Any]]


def algorithm_names(role: Role) -> list[str]:
    """The registered names that can play ``role``."""
    return [name for name, (_, _, roles) in _REGISTRY.items() if role in roles]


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
    registered = {(m, c): roles for m, c, roles in _REGISTRY.values()}
    roles = registered.get((cls.__module__.split(".")[0], cls.__name__))
    if roles is not None and role not in roles:
        other = "continuous" if role == "discrete" else "discrete"
        raise TypeError(
            f"{cls.__name__} cannot be the {role} agent: it only acts in {other} action spaces. "
            f"Choose one of {algorithm_names(role)} as {role}=."
        )
    return cls, kwargs


def _load(name: str, role: Role) -> type[BaseAlgorithm]:
    if name not in _REGISTRY:
        raise ValueError(
            f"Unknown algorithm {name!r}; the {role} agent can be one of {algorithm_names(role)} "
            "or any Stable-Baselines3 algorithm class."
        )
    module, class_name, _ = _REGISTRY[name]
    try:
        return getattr(importlib.import_module(module), class_name)
    except ImportError as e:
        raise ImportError(
            f"{class_name} comes from sb3-contrib: install it with `pip install 'pamdp[contrib]'`."
        ) from e


def algorithm_name(cls: type[BaseAlgorithm]) -> str:
    """The registered name of ``cls`` (``"dqn"``), or its class name in lower case."""
    for name, (module, class_name, _) in _REGISTRY.items():
        if cls.__name__ == class_name and cls.__module__.split(".")[0] == module:
            return name
    return cls.__name__.lower()


def is_on_policy(cls: type[BaseAlgorithm]) -> bool:
    return issubclass(cls, OnPolicyAlgorithm)
