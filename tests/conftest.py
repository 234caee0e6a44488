"""The fixtures of the test modules (the run's settings are in the repository's conftest.py; what
test modules share otherwise is in ``helpers.py``)."""

from __future__ import annotations

import pytest


@pytest.fixture
def headless_sdl(monkeypatch: pytest.MonkeyPatch) -> None:
    """pygame without a display or sound card (skips the test if pygame is missing)."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")
    pytest.importorskip("pygame")
