"""The one checkpoint format of every pamdp agent, and writing files that are never seen half
written.

A checkpoint is a zip file holding a JSON metadata member (its ``format`` key the version of
the layout, checked on load against a :class:`CheckpointFormat`) and binary members (SB3
archives for :class:`pamdp.HybridPolicy`, a torch state for the baselines). Agents declare
what they save; this module does the file handling, as Stable-Baselines3's
``common/save_util.py`` does for SB3's algorithms.
"""

from __future__ import annotations

import importlib
import json
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pamdp.spaces import ParameterLayout


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old or the new file, never half."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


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


# --- the archive ----------------------------------------------------------------------------
@dataclass(frozen=True)
class CheckpointFormat:
    """What one kind of agent writes into its checkpoint.

    :param kind: the agent kind named in messages (``"HybridPolicy"``, ``"baseline"``).
    :param meta_name: the JSON metadata member (``"hybrid.json"``).
    :param members: the binary members, all required.
    :param version: the ``format`` this version of pamdp writes and reads; raise it when the
        layout changes.
    :param schema: what the metadata must hold (:func:`check_meta`).
    :param renamed: metadata keys renamed within this format, ``{old: new}``: a checkpoint
        written under the old name loads as if written under the new one.
    """

    kind: str
    meta_name: str
    members: tuple[str, ...]
    version: int
    schema: dict[str, Schema]
    renamed: Mapping[str, str] = field(default_factory=dict)


def save_to_zip_file(
    path: str | Path, fmt: CheckpointFormat, meta: Mapping[str, Any], blobs: Mapping[str, bytes]
) -> None:
    """Write a checkpoint atomically: ``meta`` after ``format`` and ``pamdp_version``, then
    ``blobs`` (one per member of ``fmt``).

    :param path: the file, named as :func:`zip_path` says.
    """
    path = zip_path(path)
    meta = {"format": fmt.version, "pamdp_version": pamdp_version(), **meta}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(fmt.meta_name, json.dumps(meta, indent=2))
        for name in fmt.members:
            archive.writestr(name, blobs[name])
    tmp.replace(path)


def load_from_zip_file(
    path: str | Path, fmt: CheckpointFormat
) -> tuple[dict[str, Any], dict[str, bytes]]:
    """The metadata (checked against ``fmt.schema``) and the binary members of a checkpoint.

    :param path: the file, or its name without ``.zip`` (:func:`existing_zip_path`).
    :raises ValueError: naming the file if it is missing, not a zip file, truncated, of
        another kind or format, or if its metadata does not fit the schema.
    """
    path = existing_zip_path(path)
    if not path.exists():
        raise ValueError(f"{path} does not exist.")
    try:
        with zipfile.ZipFile(path) as archive:
            missing = {fmt.meta_name, *fmt.members} - set(archive.namelist())
            if not missing:
                meta = json.loads(archive.read(fmt.meta_name))
                blobs = {name: archive.read(name) for name in fmt.members}
    except (
        zipfile.BadZipFile, EOFError, ValueError, zipfile.LargeZipFile, OSError
    ) as e:  # json.JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise ValueError(f"{path} is corrupted or not a pamdp checkpoint: {e}") from e
    if missing:
        raise ValueError(
            f"{path} is not a pamdp {fmt.kind} checkpoint (missing {sorted(missing)})."
        )
    if isinstance(meta, dict) and meta.get("format") != fmt.version:
        raise ValueError(
            f"{path} has checkpoint format {meta.get('format')!r}; this version of pamdp reads "
            f"format {fmt.version}."
        )
    if isinstance(meta, dict):
        for old, new in fmt.renamed.items():
            if old in meta and new not in meta:
                meta[new] = meta.pop(old)
    return check_meta(meta, fmt.schema, f"{path} ({fmt.meta_name})"), blobs


def check_same_problem(
    path: str | Path,
    saved_layout: ParameterLayout,
    layout: ParameterLayout,
    saved_observation_shape: tuple[int, ...],
    observation_shape: tuple[int, ...],
) -> None:
    """Refuse to load an agent into an environment whose actions or observations differ from
    those it was trained on.

    :raises ValueError: naming both.
    """
    if saved_layout != layout:
        raise ValueError(
            f"{path} was trained on actions {saved_layout.describe()}, but the environment has "
            f"{layout.describe()}."
        )
    if tuple(saved_observation_shape) != tuple(observation_shape):
        raise ValueError(
            f"{path} was trained on observations of shape {tuple(saved_observation_shape)}, "
            f"but the environment's are {tuple(observation_shape)}."
        )


def import_object(qualified: str) -> Any:
    """``module:name`` → the object.

    :raises ValueError: if it cannot be imported.
    """
    module, _, name = qualified.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as e:
        raise ValueError(f"Cannot import {qualified!r}: {e}") from e


def import_class(qualified: str, path: str | Path, base: type, what: str) -> type:
    """The class a checkpoint names (``module:Class``), which must be a subclass of ``base``.

    :param what: ``base`` in words, for the message (``"an SB3 algorithm class"``).
    :raises ValueError: naming the file if the class cannot be imported or is not a ``base``.
    """
    try:
        cls = import_object(qualified)
    except ValueError as e:
        raise ValueError(
            f"{path} needs the class {qualified!r}, which is not available: {e.__cause__}"
        ) from e
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ValueError(f"{path} names {qualified!r}, which is not {what}.")
    return cls


def pamdp_version() -> str:
    """The installed pamdp's version (read late: this module loads while ``pamdp`` does)."""
    from pamdp import __version__

    return __version__
