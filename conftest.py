"""Settings of every test run, the tests in tests/ and the doctests of src/pamdp alike: one
torch thread per process (2 shared cores) and headless pygame."""

from __future__ import annotations

import os

import torch

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
torch.set_num_threads(1)
