"""The algorithm registry and the hybrid pair: one place that names every SB3 algorithm.

:data:`ALGOS` lists the Stable-Baselines3 (and sb3-contrib) algorithms pamdp knows by name,
with the half of a pair each can play and how tables show it. Everything that names an
algorithm reads it from here: :func:`pamdp.hybrid.resolve_algorithm`, the ``discrete`` and
``continuous`` config groups of ``pamdp train`` (registered from it in Hydra's
``ConfigStore``), the search spaces of ``pamdp tune``, the run ids and the report's labels.

A :class:`Pair` is one discrete and one continuous algorithm, written ``ppo-sac`` in presets,
on the command line and in run ids, and shown as ``PPO–SAC``.

This module imports neither Stable-Baselines3 nor torch.

Example::

    >>> from pamdp.algos import ALGOS, Pair
    >>> pair = Pair.parse("DQN-SAC")
    >>> pair.id, pair.display, ALGOS[pair.discrete].class_name
    ('dqn-sac', 'DQN–SAC', 'DQN')
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

Role = Literal["discrete", "continuous"]
ROLES: tuple[Role, Role] = ("discrete", "continuous")


@dataclass(frozen=True)
class Algorithm:
    """An SB3 algorithm pamdp knows by name.

    :param name: the name users give (``"dqn"``).
    :param display: how tables and figures show it (``"DQN"``).
    :param module: the package that defines it (``"stable_baselines3"`` or ``"sb3_contrib"``).
    :param class_name: its class in that package.
    :param roles: the halves of a pair it can play: the discrete agent acts in a ``Discrete``
        space, the continuous one in a ``Box``.
    """

    name: str
    display: str
    module: str
    class_name: str
    roles: tuple[Role, ...]

    def load(self) -> type[Any]:
        """The algorithm's class.

        :raises ImportError: for an sb3-contrib algorithm without sb3-contrib installed.
        """
        try:
            return getattr(importlib.import_module(self.module), self.class_name)
        except ImportError as e:
            raise ImportError(
                f"{self.class_name} comes from sb3-contrib: install it with "
                "`pip install 'pamdp[contrib]'`."
            ) from e


#: Every algorithm pamdp knows by name, in the order tables list them.
ALGOS: dict[str, Algorithm] = {
    algo.name: algo
    for algo in (
        Algorithm("dqn", "DQN", "stable_baselines3", "DQN", ("discrete",)),
        Algorithm("qrdqn", "QR-DQN", "sb3_contrib", "QRDQN", ("discrete",)),
        Algorithm("ppo", "PPO", "stable_baselines3", "PPO", ROLES),
        Algorithm("a2c", "A2C", "stable_baselines3", "A2C", ROLES),
        Algorithm("sac", "SAC", "stable_baselines3", "SAC", ("continuous",)),
        Algorithm("td3", "TD3", "stable_baselines3", "TD3", ("continuous",)),
        Algorithm("ddpg", "DDPG", "stable_baselines3", "DDPG", ("continuous",)),
        Algorithm("tqc", "TQC", "sb3_contrib", "TQC", ("continuous",)),
        Algorithm("crossq", "CrossQ", "sb3_contrib", "CrossQ", ("continuous",)),
        Algorithm("trpo", "TRPO", "sb3_contrib", "TRPO", ROLES),
    )
}


def algorithm_names(role: Role) -> list[str]:
    """The registered names that can play ``role``."""
    return [name for name, algo in ALGOS.items() if role in algo.roles]


def algorithm_display(name: str) -> str:
    """How tables show the algorithm ``name`` (``qrdqn`` → ``QR-DQN``); an unknown name is
    upper-cased."""
    algo = ALGOS.get(name.lower())
    return algo.display if algo is not None else name.upper()


@dataclass(frozen=True)
class Pair:
    """A hybrid pair: the discrete agent's and the continuous agent's registered names.

    Build one with :meth:`parse` (which checks both halves) or directly from two names.
    """

    discrete: str
    continuous: str

    @classmethod
    def parse(cls, text: str) -> Pair:
        """``"ppo-sac"`` (any case) -> ``Pair("ppo", "sac")``.

        :raises ValueError: for text that is not ``DISCRETE-CONTINUOUS``, an unknown name, or a
            name that cannot play its half (SAC as the discrete agent), naming the problem.
        """
        parts = str(text).strip().lower().split("-")
        if len(parts) != 2 or not all(parts):
            raise ValueError(
                f"A pair is written DISCRETE-CONTINUOUS, e.g. ppo-sac or dqn-td3; got {text!r}."
            )
        for role, name in zip(ROLES, parts):
            allowed = algorithm_names(role)
            if name not in ALGOS:
                raise ValueError(
                    f"Unknown algorithm {name!r} in the pair {text!r}; the {role} half can be "
                    f"one of {', '.join(allowed)}."
                )
            if name not in allowed:
                other = ROLES[role == "discrete"]
                raise ValueError(
                    f"{name!r} cannot be the {role} half of the pair {text!r} (it only acts in "
                    f"{other} action spaces); choose one of {', '.join(allowed)}."
                )
        return cls(parts[0], parts[1])

    @property
    def id(self) -> str:
        """The pair as presets, ``--pair`` options and run ids write it: ``dqn-sac``."""
        return f"{self.discrete}-{self.continuous}"

    @property
    def display(self) -> str:
        """The pair as tables show it, with an en dash: ``DQN–SAC``."""
        return f"{algorithm_display(self.discrete)}–{algorithm_display(self.continuous)}"

    def half(self, role: Role) -> str:
        """The name of ``role``'s algorithm."""
        if role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}, got {role!r}.")
        return self.discrete if role == "discrete" else self.continuous

    def __iter__(self) -> Iterator[str]:
        """``discrete, continuous = pair``."""
        return iter((self.discrete, self.continuous))

    def __str__(self) -> str:
        return self.id
