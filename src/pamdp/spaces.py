"""PAMDP action spaces: validation, the flat parameter layout and ``[-1, 1]`` scaling.

A parameterised action space is ``Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1}))``: the agent
picks a discrete action ``k`` and supplies parameters for it, drawn from ``Box_k``. Boxes may be
empty (shape ``(0,)``) for actions without parameters. Continuous agents see all parameters as
one flat vector normalised to ``[-1, 1]``; :class:`ParameterLayout` says which slice of that
vector belongs to which action and maps it to and from the environment's bounds.

Reference: Masson, Ranchod & Konidaris (2016), "Reinforcement Learning with Parameterized
Actions", AAAI.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
from gymnasium import spaces

PamdpAction = tuple[int, tuple[np.ndarray, ...]]

EXPECTED_STRUCTURE = "Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1})), one bounded Box per action"


def one_of_parameter_boxes(space: spaces.OneOf) -> tuple[spaces.Box, ...]:
    """The parameter ``Box`` of each action of a ``OneOf`` action space.

    Gymnasium's ``OneOf((S_0, ..., S_{K-1}))`` is the direct sum of its subspaces: an action is
    ``(k, x)`` with ``x`` in ``S_k``, which is a parameterised action when every ``S_k`` is a
    ``Box`` (``Discrete(1)`` stands for an action without parameters and gets an empty ``Box``).

    :raises TypeError: if a subspace is neither a ``Box`` nor ``Discrete(1)``, saying which.
    """
    boxes = []
    for k, subspace in enumerate(space.spaces):
        if isinstance(subspace, spaces.Box):
            boxes.append(subspace)
        elif isinstance(subspace, spaces.Discrete) and subspace.n == 1:
            boxes.append(spaces.Box(0.0, 0.0, (0,), np.float32))
        else:
            raise TypeError(
                f"A OneOf action space is a PAMDP when each of its subspaces is the parameter "
                f"Box of one action (or Discrete(1) for an action without parameters); subspace "
                f"{k} of {space!r} is {subspace!r}."
            )
    return tuple(boxes)


def check_pamdp_action_space(space: spaces.Space) -> ParameterLayout:
    """Check that ``space`` is a PAMDP action space and return its :class:`ParameterLayout`.

    :param space: the environment's action space.
    :return: the flat parameter layout of ``space``.
    :raises TypeError: if ``space`` is not ``Tuple(Discrete(K), Tuple(Box_0..Box_{K-1}))`` with
        finite bounds; the message shows the expected structure and what was found.
    """
    found = f"got {space!r}"
    if isinstance(space, spaces.OneOf):
        one_of_parameter_boxes(space)  # explains what is wrong with the subspaces, if anything
        raise TypeError(
            f"Expected a PAMDP action space {EXPECTED_STRUCTURE}; {found}. That is Gymnasium's "
            "way of writing one: wrap the environment in pamdp.OneOfParameters for the nested "
            "layout (HybridPolicy, PamdpToMdp, make_views, the baselines and pamdp train do so "
            "themselves)."
        )
    if not (isinstance(space, spaces.Tuple) and len(space.spaces) == 2):
        hint = ""
        if isinstance(space, spaces.Tuple) and len(space.spaces) > 2:
            hint = (
                " (the flattened layout Tuple(Discrete(K), Box_0, ..., Box_{K-1}) must be nested:"
                " Tuple(Discrete(K), Tuple(Box_0, ..., Box_{K-1})))"
            )
        raise TypeError(f"Expected a PAMDP action space {EXPECTED_STRUCTURE}; {found}{hint}.")
    discrete, parameters = space.spaces
    if not isinstance(discrete, spaces.Discrete) or discrete.start != 0:
        raise TypeError(
            f"Expected {EXPECTED_STRUCTURE}: the first element must be Discrete(K) starting at 0; "
            f"{found}."
        )
    if isinstance(parameters, spaces.Box):
        raise TypeError(
            f"Expected {EXPECTED_STRUCTURE}; {found}. For one Box shared by all actions, wrap the "
            "environment in pamdp.SharedParameters."
        )
    if not isinstance(parameters, spaces.Tuple) or len(parameters.spaces) != discrete.n:
        raise TypeError(
            f"Expected {EXPECTED_STRUCTURE} with exactly K={discrete.n} Boxes; {found}."
        )
    for k, box in enumerate(parameters.spaces):
        if not isinstance(box, spaces.Box):
            raise TypeError(
                f"Expected {EXPECTED_STRUCTURE}; the parameters of action {k} are {box!r}, "
                "not a Box."
            )
        if not (np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))):
            raise TypeError(
                f"Expected {EXPECTED_STRUCTURE}; the parameters of action {k} have unbounded "
                f"limits ({box!r}), which cannot be normalised to [-1, 1]. Give the environment "
                "finite parameter bounds."
            )
    return ParameterLayout.from_boxes(parameters.spaces)


def is_pamdp_action_space(space: spaces.Space) -> bool:
    """Whether ``space`` is a PAMDP action space accepted by :func:`check_pamdp_action_space`."""
    try:
        check_pamdp_action_space(space)
    except TypeError:
        return False
    return True


@dataclass(frozen=True, eq=False)
class ParameterLayout:
    """Where each action's parameters sit in the flat parameter vector, and their bounds.

    :param shapes: the shape of each action's parameter ``Box``.
    :param low: the flat lower bounds (float64), concatenated in action order.
    :param high: the flat upper bounds (float64).

    >>> layout = ParameterLayout.from_boxes([spaces.Box(0, 30, (1,)), spaces.Box(0, 1, (0,))])
    >>> layout.n_actions, layout.dim, layout.slices
    (2, 1, (slice(0, 1, None), slice(1, 1, None)))
    """

    shapes: tuple[tuple[int, ...], ...]
    low: np.ndarray
    high: np.ndarray
    slices: tuple[slice, ...] = field(init=False)
    dtypes: tuple[np.dtype, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        starts = np.cumsum([0] + [int(np.prod(s)) for s in self.shapes])
        object.__setattr__(
            self, "slices", tuple(slice(int(a), int(b)) for a, b in pairwise(starts))
        )
        if not self.dtypes:
            object.__setattr__(self, "dtypes", tuple(np.dtype(np.float32) for _ in self.shapes))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ParameterLayout):
            return NotImplemented
        return (
            self.shapes == other.shapes
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    __hash__ = None  # type: ignore[assignment]  # mutable numpy fields

    @classmethod
    def from_boxes(cls, boxes: Sequence[spaces.Box]) -> ParameterLayout:
        """Build the layout of a sequence of per-action parameter boxes."""
        low = np.concatenate([np.asarray(b.low, np.float64).ravel() for b in boxes] or [[]])
        high = np.concatenate([np.asarray(b.high, np.float64).ravel() for b in boxes] or [[]])
        return cls(
            shapes=tuple(tuple(b.shape) for b in boxes),
            low=low,
            high=high,
            dtypes=tuple(b.dtype for b in boxes),
        )

    @property
    def n_actions(self) -> int:
        """K, the number of discrete actions."""
        return len(self.shapes)

    @property
    def dim(self) -> int:
        """P, the total number of parameters of all actions."""
        return int(self.low.size)

    @property
    def sizes(self) -> tuple[int, ...]:
        """The number of parameters of each action."""
        return tuple(s.stop - s.start for s in self.slices)

    def normalized_space(self) -> spaces.Box:
        """The flat parameter box ``[-1, 1]^P`` that continuous agents act in.

        An environment whose actions have no parameters at all (P = 0) still gets a
        one-dimensional box, since SB3 agents cannot act in an empty one; its value is ignored.
        """
        return spaces.Box(-1.0, 1.0, (max(self.dim, 1),), np.float32)

    def to_env(self, normalized: np.ndarray) -> np.ndarray:
        """Map flat parameters from ``[-1, 1]`` to the environment's bounds.

        Values outside ``[-1, 1]`` are clipped first, so the result is always within bounds.
        Works on a single vector ``(P,)`` or a batch ``(n, P)``.
        """
        normalized = np.asarray(normalized, np.float64)[..., : self.dim]
        unit = (np.clip(normalized, -1.0, 1.0) + 1.0) * 0.5
        return self.low + unit * (self.high - self.low)

    def to_normalized(self, params: np.ndarray) -> np.ndarray:
        """Map flat parameters in the environment's bounds to ``[-1, 1]`` (inverse of
        :meth:`to_env`); a zero-width bound maps to 0."""
        params = np.asarray(params, np.float64)
        width = self.high - self.low
        safe = np.where(width > 0, width, 1.0)
        return np.where(width > 0, 2.0 * (params - self.low) / safe - 1.0, 0.0)

    def split(self, flat: np.ndarray) -> tuple[np.ndarray, ...]:
        """Cut one flat parameter vector into the tuple of per-action arrays the env expects."""
        flat = np.asarray(flat)
        return tuple(
            flat[s].astype(dtype, copy=False).reshape(shape)
            for s, shape, dtype in zip(self.slices, self.shapes, self.dtypes)
        )

    def join(self, params: Sequence[Any]) -> np.ndarray:
        """Concatenate per-action parameters into one flat float64 vector (inverse of
        :meth:`split`)."""
        if len(params) != self.n_actions:
            raise ValueError(
                f"Expected parameters for {self.n_actions} actions, got {len(params)}."
            )
        return np.concatenate(
            [np.asarray(p, np.float64).reshape(-1) for p in params] or [np.zeros(0)]
        )

    def action(self, k: int, flat_env_params: np.ndarray) -> PamdpAction:
        """The nested PAMDP action ``(k, (p_0, ..., p_{K-1}))`` from ``k`` and flat parameters
        in the environment's bounds."""
        return int(k), self.split(flat_env_params)

    def check_finite(self, k: int, flat_params: np.ndarray, source: str) -> None:
        """Raise ``ValueError`` if the parameters of action ``k`` are not all finite.

        :param flat_params: a flat parameter vector (in any units).
        :param source: who produced the parameters, named in the message.
        """
        chosen = np.asarray(flat_params)[self.slices[k]]
        if not np.all(np.isfinite(chosen)):
            raise ValueError(
                f"{source} produced non-finite parameters {chosen.tolist()} for action {k}."
            )

    def describe(self) -> str:
        """A one-line description, e.g. ``K=3, P=3: 0:(1,) [0, 30] | 1:(1,) [0, 720] | ...``."""
        parts = []
        for k, (s, shape) in enumerate(zip(self.slices, self.shapes)):
            lo, hi = self.low[s], self.high[s]
            parts.append(f"{k}:{shape} [{np.round(lo, 4).tolist()}, {np.round(hi, 4).tolist()}]")
        return f"K={self.n_actions}, P={self.dim}: " + " | ".join(parts)
