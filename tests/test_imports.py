"""The house's import rules, checked on the source (issue 15): no import cycles, no private names across modules.

The graph holds every ``import`` in ``src/animkit`` (module level and inside functions:
a lazy import that closes a loop is still a loop in the design); ``from X import name``
is an edge to ``X.name`` when that is a module (a ``.py`` or a compiled ``.c`` one), else
to ``X``.  A cycle is a strongly connected component of more than one module.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

from helpers import REPO

SRC = REPO / "src"


def _modules() -> dict[str, Path]:
    """Dotted name -> file, for every module and package of animkit (compiled ones by their .c source)."""
    found: dict[str, Path] = {}
    for path in (SRC / "animkit").rglob("*"):
        if path.suffix not in (".py", ".c") or "__pycache__" in path.parts:
            continue
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> list[tuple[str, str, int]]:
    """(target module, imported name or '', line) for every import in the module ``name``."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node.lineno) for a in node.names if a.name in modules]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if not source.startswith("animkit"):
                continue
            for a in node.names:
                sub = f"{source}.{a.name}"
                out.append((sub, "", node.lineno) if sub in modules else (source, a.name, node.lineno))
    return out


def _graph() -> tuple[dict[str, set[str]], dict[str, Path]]:
    modules = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in modules.items():
        if path.suffix == ".py":
            graph[name] |= {t for t, _, _ in _imports(name, path, modules) if t != name and t in modules}
    return graph, modules


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in list(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
    return found


def test_the_graph_sees_imports_of_every_kind() -> None:
    graph, modules = _graph()
    assert "animkit._native" in modules and "animkit.io.x._xtext" in modules  # compiled modules are nodes too
    assert "animkit.anim.frame" in graph["animkit.anim.player"]  # module level
    assert "animkit.anim.player" in graph["animkit.anim.evaluate"]  # inside a function
    assert "animkit._native" in graph["animkit.anim.kernels"]  # from package import compiled module
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles() -> None:
    graph, _ = _graph()
    cycles = _cycles(graph)
    detail = []
    for component in cycles:
        members = set(component)
        detail.append(", ".join(f"{m} -> {t}" for m in component for t in sorted(graph[m] & members)))
    assert not cycles, "import cycles:\n" + "\n".join(detail)


def test_no_private_names_imported_across_modules() -> None:
    modules = _modules()
    offenders = []
    for name, path in modules.items():
        if path.suffix != ".py":
            continue
        for target, imported, line in _imports(name, path, modules):
            leaf = imported or target.rpartition(".")[2]
            compiled = not imported and modules[target].suffix == ".c"
            private = leaf.startswith("_") and not leaf.startswith("__") and not compiled
            if private and target != name:
                offenders.append(f"{path.relative_to(REPO)}:{line} imports {imported or target} from {target}")
    assert not offenders, "\n".join(offenders)
