"""Lazy pygame rendering shared by the benchmark environments.

Nothing here imports pygame at module import time: an environment built without a
``render_mode`` never touches it. Environments draw plain shapes on a :class:`Canvas` and
either return its pixels (``"rgb_array"``) or show them in a :class:`Window` (``"human"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


def check_render_mode(render_mode: str | None, supported: list[str]) -> str | None:
    """Return ``render_mode`` if it is ``None`` or in ``supported``, else raise ``ValueError``."""
    if render_mode is not None and render_mode not in supported:
        raise ValueError(f"render_mode must be None or one of {supported}, got {render_mode!r}")
    return render_mode


def _import_pygame() -> Any:
    try:
        import pygame
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise ImportError(
            "Rendering needs pygame: install it with `pip install 'pamdp[render]'`."
        ) from e
    return pygame


class Canvas:
    """An off-screen pygame surface of ``width`` x ``height`` pixels.

    :param width: width in pixels.
    :param height: height in pixels.
    """

    def __init__(self, width: int, height: int) -> None:
        self.pygame = _import_pygame()
        self.width, self.height = width, height
        self.surface = self.pygame.Surface((width, height))

    @property
    def draw(self) -> Any:
        """``pygame.draw``, for ``canvas.draw.circle(canvas.surface, ...)``."""
        return self.pygame.draw

    def fill(self, colour: tuple[int, int, int]) -> None:
        self.surface.fill(colour)

    def pixels(self) -> np.ndarray:
        """The canvas as an ``(height, width, 3)`` uint8 array."""
        return np.ascontiguousarray(
            np.transpose(self.pygame.surfarray.array3d(self.surface), (1, 0, 2))
        ).astype(np.uint8)


class Window:
    """A pygame window that shows canvases at a fixed frame rate.

    :param title: the window caption.
    :param fps: frames per second; :meth:`show` waits so as not to exceed it.
    """

    def __init__(self, title: str, fps: float) -> None:
        self.pygame = _import_pygame()
        self.title, self.fps = title, fps
        self._screen = None
        self._clock = None

    def show(self, canvas: Canvas) -> None:
        pygame = self.pygame
        if self._screen is None:
            pygame.display.init()
            pygame.display.set_caption(self.title)
            self._screen = pygame.display.set_mode((canvas.width, canvas.height))
            self._clock = pygame.time.Clock()
        pygame.event.pump()
        self._screen.blit(canvas.surface, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.fps)

    def close(self) -> None:
        if self._screen is not None:
            self.pygame.display.quit()
            self._screen = None
