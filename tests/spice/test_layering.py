"""spice/ depends only downward: its modules import one another without a cycle (function-level
imports included), and import nothing of the command line."""

from __future__ import annotations

import ast
from pathlib import Path

import reflexsim.spice

SPICE = Path(reflexsim.spice.__file__).parent


def _imports(path: Path) -> set[str]:
    """Modules of ``reflexsim.spice`` that ``path`` imports, anywhere in its body."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:  # from . import x, y
                out.update(a.name for a in node.names if (SPICE / f"{a.name}.py").exists())
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "reflexsim.spice."):
            out.add(node.module.split(".")[2])
    return out


def test_spice_modules_import_no_cycle():
    graph = {p.stem: _imports(p) - {p.stem} for p in SPICE.glob("*.py")
             if p.stem != "__init__"}
    assert graph["board_check"] and "verification" in graph  # the graph is really read
    done: set[str] = set()

    def visit(mod: str, path: tuple[str, ...]) -> None:
        assert mod not in path, "import cycle: " + " -> ".join((*path, mod))
        if mod in done:
            return
        for dep in sorted(graph.get(mod, ())):
            visit(dep, (*path, mod))
        done.add(mod)

    for mod in sorted(graph):
        visit(mod, ())


def test_spice_imports_no_command_line():
    for p in SPICE.glob("*.py"):
        if p.stem == "cli":
            continue
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                mod = "." * node.level + (node.module or "")
                assert "cli" not in mod.split("."), f"{p.name} imports {mod}"
