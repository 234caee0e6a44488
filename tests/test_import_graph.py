"""``src/pamdp`` has no import cycle: no module imports, at module level, a module that imports
it back (directly or through others). Imports inside functions (the lazy ones) are not edges;
imports under ``if TYPE_CHECKING:`` are, as they are read by type checkers and the docs."""

from __future__ import annotations

import ast
from pathlib import Path

import pamdp

SRC = Path(pamdp.__file__).parent


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_level_imports(tree: ast.Module, name: str, is_package: bool) -> set[str]:
    """The ``pamdp`` modules named by the module-level imports of ``tree`` (not those inside
    functions or classes); ``from a import b`` names ``a.b`` if that is a module, else ``a``."""
    package = name if is_package else name.rpartition(".")[0]
    found = set()
    stack: list[ast.stmt] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, (ast.If, ast.Try)):
            for block in (node.body, node.orelse, *getattr(node, "handlers", [])):
                stack.extend(block.body if isinstance(block, ast.ExceptHandler) else block)
            stack.extend(getattr(node, "finalbody", []))
    return found


def import_graph() -> dict[str, set[str]]:
    paths = sorted(SRC.rglob("*.py"))
    modules = {module_name(p): p for p in paths}
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        named = module_level_imports(tree, name, path.name == "__init__.py")
        graph[name] = {m for m in named if m in modules and m != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or ``None``."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_graph_is_read() -> None:
    graph = import_graph()
    assert "pamdp.evaluation" in graph["pamdp.base"]
    assert "pamdp.evaluation_types" in graph["pamdp.evaluation"]
    assert "pamdp.wrappers.decomposed" in graph["pamdp.wrappers"]  # a package's own imports


def test_find_cycle_finds_one() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_src_pamdp_has_no_import_cycle() -> None:
    assert find_cycle(import_graph()) is None


def test_every_public_name_is_listed_and_resolves() -> None:
    # the lazily loaded names (HybridPolicy, the views) too, so tab completion shows them
    listed = dir(pamdp)
    for name in pamdp.__all__:
        assert name in listed, name
        assert getattr(pamdp, name) is not None
