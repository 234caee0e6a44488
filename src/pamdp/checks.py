"""The checks and messages every layer shares: :func:`positive_int` for counts and budgets, and
:func:`one_line` for errors shown on one line (a CLI's ``error:`` line, a run's summary)."""

from __future__ import annotations

import numbers
from typing import Any


def positive_int(name: str, value: Any) -> int:
    """``value`` as an ``int`` if it is a positive whole number (``100``, ``np.int64(100)``,
    ``1e5``; not ``1.5``, ``True`` or ``"100"``).

    :param name: what the value is, for the error message.
    :param value: the value to check.
    :raises ValueError: naming ``name`` and the value otherwise.

    Example::

        >>> positive_int("n_envs", 4.0)
        4
        >>> positive_int("n_envs", 0)
        Traceback (most recent call last):
        ...
        ValueError: n_envs must be a positive integer, got 0.
    """
    if (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and float(value).is_integer()
        and value >= 1
    ):
        return int(value)
    raise ValueError(f"{name} must be a positive integer, got {value!r}.")


def one_line(error: BaseException, with_type: bool = True) -> str:
    """``error``'s message on one line (whitespace collapsed), after its type's name unless
    ``with_type`` is false (for the errors whose message says everything, such as ours).

    :param error: the exception.
    :param with_type: whether to start with ``TypeName:``.

    Example::

        >>> one_line(OSError("disk\\n   full"))
        'OSError: disk full'
        >>> one_line(ValueError("bad\\nvalue"), with_type=False)
        'bad value'
    """
    message = " ".join(str(error).split())
    if not with_type:
        return message
    return f"{type(error).__name__}: {message}" if message else type(error).__name__
