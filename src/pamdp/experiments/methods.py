"""The methods ``pamdp train`` runs and ``pamdp report`` compares: one registry.

A method is the hybrid pair (:class:`pamdp.HybridPolicy`, made of the ``discrete`` and
``continuous`` agents of the configuration) or one of the bespoke baselines
(:mod:`pamdp.baselines`). The runner's choices (``algo=NAME``, checked against
``conf/algo/NAME.yaml``), how an agent is built (:mod:`pamdp.experiments.agents`), and the
report's names and order all come from :data:`METHODS`. A method is identified everywhere by
:func:`method_id` (``hybrid-dqn-sac``, ``pdqn``; also the run directory's ``algo.label``) and
shown to people by :func:`method_display` (``DQN–SAC``, ``P-DQN``).

A new baseline is its module in :mod:`pamdp.baselines` (registered in
:data:`pamdp.baselines.BASELINES`), one :class:`Method` here, its hyperparameter block in
``pamdp/baselines/hyperparams.py`` and ``conf/algo/NAME.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pamdp.algos import Pair, algorithm_display

#: How a method's agent is built: the hybrid pair or a baseline of :mod:`pamdp.baselines`.
Kind = Literal["hybrid", "baseline"]

@dataclass(frozen=True)
class Method:
    """A method ``pamdp train`` can run.

    :param name: ``algo.name`` in the configuration and ``algo`` in ``summary.json``.
    :param display: how tables and figures name it (for the hybrid pair, see
        :func:`method_display`).
    :param kind: ``"hybrid"``: made of the ``discrete`` and ``continuous`` agents (otherwise
        ``summary.json`` records them as ``null``); ``"baseline"``: a class of
        :data:`pamdp.baselines.BASELINES` with its published hyperparameters.
    """

    name: str
    display: str
    kind: Kind

    @property
    def uses_pair(self) -> bool:
        return self.kind == "hybrid"


#: Every method, in the order the report lists them (the pairs first, then the baselines).
METHODS: dict[str, Method] = {
    method.name: method
    for method in (
        Method("hybrid", "Hybrid", "hybrid"),
        Method("pdqn", "P-DQN", "baseline"),
        Method("mpdqn", "MP-DQN", "baseline"),
        Method("qpamdp", "Q-PAMDP", "baseline"),
        Method("paddpg", "PA-DDPG", "baseline"),
        Method("hppo", "H-PPO", "baseline"),
        Method("hsac", "Hybrid SAC", "baseline"),
    )
}
HYBRID = "hybrid"


def uses_pair(algo: str) -> bool:
    """Whether the method ``algo`` is made of the ``discrete`` and ``continuous`` agents (an
    unknown name is taken for a pair, so that its configuration is checked as one)."""
    method = METHODS.get(algo)
    return method is None or method.uses_pair


def method_id(algo: str, discrete: str | None = None, continuous: str | None = None) -> str:
    """The identifier of a method: ``hybrid-dqn-sac`` for a pair, the baseline's name
    (``pdqn``) otherwise."""
    if algo == HYBRID:
        return f"{HYBRID}-{Pair(str(discrete), str(continuous)).id}"
    return algo


def display_name(name: str) -> str:
    """The display name of an algorithm or a baseline (``dqn`` → ``DQN``, ``pdqn`` →
    ``P-DQN``); unknown names are upper-cased."""
    name = name.lower()
    method = METHODS.get(name)
    if method is not None and method.kind == "baseline":
        return method.display
    return algorithm_display(name)


def method_display(algo: str, discrete: str | None = None, continuous: str | None = None) -> str:
    """How people read a method: ``DQN–SAC`` for a pair (an en dash), ``P-DQN`` otherwise."""
    if algo == HYBRID:
        return Pair(str(discrete), str(continuous)).display
    return display_name(algo)


def baseline_names() -> tuple[str, ...]:
    """The baselines, in report order."""
    return tuple(name for name, m in METHODS.items() if m.kind == "baseline")
