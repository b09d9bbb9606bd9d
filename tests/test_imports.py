"""The package's imports follow the pipeline: no circle, and no arrow up from the lower stages.

Every import of a cagepipe module (at module level or inside a function) is an arrow from the
importing module to the imported one; the graph is read from the source with `ast`.
"""

from __future__ import annotations

import ast
from pathlib import Path

import cagepipe

ROOT = Path(cagepipe.__file__).parent

BELOW = {
    "cagepipe.geometry": ("cagepipe.geometry", "cagepipe.errors", "cagepipe.files"),
    "cagepipe.physics": (
        "cagepipe.physics",
        "cagepipe.geometry",
        "cagepipe.errors",
        "cagepipe.files",
    ),
}
"""What each lower stage may import from cagepipe: itself and the rooms below it."""


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module name → the cagepipe modules it imports (a name imported from a package that is
    itself a module counts as that module)."""
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = {f"{node.module}.{a.name}" for a in node.names}
                if not names <= modules.keys():  # `from pkg import submodule` skips pkg
                    targets.add(node.module)
                targets |= names
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _within(name: str, rooms: tuple[str, ...]) -> bool:
    return any(name == r or name.startswith(r + ".") for r in rooms)


def test_the_cycle_finder_finds_a_circle_and_only_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_module_and_function_level_imports():
    graph = import_graph()
    assert "cagepipe.physics.hand_path" in graph["cagepipe.physics.simulate"]
    assert "cagepipe.study.certification.files" in graph["cagepipe.cli.study"]  # in a function


def test_no_module_imports_itself_back_through_others():
    assert cycles(import_graph()) == []


def test_geometry_and_physics_import_nothing_above_them():
    upward = [
        f"{name} -> {target}"
        for name, targets in import_graph().items()
        for room, allowed in BELOW.items()
        if _within(name, (room,))
        for target in sorted(targets)
        if not _within(target, allowed)
    ]
    assert upward == []
