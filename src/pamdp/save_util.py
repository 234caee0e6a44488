"""Checkpoint machinery shared by :class:`pamdp.HybridPolicy` and the baselines: file names
and the validation of the metadata."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pamdp.spaces import ParameterLayout


def zip_path(path: str | Path) -> Path:
    """The file ``save(path)`` writes: ``path`` itself if it ends in ``.zip``, else ``path``
    with ``.zip`` appended (as Stable-Baselines3 does), so that ``agent.v1`` and ``agent.v2``
    stay two files (``agent.v1.zip``, ``agent.v2.zip``)."""
    path = Path(path)
    return path if path.suffix == ".zip" else path.with_name(f"{path.name}.zip")


def existing_zip_path(path: str | Path) -> Path:
    """The file ``load(path)`` reads: ``path`` if it exists, else the name :func:`zip_path`
    gives it (which may not exist either; the reader then reports it missing)."""
    path = Path(path)
    return path if path.exists() else zip_path(path)


# --- metadata -------------------------------------------------------------------------------
#: A schema of checkpoint metadata: a type (or a tuple of types) the value must have, a dict of
#: the keys an object must have (more are allowed) and their schemas, or ``[schema]`` for a
#: list whose items all have ``schema``. ``float`` admits integers, and only ``bool`` admits
#: ``True``/``False``.
Schema = type | tuple[type, ...] | dict[str, Any] | list[Any]

#: The ``layout`` entry of a checkpoint (:func:`layout_to_meta`).
LAYOUT_SCHEMA: dict[str, Schema] = {"shapes": [[int]], "low": [float], "high": [float]}


def schema_problem(value: Any, schema: Schema, where: str = "") -> str | None:
    """What is wrong with ``value`` according to ``schema`` (``None`` if nothing), naming the
    offending key as a dotted path after ``where``."""
    name = repr(where) if where else "the metadata"
    if isinstance(schema, dict):
        if not isinstance(value, dict):
            return f"{name} must be a JSON object, got {_kind(value)}"
        for key, sub in schema.items():
            path = f"{where}.{key}" if where else key
            if key not in value:
                return f"the key {path!r} is missing"
            problem = schema_problem(value[key], sub, path)
            if problem is not None:
                return problem
        return None
    if isinstance(schema, list):
        if not isinstance(value, list):
            return f"{name} must be a list, got {_kind(value)}"
        for i, item in enumerate(value):
            problem = schema_problem(item, schema[0], f"{where}[{i}]")
            if problem is not None:
                return problem
        return None
    types = schema if isinstance(schema, tuple) else (schema,)
    if float in types:
        types = (*types, int)
    if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
        wanted = " or ".join("null" if t is type(None) else t.__name__ for t in types)
        return f"{name} must be {wanted}, got {_kind(value)}"
    return None


def check_meta(meta: Any, schema: Schema, source: str) -> dict[str, Any]:
    """``meta`` if it fits ``schema``.

    :param source: the file and member the metadata comes from, named in the message.
    :raises ValueError: naming the first key that is missing or of the wrong type.
    """
    problem = schema_problem(meta, schema)
    if problem is not None:
        raise ValueError(f"{source} is not valid pamdp checkpoint metadata: {problem}.")
    return meta


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {value!r}"


def layout_to_meta(layout: ParameterLayout) -> dict[str, Any]:
    """The JSON form of a parameter layout."""
    return {
        "shapes": [list(s) for s in layout.shapes],
        "low": layout.low.tolist(),
        "high": layout.high.tolist(),
    }


def layout_from_meta(meta: dict[str, Any], source: str) -> ParameterLayout:
    """The layout :func:`layout_to_meta` wrote (``meta`` fits :data:`LAYOUT_SCHEMA`).

    :raises ValueError: if the bounds do not fit the shapes.
    """
    layout = ParameterLayout(
        tuple(tuple(s) for s in meta["shapes"]),
        np.asarray(meta["low"], np.float64),
        np.asarray(meta["high"], np.float64),
    )
    dim = layout.slices[-1].stop if layout.slices else 0
    negative = any(d < 0 for shape in layout.shapes for d in shape)
    if negative or len(layout.low) != dim or len(layout.high) != dim:
        raise ValueError(
            f"{source} is not valid pamdp checkpoint metadata: the layout's shapes "
            f"{list(layout.shapes)} need {dim} bounds, it has {len(layout.low)} low and "
            f"{len(layout.high)} high."
        )
    return layout
