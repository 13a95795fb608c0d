"""The layout the package promises: imports run one way, each equation has one home.

* No import cycle among the package's modules, counting imports inside functions and
  imports of names from a package's ``__init__``.
* The model module imports nothing of the package but its errors.
* The formulas of the link transform (eq. 1) and of the Jacobian's columns (eq. 14–17,
  8–11) and the frame change (eq. 21) are written in one module.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import reconkin

ROOT = Path(reconkin.__file__).parent
PACKAGE = "reconkin"


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[:len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    target = _resolve(module, is_package, node.level, node.module)
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    targets.append(sub if sub in modules else target)
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                while t and t not in modules:       # reconkin.x.y -> nearest module
                    t = t.rpartition(".")[0]
                if t and t != module and t.split(".")[0] == PACKAGE:
                    graph[module].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _closure(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for w in graph[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def test_the_model_imports_nothing_above_it():
    """Data at the bottom: what the model imports, directly or not, holds no algorithm."""
    below = _closure(_graph(), "reconkin.model")
    above = {m for m in _modules() if m.split(".")[1:2] and m.split(".")[1] in {
        "transforms", "kinematics", "jacobian", "kernels", "codegen", "singularity",
        "catalogue", "gkm", "simplify", "io", "cli", "commands", "complexity", "api"}}
    assert below & above == set()
    assert "reconkin" not in below                   # nor the package's __init__


def _sources() -> dict[str, str]:
    return {m: p.read_text() for m, p in _modules().items()}


def test_each_equation_has_one_home():
    patterns = {
        "link transform, eq. 1": r"-\s*Kc\s*\*\s*S\b",
        "cross product of the vector method, eq. 14-17": r"\[1\]\s*\*\s*\w+\[2\]\s*-\s*\w+\[2\]\s*\*\s*\w+\[1\]",
        "rotation transposed of Newton-Euler, eq. 10-11": r"r00\s*\*\s*\w+\s*\+\s*r10\s*\*",
    }
    for what, pattern in patterns.items():
        homes = [m for m, text in _sources().items() if re.search(pattern, text)]
        assert homes == ["reconkin.kinematics"], (what, homes)


def test_the_numeric_path_does_not_import_sympy():
    code = ("import sys, reconkin; m = reconkin.load('pa10-6c'); "
            "m.jacobian([0.1] * 6); m.fkine([0.1] * 6); "
            "m.jacobian([0.1] * 6, method='newton-euler', frame='base'); "
            "print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
