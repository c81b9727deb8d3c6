"""The import graph of ``src/equivsys``: no circles, and the layer rules.

Every ``import`` and ``from ... import`` counts, at module level or inside a function. An
import ``from a.b import c`` is an edge to ``a.b.c`` when that is a module, else to ``a.b``;
relative imports are resolved. (A submodule's implicit import of its parent package is not an
edge: only what the code names.)
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "equivsys"


def _modules() -> dict[str, Path]:
    out = {}
    for p in SRC.rglob("*.py"):
        parts = list(p.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _edges(name: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "equivsys":
                    out.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "equivsys":
                continue
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.add(sub if sub in MODULES else mod)
    return {e for e in out if e in MODULES and e != name}


GRAPH = {name: _edges(name, path) for name, path in MODULES.items()}


def _cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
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

    import sys

    sys.setrecursionlimit(10_000)
    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    assert _cycles() == []


def _in(name: str, *packages: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in packages)


#: (modules, packages they must not import, why)
RULES = [
    ("equivsys.controller", ("equivsys.cli", "equivsys.studies", "equivsys.reproduce",
                             "equivsys.report", "equivsys.scenarios", "equivsys.sim"),
     "the controller knows no scenario, simulator or report"),
    ("equivsys.sim", ("equivsys.controller", "equivsys.scenarios", "equivsys.report",
                      "equivsys.reproduce", "equivsys.studies", "equivsys.cli"),
     "the simulator drives any controller through equivsys.protocol"),
    ("equivsys.models", ("equivsys",), "models is the ground floor of the domain"),
    ("equivsys.state", ("equivsys",), "the state module imports only equivsys.io"),
    ("equivsys.io", ("equivsys",), "ground floor"),
    ("equivsys.protocol", ("equivsys",), "ground floor (and equivsys._codegen)"),
    ("equivsys._codegen", ("equivsys",), "ground floor (and equivsys._cachedir)"),
    ("equivsys._cachedir", ("equivsys",), "ground floor"),
    ("equivsys.identify", ("equivsys.design", "equivsys.supervise", "equivsys.controller",
                           "equivsys.sim", "equivsys.report"),
     "the identifiers never import design or the supervisor"),
    ("equivsys.realize", ("equivsys.design", "equivsys.supervise", "equivsys.controller",
                          "equivsys.identify", "equivsys.sim"), "realization is pure"),
    ("equivsys.design", ("equivsys.supervise", "equivsys.controller", "equivsys.identify",
                         "equivsys.sim", "equivsys.scenarios", "equivsys.report"),
     "design is pure"),
    ("equivsys.supervise", ("equivsys.controller", "equivsys.sim", "equivsys.scenarios",
                            "equivsys.report"), "the supervisor's logic is below them"),
    ("equivsys.report", ("equivsys.reproduce", "equivsys.scenarios", "equivsys.sim",
                         "equivsys.controller", "equivsys.studies", "equivsys.cli"),
     "report only formats and draws"),
]
ALLOWED = {"equivsys.state": {"equivsys.io"}, "equivsys.protocol": {"equivsys._codegen"},
           "equivsys._codegen": {"equivsys._cachedir"}}


@pytest.mark.parametrize("layer, banned, why", RULES, ids=[r[0] for r in RULES])
def test_layer_rules(layer, banned, why):
    bad = sorted((m, e) for m, edges in GRAPH.items() if _in(m, layer) for e in edges
                 if _in(e, *banned) and not _in(e, layer) and e not in ALLOWED.get(m, ()))
    assert not bad, f"{why}: {bad}"
