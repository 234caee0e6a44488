"""What every pamdp environment agrees on: when ``step`` may be called, how the action index
``k`` is read, and which parameter shapes are accepted.

- ``step`` before the first ``reset`` and ``step`` after an episode ended (``terminated``)
  raise the same :class:`gymnasium.error.ResetNeeded` in every environment
  (:func:`step_refused`).
- ``k`` is an integer (Python or NumPy) in ``[0, K)``; a ``bool`` or a float is refused with a
  :class:`TypeError`, an integer out of range with a :class:`ValueError`
  (:func:`action_index`).
- A parameter whose ``Box`` has shape ``(1,)`` may also be given as a scalar
  (:func:`parameter_shape_ok`).

>>> action_index(2, ("run", "hop", "leap"), "(k, params)")
2
>>> action_index(True, ("run", "hop", "leap"), "(k, params)")
Traceback (most recent call last):
...
TypeError: The action index k must be an int in {0, 1, 2}; got True of type bool. ...
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded

#: Episode states of an environment: never reset, in an episode, the episode has ended.
NOT_STARTED, RUNNING, ENDED = 0, 1, 2


def step_refused(env_id: str, status: int) -> ResetNeeded:
    """The error for a ``step`` in state ``status`` (:data:`NOT_STARTED` or :data:`ENDED`).

    :param env_id: the environment's id, named in the message.
    :param status: why the step is refused.
    """
    if status == NOT_STARTED:
        return ResetNeeded(f"{env_id}: step() was called before reset(); call reset() first.")
    return ResetNeeded(
        f"{env_id}: step() was called after the episode ended (terminated=True); call reset() "
        "to start a new episode."
    )


def action_index(k: Any, names: Sequence[str], expected: str) -> int:
    """``k`` as an ``int`` in ``[0, len(names))``.

    :param k: the action index given to ``step``.
    :param names: the names of the discrete actions, for the message.
    :param expected: a description of a valid action, appended to the message.
    :raises TypeError: if ``k`` is a ``bool`` or not an integer.
    :raises ValueError: if ``k`` is out of range.
    """
    if type(k) is not int:
        try:
            if isinstance(k, (bool, np.bool_)):
                raise TypeError
            k = operator.index(k)
        except TypeError:
            choices = ", ".join(str(i) for i in range(len(names)))
            raise TypeError(
                f"The action index k must be an int in {{{choices}}}; got {k!r} of type "
                f"{type(k).__name__}. Expected {expected}."
            ) from None
    if not 0 <= k < len(names):
        choices = ", ".join(f"{i}: {name}" for i, name in enumerate(names))
        raise ValueError(
            f"The action index k must be in {{{choices}}}; got {k}. Expected {expected}."
        )
    return k


def split_action(
    action: Any, names: Sequence[str], expected: str, env_id: str
) -> tuple[int, Sequence[Any]]:
    """``(k, parameters)`` of an action given as a pair, with ``k`` read by :func:`action_index`.

    :raises TypeError: if ``action`` is not a pair whose second item has a length.
    """
    try:
        k, parameters = action
        len(parameters)
    except (TypeError, ValueError):
        raise TypeError(f"Expected a {env_id} action {expected}; got {action!r}.") from None
    return action_index(k, names, expected), parameters


def scalar_parameter(chosen: Any, k: int, names: Sequence[str], expected: str) -> float:
    """The value of action ``k``'s one-element parameter ``chosen`` (a scalar or shape ``(1,)``).

    :raises TypeError: if it is not a real number.
    :raises ValueError: if it is NaN or infinite.
    """
    try:
        value = float(chosen[0] if np.ndim(chosen) else chosen)
    except (TypeError, ValueError):
        raise TypeError(
            f"The parameter of action {k} ({names[k]}) must be a real number; got {chosen!r}. "
            f"Expected {expected}."
        ) from None
    if not math.isfinite(value):
        raise ValueError(f"The parameter of action {k} ({names[k]}) must be finite; got {value}.")
    return value


def parameter_shape_ok(shape: tuple[int, ...], box_shape: tuple[int, ...]) -> bool:
    """Whether a parameter of ``shape`` fits a ``Box`` of ``box_shape`` (a scalar fits ``(1,)``)."""
    return shape == box_shape or (shape == () and box_shape == (1,))


def check_parameter_shapes(
    parameters: Sequence[Any],
    shapes: Sequence[tuple[int, ...]],
    names: Sequence[str],
    expected: str,
) -> None:
    """Check that there is one parameter per action and that each fits its ``Box`` shape
    (:func:`parameter_shape_ok`).

    :raises ValueError: naming the action whose parameter does not fit, or the count.
    """
    if len(parameters) != len(shapes):
        raise ValueError(
            f"Expected {len(shapes)} parameter arrays, {expected}; got {len(parameters)}."
        )
    for i, (param, shape) in enumerate(zip(parameters, shapes)):
        if not parameter_shape_ok(np.shape(param), shape):
            raise ValueError(
                f"The parameter of action {i} ({names[i]}) must have shape {shape}; "
                f"got shape {np.shape(param)}. Expected {expected}."
            )
