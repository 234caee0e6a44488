"""The shared checks (:mod:`pamdp.checks`) and the contract :class:`pamdp.base.PamdpAgent`
declares."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pamdp.base import PamdpAgent
from pamdp.checks import one_line, positive_int


@pytest.mark.parametrize(("value", "expected"), [(1, 1), (np.int64(7), 7), (1e5, 100_000)])
def test_positive_int_accepts_positive_whole_numbers(value: Any, expected: int) -> None:
    result = positive_int("n", value)
    assert result == expected and type(result) is int


@pytest.mark.parametrize("value", [0, -3, 1.5, True, "100", None, float("nan")])
def test_positive_int_names_the_value(value: Any) -> None:
    with pytest.raises(ValueError, match=rf"^budget must be a positive integer, got {value!r}\.$"):
        positive_int("budget", value)


def test_one_line_collapses_whitespace_and_names_the_type() -> None:
    error = RuntimeError("line one\n   line two\tend ")
    assert one_line(error) == "RuntimeError: line one line two end"
    assert one_line(error, with_type=False) == "line one line two end"
    assert one_line(KeyboardInterrupt()) == "KeyboardInterrupt"


class Partial(PamdpAgent):
    def learn(self, total_timesteps: int, **kwargs: Any) -> PamdpAgent:
        return self

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]:
        return 0, None

    def save(self, path: Any) -> None:
        pass


def test_pamdp_agent_declares_learn_predict_save_and_load() -> None:
    assert PamdpAgent.__abstractmethods__ == {"learn", "predict", "save", "load"}
    with pytest.raises(TypeError, match="load"):
        Partial()  # type: ignore[abstract]

    class Complete(Partial):
        @classmethod
        def load(cls, path: Any, env: Any = None, **kwargs: Any) -> PamdpAgent:
            return cls()

    assert isinstance(Complete.load("x"), Complete)
