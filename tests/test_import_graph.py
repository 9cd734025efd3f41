"""The package's import graph has no cycle, read from the source with ast (nothing is imported).

Every ``import``/``from ... import`` of a dctsync module counts as an edge, wherever it stands: at module
level, inside a function (a lazy import only hides a cycle until the first call), or under ``TYPE_CHECKING``.
``from dctsync.x import name`` is an edge to ``dctsync.x.name`` when that is a module, else to ``dctsync.x``.
Importing ``dctsync.a.b`` also runs ``dctsync/a/__init__.py``; that implicit edge is not counted, because a
package's ``__init__`` that re-exports its submodules (``dctsync.cli``, ``dctsync.sweep``) would otherwise be
in a cycle with every submodule by construction. Submodules importing names from their own package's
``__init__`` are counted, and are what would make such a cycle real.
"""

from __future__ import annotations

import ast
from pathlib import Path

import dctsync

PACKAGE_ROOT = Path(dctsync.__file__).parent
#: Modules a build writes (setup.py records the commit), absent from a source tree: no edge, not the package.
GENERATED = {"dctsync._build_commit"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(path): path for path in sorted(PACKAGE_ROOT.rglob("*.py"))}


def _resolve_relative(module: str, is_package: bool, level: int, target: str | None) -> str:
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join(base + ([target] if target else []))


def import_graph() -> dict[str, set[str]]:
    """Each dctsync module -> the dctsync modules it imports anywhere in its source."""
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = (_resolve_relative(name, is_package, node.level, node.module)
                          if node.level else node.module or "")
                for alias in node.names:
                    submodule = f"{source}.{alias.name}"
                    targets.append(submodule if submodule in modules else source)
            for target in targets:
                if target in GENERATED:
                    continue
                # "import dctsync.a.b" names the deepest module that exists
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name and target.split(".")[0] == "dctsync":
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a list of modules (first == last), or None."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_cycle_between_dctsync_modules():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_graph_sees_function_level_and_relative_imports():
    """The reader could be blind and pass trivially: it must see edges that are known to exist."""
    graph = import_graph()
    assert "dctsync.studies.report" in graph["dctsync.studies.reproduce"]  # write_report, imported in a function
    assert "dctsync.drag.clutch" in graph["dctsync.drag"]
    assert sum(len(edges) for edges in graph.values()) > 200


def test_find_cycle_reports_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
