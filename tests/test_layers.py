"""The layer rule of the package, kept true: imports only point down the stack, and nothing forms a cycle.

From the bottom up: ``errors``/``registry`` (foundation) → ``world`` → ``sim`` → ``agent`` → ``llm``
→ ``testing`` (the scripted model server)
→ ``learning`` → ``planners`` → ``robot`` → ``bench`` → ``cli``. A module may import its own
package and any package below it, never one above (imports inside functions count too).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "satplanner"
LAYERS: list[set[str]] = [
    {"errors", "failure", "records", "registry", "spec", "__init__"},
    {"world"},
    {"sim"},
    {"agent"},
    {"llm"},
    {"testing"},
    {"learning"},
    {"planners"},
    {"robot"},
    {"bench"},
    {"cli", "__main__"},
]


def _level(part: str) -> int:
    for i, layer in enumerate(LAYERS):
        if part in layer:
            return i
    raise AssertionError(f"satplanner.{part} is in no layer: add it to LAYERS in {__file__}")


def _module(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every ``satplanner.*`` module named by an import statement in ``path`` (relative ones resolved)."""
    out: set[str] = set()
    me = _module(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in out if m.startswith("satplanner.")}


def _files() -> list[Path]:
    return sorted(PKG.rglob("*.py"))


def _top(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(PKG)))
def test_imports_point_down_the_layers(path: Path) -> None:
    me = _top(_module(path))
    up = _upward(me, _imports(path))
    assert not up, f"{path.relative_to(PKG)} (layer {me}) imports from a higher layer: {up}"


def _upward(me: str, imports: set[str]) -> list[str]:
    """The imports of a module of top-level part ``me`` that name a higher layer."""
    mine = _level(me)
    return sorted(m for m in imports if _top(m) != me and (PKG / _top(m)).exists() and _level(_top(m)) > mine)


def _graph() -> dict[str, set[str]]:
    modules = {_module(p): p for p in _files()}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = set()
        for m in _imports(path):
            while m and m not in modules:
                m = m.rpartition(".")[0]
            if m and m != name and not name.startswith(m + "."):
                deps.add(m)
        graph[name] = deps
    return graph


def test_no_import_cycle() -> None:
    graph = _graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                cycle = [*stack[stack.index(w) :], w]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v)


def test_the_checker_sees_an_upward_import() -> None:
    """The rule is not vacuous: a world module importing the benchmark is caught, a bench one importing world is not."""
    assert _upward("world", {"satplanner.bench.store"}) == ["satplanner.bench.store"]
    assert _upward("bench", {"satplanner.world.hexmap"}) == []
