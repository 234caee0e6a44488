"""The examples in the docstrings run and show what they claim."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "pamdp.spaces",
    "pamdp.envs.bandit",
    "pamdp.envs.contract",
    "pamdp.envs.moving",
    "pamdp.wrappers.adapters",
    "pamdp.wrappers.decomposed",
    "pamdp.wrappers.flat_action",
    "pamdp.hybrid.views",
    "pamdp.hybrid.policy",
    "pamdp.presets",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
