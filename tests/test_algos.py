"""The algorithm registry and the pair type: every name in one place, parsed one way."""

from __future__ import annotations

import sys

import pytest

from pamdp.algos import ALGOS, ROLES, Pair, algorithm_display, algorithm_names


def test_every_algorithm_resolves_to_its_class_and_plays_its_roles() -> None:
    from pamdp.hybrid.algorithms import algorithm_name, resolve_algorithm

    for name, algo in ALGOS.items():
        cls = algo.load()
        assert cls.__name__ == algo.class_name and algorithm_name(cls) == name
        for role in ROLES:
            if role in algo.roles:
                assert resolve_algorithm(name, role) == (cls, {})
            else:
                with pytest.raises(TypeError, match=f"cannot be the {role} agent"):
                    resolve_algorithm(name, role)


def test_every_role_has_algorithms_and_every_name_its_display() -> None:
    assert algorithm_names("discrete")[:2] == ["dqn", "qrdqn"]
    assert "sac" in algorithm_names("continuous") and "sac" not in algorithm_names("discrete")
    assert algorithm_display("QRDQN") == "QR-DQN" and algorithm_display("mine") == "MINE"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("ppo-sac", ("ppo", "sac")),
        (" DQN-TD3 ", ("dqn", "td3")),
        ("qrdqn-crossq", ("qrdqn", "crossq")),
    ],
)
def test_a_pair_parses_and_prints_one_way(text: str, expected: tuple[str, str]) -> None:
    pair = Pair.parse(text)
    assert tuple(pair) == expected
    assert pair.id == str(pair) == "-".join(expected) and Pair.parse(pair.id) == pair
    assert pair.display == "–".join(ALGOS[name].display for name in expected)
    assert (pair.half("discrete"), pair.half("continuous")) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("ppo_sac", "written DISCRETE-CONTINUOUS"),
        ("ppo-sac-td3", "written DISCRETE-CONTINUOUS"),
        ("-sac", "written DISCRETE-CONTINUOUS"),
        ("foo-sac", "Unknown algorithm 'foo' in the pair 'foo-sac'; the discrete half"),
        ("sac-ppo", "'sac' cannot be the discrete half"),
        ("ppo-dqn", "'dqn' cannot be the continuous half"),
    ],
)
def test_a_bad_pair_is_refused_naming_the_problem(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Pair.parse(text)


def test_a_pair_has_only_two_halves() -> None:
    with pytest.raises(ValueError, match="role must be one of"):
        Pair("ppo", "sac").half("both")  # type: ignore[arg-type]


def test_the_registry_does_not_import_torch() -> None:
    import subprocess

    code = "import pamdp.algos, sys; assert 'torch' not in sys.modules, 'torch imported'"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
