"""The package's import graph, read from the source (every import, at module level or in a
function, ``TYPE_CHECKING`` ones too): module -> the modules it imports from.

A name taken from a package (``from aero_rig_nodes.physics.vehicle import CarParams``) is an
arrow to the module that defines it when the package exports it lazily (``physics.lazy``), to
the package's ``__init__`` otherwise. Only the package's own modules are nodes of the graph.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = "aero_rig_nodes"


def module_name(path: Path, pkg: Path) -> str:
    rel = path.relative_to(pkg.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _lazy_map(tree: ast.Module, package: str) -> dict[str, str]:
    """name -> submodule, from a ``lazy_exports(__name__, {...})`` call in a package's __init__."""
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "lazy_exports" and len(node.args) == 2:
            table = ast.literal_eval(node.args[1])
            for sub, names in table.items():
                out.update({name: f"{package}.{sub}" for name in names})
    return out


def import_graph(pkg: Path) -> dict[str, set[str]]:
    files = {module_name(p, pkg): p for p in sorted(pkg.rglob("*.py"))}
    trees = {m: ast.parse(p.read_text(), str(p)) for m, p in files.items()}
    lazy = {m: _lazy_map(t, m) for m, t in trees.items() if files[m].name == "__init__.py"}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, tree in trees.items():
        here = mod if files[mod].name == "__init__.py" else mod.rsplit(".", 1)[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = here.split(".")
                    anchor = anchor[:len(anchor) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                targets = []
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in files:
                        targets.append(sub)
                    elif alias.name in lazy.get(base, {}):
                        targets.append(lazy[base][alias.name])
                    else:
                        targets.append(base)
            else:
                continue
            graph[mod] |= {t for t in targets if t in files and t != mod}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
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
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found
