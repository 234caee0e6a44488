"""File names of checkpoints, shared by :class:`pamdp.HybridPolicy` and the baselines."""

from __future__ import annotations

from pathlib import Path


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
