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


#: Modules whose every test counts as slow (they start Optuna studies and worker processes, or
#: train every agent); their own files are being reworked, so the mark is given here.
SLOW_MODULES = ("test_tune.py", "test_agent_contract.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.name in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
