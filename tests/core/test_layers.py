"""The package's import graph: no cycles, and every arrow points down the layers of DESIGN.md.

Every ``import`` statement counts, wherever it stands (module level, inside a function, under
``TYPE_CHECKING``): a lazy import is still a dependency, and a cycle hidden in a function body is
still a cycle. The graph is read from the source with :mod:`ast`, so nothing is imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "reflexsim"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _resolve(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict[str, set[str]]:
    """Module → the reflexsim modules it imports (a package's ``__init__`` is its name)."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(mod, is_pkg, node)
                # `from . import x` names a submodule when one exists, else an attribute.
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base
                           for a in node.names]
            for t in targets:
                while t and t not in mods:  # `import a.b.c` imports the deepest module known
                    t = t.rpartition(".")[0]
                if t.startswith("reflexsim") and t != mod and t != "reflexsim":
                    graph[mod].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_is_read():
    g = import_graph()
    # A known arrow, so an empty graph (a parser that reads nothing) cannot pass the rest.
    assert "reflexsim.params" in g["reflexsim.race"]


def test_no_import_cycle():
    assert _cycles(import_graph()) == []


def _under(mod: str, prefixes: tuple[str, ...]) -> bool:
    return any(mod == p or mod.startswith(p + ".") for p in prefixes)


#: (importer prefix, what it must not import, why) — DESIGN.md's "an arrow never runs back up".
RULES = [
    (("reflexsim",), ("reflexsim.cli",), "nothing in the library imports the CLI"),
    (("reflexsim.blocks",), ("reflexsim.board", "reflexsim.engine", "reflexsim.driver",
                             "reflexsim.race",
                             "reflexsim.brain", "reflexsim.spice", "reflexsim.mcu"),
     "a part imports no board, engine, experiment or external-program wrapper"),
    (("reflexsim.board",), ("reflexsim.engine", "reflexsim.brain", "reflexsim.race"),
     "the board imports no engine"),
    (("reflexsim.engine",), ("reflexsim.board", "reflexsim.blocks", "reflexsim.brain",
                             "reflexsim.race"), "the engine knows no part and no brain"),
    (("reflexsim.driver",), ("reflexsim.engine", "reflexsim.board", "reflexsim.blocks",
                             "reflexsim.brain", "reflexsim.race", "reflexsim.mcu",
                             "reflexsim.spice"),
     "the run loop knows the simulator and its controller only through protocols"),
    (("reflexsim.brain",), ("reflexsim.engine", "reflexsim.mcu", "reflexsim.race"),
     "the brain talks to the engine through a protocol"),
    (("reflexsim.spice", "reflexsim.mcu"),
     ("reflexsim.race", "reflexsim.tuning", "reflexsim.sweep", "reflexsim.montecarlo",
      "reflexsim.learn", "reflexsim.cli"),
     "the external-program wrappers depend only downward"),
]


@pytest.mark.parametrize("importers,forbidden,why", RULES, ids=[r[2] for r in RULES])
def test_arrows_point_down(importers, forbidden, why):
    g = import_graph()
    bad = sorted(f"{m} -> {t}" for m, targets in g.items() if _under(m, importers)
                 and not _under(m, ("reflexsim.cli",)) for t in targets if _under(t, forbidden))
    assert bad == [], why


def test_public_api_is_lazy_and_complete():
    """``import reflexsim`` pulls in no numpy (the CLI's start-up depends on it), every name
    of ``__all__`` resolves, and ``__all__`` lists exactly the names the module maps."""
    import subprocess
    import sys

    code = ("import sys, reflexsim; heavy = [m for m in ('numpy', 'scipy', 'matplotlib') "
            "if m in sys.modules]; print(heavy); "
            "[getattr(reflexsim, n) for n in reflexsim.__all__]; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "[]" and out[1] == "ok"
    import reflexsim

    assert set(reflexsim.__all__) == set(reflexsim._API) | {"__version__"}
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        reflexsim.nope  # noqa: B018


def test_public_names_survive_their_modules_being_imported():
    """A public function named like a submodule would be replaced by the module the moment
    the submodule is imported; none is (``simulate`` lives in ``simulation``, ``tune`` in
    ``tuning``)."""
    import importlib

    import reflexsim

    for mod in {m for m in reflexsim._API.values()}:
        importlib.import_module(mod)
    for name in reflexsim._API:
        obj = getattr(reflexsim, name)
        assert not isinstance(obj, type(reflexsim)), f"reflexsim.{name} is a module"
