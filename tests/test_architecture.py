"""The shape of the code: imports flow one way, no module imports itself round a circle, modules stay small.

Every import statement counts, the ones inside functions too: a circle hidden behind a
function-level import is still a circle a reader has to hold in their head. Only imports under
``if TYPE_CHECKING:`` are left out: they are never executed, they only name types.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("miniwob_html", "browser_env", "agent", "trainers")
"""In the order of the flow: a package may import the ones before it, never one after it."""
MAX_LINES = 420
"""About 400 lines is a lot for one module (STYLE.md); past this a module wants splitting."""


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(name: str, path: Path) -> set[str]:
    """The project modules ``name`` imports anywhere in its file (``from a import b`` names a.b when it is one)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    tree = ast.parse(path.read_text(), str(path))
    typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If) and _is_type_checking(block.test)
                   for stmt in block.body for n in ast.walk(stmt)}
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _package_rank(module: str) -> int:
    return PACKAGES.index(module.split(".")[0])


def test_the_walk_sees_the_project() -> None:
    """A walk that found nothing would pass every check below."""
    assert {"trainers.dqn.trainer", "trainers.cli.main", "browser_env.env", "agent.qweb"} <= set(MODULES)
    assert "trainers.dqn.learner" in GRAPH["trainers.dqn.trainer"]
    assert "agent.encoding" in GRAPH["agent.qweb"] or "agent.encoding" in GRAPH["agent"]


def test_imports_flow_one_way() -> None:
    """``browser_env`` never imports ``agent`` or ``trainers``; ``agent`` never imports ``trainers``."""
    upward = sorted(f"{a} imports {b}" for a, deps in GRAPH.items() for b in deps
                    if _package_rank(b) > _package_rank(a))
    assert not upward, "\n".join(upward)


def _find_cycle() -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the walk's path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for dep in sorted(GRAPH.get(node, ())):
            if state.get(dep) == 1:
                return path[path.index(dep):] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(GRAPH):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_circles() -> None:
    """No module reaches itself through imports, module-level or inside functions."""
    cycle = _find_cycle()
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def test_the_circle_finder_finds_a_circle(monkeypatch: pytest.MonkeyPatch) -> None:
    """The check above can fail: a planted circle is found."""
    monkeypatch.setitem(GRAPH, "trainers.run.config", GRAPH["trainers.run.config"] | {"trainers.dqn.schedules"})
    cycle = _find_cycle()
    assert cycle is not None and {"trainers.run.config", "trainers.dqn.schedules"} <= set(cycle)


def test_modules_stay_small() -> None:
    """No Python module past MAX_LINES lines, no JavaScript file of the driver either."""
    files = list(MODULES.values()) + sorted((ROOT / "browser_env" / "js").glob("*.js"))
    long = sorted(f"{p.relative_to(ROOT)}: {n} lines" for p in files if (n := len(p.read_text().splitlines())) > MAX_LINES)
    assert not long, "\n".join(long)
