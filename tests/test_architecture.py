"""The layout the package promises, checked on the source of every module.

The import graph is read from the syntax trees, and it counts every way one module
makes another run:

* ``import`` and ``from ... import`` statements, absolute or relative at any depth, at
  module level or inside functions; a name imported from a package's ``__init__``
  counts as importing that ``__init__`` (unless the name is a submodule);
* ``importlib.import_module(...)`` and ``__import__(...)`` calls, their names given as
  literals or f-strings of ``__package__``, ``__name__`` and ``module.__name__``;
  a name with a part that cannot be read (``f"{__name__}.{name}"``) imports every
  submodule of the package it starts with;
* helpers in the style of ``_module("kernels")``: a function that imports a name made
  from its parameter is resolved at each of its calls;
* module names in tables (``"reconkin.catalogue.worker"``, ``"catalogue.worker"``) and
  the imports in code strings that a child process runs: the module holding the table
  imports them; an ``import_module(x)`` of an ``x`` the test cannot read must be
  covered by such a table, or named in :data:`OUTSIDE_NAMES`;
* ``pkgutil`` discovery: ``pkgutil.iter_modules(pkg.__path__)`` imports every
  submodule of ``pkg``.

On that graph: no cycle; no private name (a leading underscore) imported or used from
another package's module; no module over :data:`MAX_LINES` lines; the layers run one
way (:data:`LAYERS`); and the link transform of eq. 1 and the cross product of the
vector method (eq. 14–17) are written, whatever their variables are called, only in
:mod:`reconkin.kinematics`.

Findings that are known and being worked on are listed in :data:`KNOWN_FINDINGS`; an
entry whose finding is gone makes the test fail, so that the list only shrinks.
"""

from __future__ import annotations

import ast
import itertools
import subprocess
import sys
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import pytest

import reconkin

ROOT = Path(reconkin.__file__).parent
PACKAGE = "reconkin"
MAX_LINES = 500

#: Known findings, each with the reason it is still there. Delete an entry when its fix
#: lands (the test fails while an entry names a finding that is gone). Keys:
#: ``"cycle: A -> B"`` an import of B by A that closes a cycle; ``"private: A -> B._x"``
#: a private name of another package used by A; ``"layer: A -> B"`` an import of a
#: higher layer; ``"size: A"`` a module over MAX_LINES lines; ``"home: what: A"`` an
#: equation written outside kinematics.
KNOWN_FINDINGS: dict[str, str] = {
    "layer: reconkin.gkm -> reconkin.gkm.geometry_file": "the gkm package re-exports its "
        "geometry file parser (I/O) beside the unified model",
}

#: Modules whose ``import_module(name)`` of a name the test cannot read imports only
#: packages from outside reconkin.
OUTSIDE_NAMES: dict[str, str] = {
    "reconkin.symbolic.engines": "imports the symbolic engine named by the user (sympy, symengine)",
    "reconkin.interop._common": "require() imports an optional peer (pinocchio, ...)",
}

#: The layers, lowest first, and the modules in each (a name covers its submodules; the
#: longest name that matches decides). A module imports only from its own layer or
#: below.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("data", ("model", "joint_types", "values", "options", "errors", "version",
              "support",               # helpers that know no machine
              "symbolic.opcount", "symbolic.markdown_html",
              "machining.cl", "machining.gcode")),   # CL data, G-code: no machine
    ("equations", ("kinematics", "algebra", "frames", "tasks", "native.cemit",
                   "axis_lines")),
    ("kernels: the equations of a machine, compiled, and its compiled state", (
        "transforms", "jacobian", "poses", "symbolic.simplify", "symbolic.pointwise",
        "convention", "symbolic.engines", "codegen", "kernels", "native", "kernel_types",
        "reference", "compiled_state")),
    ("algorithms", ("ik", "singularity", "path", "path_plan", "path_nodes", "path_events",
                    "toolpoint")),
    ("pictures and exports: read a machine, make no machine", (
        "pictures", "singularity.plots", "interop._common", "interop.urdf_write",
        "interop.rtb", "interop.pinocchio")),
    ("the machine: the data with the algorithms as methods", ("machine", "api")),
    ("studies: machines made from structures", (
        "gkm", "catalogue.analysis", "catalogue.structures", "select.evaluation",
        "select.criteria", "select.ranking",
        "machining.machine_tool")),             # a machine tool as a DH machine
    ("I/O", ("io", "interop", "gkm.geometry_file",
             "catalogue", "select",           # stores, and sweeps run in child processes
             "machining",
             "symbolic", "symbolic.complexity", "symbolic.complexity_pass",
             "symbolic.complexity_report", "symbolic.passes",
             "")),                            # the package's names
    ("command line", ("cli", "__main__")),
]


# --- the modules -------------------------------------------------------------------


@dataclass
class Module:
    name: str
    path: Path
    is_package: bool
    text: str
    tree: ast.Module = field(repr=False)

    nodes: list[ast.AST] = field(init=False, repr=False)
    function_of: dict[int, ast.FunctionDef] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.nodes = list(ast.walk(self.tree))
        self.function_of = {}                # id(node) -> the function it is in
        for fn in self.nodes:                # outer functions first (breadth first)
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    self.function_of[id(node)] = fn

    @property
    def package(self) -> str:
        """The value of ``__package__`` in the module."""
        return self.name if self.is_package else self.name.rpartition(".")[0]


@lru_cache(maxsize=None)
def modules() -> dict[str, Module]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        text = path.read_text()
        out[".".join(parts)] = Module(".".join(parts), path, is_package, text,
                                      ast.parse(text, str(path)))
    return out


def package_of(module: str) -> str:
    """The package a module belongs to: itself for a package, else its parent."""
    m = modules().get(module)
    return module if m is not None and m.is_package else module.rpartition(".")[0]


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


# --- reading the graph -------------------------------------------------------------


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int
    how: str

    def __str__(self) -> str:
        return f"{self.source} -> {self.target} ({self.how}, line {self.line})"


@dataclass
class Reading:
    """What the source of the package says: its imports, and the uses of private names
    of other modules (``(module, line, owner, name)``)."""

    edges: list[Edge] = field(default_factory=list)
    private: list[tuple[str, int, str, str]] = field(default_factory=list)
    unread: list[tuple[str, int]] = field(default_factory=list)
    tables: set[str] = field(default_factory=set)


def _relative(module: Module, level: int, name: str | None) -> str:
    base = module.package.split(".")
    if level > 1:
        base = base[:len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _ours(name: str) -> str | None:
    """The module of the package that ``name`` (a dotted name, perhaps of an attribute)
    lives in, or None for a name from outside."""
    while name and name not in modules():
        name = name.rpartition(".")[0]
    return name or None


def _is_import_call(node: ast.Call) -> bool:
    f = node.func
    return ((isinstance(f, ast.Attribute) and f.attr == "import_module")
            or (isinstance(f, ast.Name) and f.id in {"import_module", "__import__"}))


def _is_discovery(node: ast.Call) -> bool:
    f = node.func
    return isinstance(f, ast.Attribute) and f.attr in {"iter_modules", "walk_packages"} \
        and isinstance(f.value, ast.Name) and f.value.id == "pkgutil"


class _Scope:
    """The names a module binds to modules, and the constants it is read with."""

    def __init__(self, module: Module, env: dict[str, str] | None = None):
        self.module = module
        self.names: dict[str, str] = {}
        self.env = env or {}

    def text(self, node: ast.AST) -> tuple[str, bool]:
        """The string ``node`` evaluates to: (text, complete). An incomplete text is
        the part before the first piece that cannot be read."""
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return node.value, True
        if isinstance(node, ast.Name):
            if node.id in self.env:
                return self.env[node.id], True
            if node.id == "__package__":
                return self.module.package, True
            if node.id == "__name__":
                return self.module.name, True
        if (isinstance(node, ast.Attribute) and node.attr == "__name__"
                and isinstance(node.value, ast.Name) and node.value.id in self.names):
            return self.names[node.value.id], True
        if isinstance(node, ast.FormattedValue):
            return self.text(node.value)
        if isinstance(node, ast.JoinedStr) or (isinstance(node, ast.BinOp)
                                               and isinstance(node.op, ast.Add)):
            parts = node.values if isinstance(node, ast.JoinedStr) else [node.left,
                                                                          node.right]
            out = ""
            for part in parts:
                piece, complete = self.text(part)
                out += piece
                if not complete:
                    return out, False
            return out, True
        return "", False


@dataclass(frozen=True)
class Helper:
    """A function of ``module`` that imports the name ``expr`` made of ``param``."""

    module: str
    param: str
    index: int
    expr: ast.AST


def _params(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    return [a.arg for a in fn.args.posonlyargs + fn.args.args]


@lru_cache(maxsize=None)
def _helpers() -> dict[tuple[str, str], Helper]:
    """``(module, function) -> Helper`` for every ``_module``-style helper of the
    package (:func:`_helpers_of`)."""
    return _helpers_of(modules())


def _helpers_of(among: "dict[str, Module]") -> dict[tuple[str, str], Helper]:
    """``(module, function) -> Helper`` for every ``_module``-style helper of the
    modules ``among``: a function whose ``import_module`` name is a parameter after a
    prefix of the package."""
    out = {}
    for name, module in among.items():
        for call in module.nodes:
            fn = module.function_of.get(id(call))
            if not (fn and isinstance(call, ast.Call) and _is_import_call(call)
                    and call.args):
                continue
            used = {n.id for n in ast.walk(call.args[0]) if isinstance(n, ast.Name)}
            prefix, _ = _Scope(module).text(call.args[0])
            for i, p in enumerate(_params(fn)):
                if p in used and prefix.startswith(PACKAGE):
                    out[(name, fn.name)] = Helper(name, p, i, call.args[0])
    return out


def _docstrings(module: Module) -> set[int]:
    out = set()
    for node in module.nodes:
        body = getattr(node, "body", None)
        if isinstance(body, list):
            for stmt in body:
                if (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)
                        and isinstance(stmt.value.value, str)):
                    out.add(id(stmt.value))
    return out


def _bind(scope: _Scope, module: Module, helpers: dict) -> None:
    """The names bound to modules: by imports first, then by assignments of a module
    imported by a call (``frames = _module("frames")``)."""
    for node in module.nodes:
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    scope.names[a.asname] = a.name
                else:
                    scope.names[a.name.partition(".")[0]] = a.name.partition(".")[0]
        elif isinstance(node, ast.ImportFrom):
            base = _relative(module, node.level, node.module) if node.level else node.module
            for a in node.names:
                if f"{base}.{a.name}" in modules():
                    scope.names[a.asname or a.name] = f"{base}.{a.name}"
    for node in module.nodes:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name)
                and isinstance(node.value, ast.Call)):
            target = _call_target(scope, module, node.value, helpers)
            if target and target[1]:
                scope.names[node.targets[0].id] = target[0]


def _call_target(scope: _Scope, module: Module, call: ast.Call,
                 helpers: dict) -> tuple[str, bool, str] | None:
    """``(name, complete, how)`` of the module a call imports, or None."""
    if _is_import_call(call) and call.args:
        text, complete = scope.text(call.args[0])
        return text, complete, "importlib"
    f = call.func
    key = None
    if isinstance(f, ast.Name) and (module.name, f.id) in helpers:
        key = (module.name, f.id)
    if key is None:
        return None
    helper = helpers[key]
    arg = call.args[helper.index] if len(call.args) > helper.index else None
    if arg is None:
        return None
    value, complete = scope.text(arg)
    if not complete:
        return "", False, f"{f.id}()"
    owner = module if helper.module == module.name else modules()[helper.module]
    inner = _Scope(owner, {helper.param: value})
    text, complete = inner.text(helper.expr)
    return text, complete, f"{f.id}()"


def _submodules(package: str, deep: bool) -> list[str]:
    depth = package.count(".") + 1
    return [m for m in modules() if m.startswith(package + ".")
            and (deep or m.count(".") == depth)]


def _read_module(module: Module, helpers: dict, out: Reading) -> None:
    scope = _Scope(module)
    _bind(scope, module, helpers)
    docs = _docstrings(module)
    helper_defs = {fn for (m, fn) in helpers if m == module.name}
    unread = []

    def edge(target: str | None, line: int, how: str) -> None:
        target = _ours(target) if target else None
        if target and target != module.name:
            out.edges.append(Edge(module.name, target, line, how))

    def private(dotted: str, line: int) -> None:
        """``dotted`` (a module, or a name in one) is used here: a finding if a part of
        it is private and it lives in another package."""
        owner = _ours(dotted)
        if (owner and package_of(owner) != module.package
                and any(is_private(p) for p in dotted.split("."))):
            base, _, name = dotted.rpartition(".")
            out.private.append((module.name, line, base, name))

    for node in module.nodes:
        if isinstance(node, ast.Import):
            for a in node.names:
                edge(a.name, node.lineno, "import")
                private(a.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            base = _relative(module, node.level, node.module) if node.level else node.module
            for a in node.names:
                sub = f"{base}.{a.name}"
                edge(sub if sub in modules() else base, node.lineno, "import")
                private(sub, node.lineno)
        elif isinstance(node, ast.Call):
            if _is_discovery(node) and node.args:
                arg = node.args[0]
                if (isinstance(arg, ast.Attribute) and arg.attr == "__path__"
                        and isinstance(arg.value, ast.Name) and arg.value.id in scope.names):
                    for sub in _submodules(scope.names[arg.value.id],
                                           node.func.attr == "walk_packages"):
                        edge(sub, node.lineno, "pkgutil")
                else:
                    unread.append(node.lineno)
                continue
            target = _call_target(scope, module, node, helpers)
            if target is None:
                continue
            text, complete, how = target
            if complete:
                edge(text, node.lineno, how)
            elif text.startswith(PACKAGE) and _ours(text.rstrip(".")):
                fn = module.function_of.get(id(node))
                if not (fn and fn.name in helper_defs):
                    for sub in _submodules(_ours(text.rstrip(".")), False):
                        edge(sub, node.lineno, how + " of a name read at run time")
            else:
                unread.append(node.lineno)
        elif (isinstance(node, ast.Attribute) and is_private(node.attr)
              and isinstance(node.value, ast.Name) and node.value.id in scope.names):
            private(f"{scope.names[node.value.id]}.{node.attr}", node.lineno)
        elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
              and id(node) not in docs):
            for name in (node.value, f"{PACKAGE}.{node.value}"):
                if name in modules() and "." in node.value:
                    out.tables.add(module.name)
                    edge(name, node.lineno, "module named in a table")
            if "import" in node.value:
                try:
                    code = ast.parse(node.value)
                except SyntaxError:
                    continue
                for stmt in ast.walk(code):
                    if isinstance(stmt, ast.ImportFrom) and not stmt.level:
                        edge(stmt.module, node.lineno, "code run by a child process")
                    elif isinstance(stmt, ast.Import):
                        for a in stmt.names:
                            edge(a.name, node.lineno, "code run by a child process")
    out.unread.extend((module.name, line) for line in unread)


@lru_cache(maxsize=None)
def reading() -> Reading:
    helpers = _helpers()
    out = Reading()
    for module in modules().values():
        _read_module(module, helpers, out)
    out.unread = _unexplained(out)
    return out


def _unexplained(out: Reading) -> list[tuple[str, int]]:
    """The names read at run time that no table explains: a module's table, or the
    table of a module it imports (whose edges then lead on from there)."""
    near = {m: {m} for m in modules()}
    for e in out.edges:
        near.setdefault(e.source, {e.source}).add(e.target)
    return [(m, line) for m, line in out.unread
            if m not in OUTSIDE_NAMES and not near.get(m, {m}) & out.tables]


def graph(edges=None) -> dict[str, dict[str, Edge]]:
    """``source -> {target: first edge}``."""
    g: dict[str, dict[str, Edge]] = {m: {} for m in modules()}
    for e in reading().edges if edges is None else edges:
        g[e.source].setdefault(e.target, e)
    return g


def components(g: dict[str, dict]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g[v]:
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

    for v in sorted(g):
        if v not in index:
            visit(v)
    return sorted(out)


def path(g: dict[str, dict], start: str, goal: str, within: set[str]) -> list[str] | None:
    """A shortest path start .. goal through ``within`` (breadth first), or None."""
    before = {start: None}
    todo = [start]
    for v in todo:
        if v == goal:
            out = []
            while v is not None:
                out.append(v)
                v = before[v]
            return out[::-1]
        for w in sorted(g[v]):
            if w in within and w not in before:
                before[w] = v
                todo.append(w)
    return None


def cycles(g: dict[str, dict]) -> list[list[str]]:
    """Cycles, as paths ``[a, b, ..., a]``, that together use every edge of every
    cycle: per edge a -> b inside a component, the shortest way from b back to a."""
    out = []
    for comp in components(g):
        within, used = set(comp), set()
        for a in comp:
            for b in sorted(g[a]):
                if b in within and (a, b) not in used:
                    cycle = [a] + path(g, b, a, within)
                    used.update(zip(cycle, cycle[1:]))
                    out.append(cycle)
    return out


def _describe(g: dict[str, dict], cycle: list[str]) -> str:
    return " -> ".join(cycle) + "\n      " + "\n      ".join(
        str(g[a][b]) for a, b in zip(cycle, cycle[1:]))


# --- the equations, by the shape of their syntax -----------------------------------


def polynomial(node: ast.AST) -> dict[tuple, float] | None:
    """``node`` as a sum of signed products: ``{sorted factors: coefficient}``, the
    factors being the syntax (``ast.dump``) of whatever is not ``+ - *`` or a number;
    None for a node that is a bare string or a container."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        return {(): float(node.value)} if node.value else {}
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = polynomial(node.operand)
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        return None if inner is None else {k: sign * c for k, c in inner.items()}
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)):
        left, right = polynomial(node.left), polynomial(node.right)
        if left is None or right is None:
            return None
        out: dict[tuple, float] = {}
        if isinstance(node.op, ast.Mult):
            for (a, x), (b, y) in itertools.product(left.items(), right.items()):
                key = tuple(sorted(a + b))
                out[key] = out.get(key, 0.0) + x * y
        else:
            sign = -1.0 if isinstance(node.op, ast.Sub) else 1.0
            out = dict(left)
            for k, c in right.items():
                out[k] = out.get(k, 0.0) + sign * c
        return {k: c for k, c in out.items() if c}
    if isinstance(node, (ast.Tuple, ast.List, ast.Set, ast.Dict, ast.JoinedStr)) or (
            isinstance(node, ast.Constant) and not isinstance(node.value, (int, float))):
        return None
    return {(ast.dump(node),): 1.0}


#: An equation's shape: entries of a tuple or matrix as signed products of pattern
#: variables (``"-Kc*S"``); ``"*"`` matches anything.
SHAPES = {
    "link transform, eq. 1": ["C", "-Kc*S", "Ks*S", "a*C", "S", "Kc*C", "-Ks*C", "a*S",
                              "*", "Ks", "Kc", "d"],
    "cross product of the vector method, eq. 14-17": [
        "u1*v2 - u2*v1", "u2*v0 - u0*v2", "u0*v1 - u1*v0"],
}


def _pattern(entry: str) -> list[tuple[float, tuple[str, ...]]] | None:
    if entry == "*":
        return None
    terms = []
    for term in entry.replace("- ", "+ -").split("+"):
        term = term.strip()
        sign = -1.0 if term.startswith("-") else 1.0
        terms.append((sign, tuple(term.lstrip("-").split("*"))))
    return terms


def _unify(pattern, poly, binding: dict[str, str]):
    """The extensions of ``binding`` (pattern variable -> factor, one to one) under
    which the pattern entry equals the polynomial."""
    if pattern is None:
        yield binding
        return
    if poly is None or len(pattern) != len(poly):
        return
    for order in itertools.permutations(poly.items()):
        trial = [binding]
        for (sign, names), (factors, coef) in zip(pattern, order):
            if sign != coef or len(names) != len(factors):
                trial = []
                break
            trial = [b for t in trial for perm in set(itertools.permutations(factors))
                     if (b := _bind_names(t, names, perm)) is not None]
        yield from trial


def _bind_names(binding: dict, names: tuple, factors: tuple) -> dict | None:
    out = dict(binding)
    for name, factor in zip(names, factors):
        if out.get(name, factor) != factor:
            return None
        out[name] = factor
    return out if len(set(out.values())) == len(out) else None


def has_shape(entries: list[ast.AST], shape: list[str]) -> bool:
    """Whether the entries (a tuple's, or a matrix's rows joined) have ``shape``."""
    if len(entries) < len(shape):
        return False
    polys = [polynomial(e) for e in entries[:len(shape)]]
    todo = [{}]
    for entry, poly in zip(shape, polys):
        todo = [b for t in todo for b in _unify(_pattern(entry), poly, t)]
        if not todo:
            return False
    return True


def _sequences(tree: ast.AST):
    """Every tuple or list literal, and every matrix literal (rows joined)."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Tuple, ast.List)):
            yield node.elts
            if node.elts and all(isinstance(r, (ast.Tuple, ast.List)) for r in node.elts):
                yield [e for r in node.elts for e in r.elts]


def homes(tree_by_module: dict[str, ast.AST], shape: list[str]) -> list[str]:
    """The modules where an expression of ``shape`` is written."""
    return sorted(m for m, tree in tree_by_module.items()
                  if any(len(seq) in {len(shape), 16} and has_shape(list(seq), shape)
                         for seq in _sequences(tree)))


# --- the checks --------------------------------------------------------------------


def layer_of(module: str) -> int:
    best, out = -1, None
    for k, (_, names) in enumerate(LAYERS):
        for name in (".".join(filter(None, [PACKAGE, n])) for n in names):
            if (module == name or module.startswith(name + ".")) and len(name) > best:
                best, out = len(name), k
    return out


@lru_cache(maxsize=None)
def findings() -> dict[str, list[str]]:
    """Every finding, ``key -> evidence`` (keys as in :data:`KNOWN_FINDINGS`), but the
    cycles (see :func:`test_no_import_cycles`)."""
    out: dict[str, list[str]] = {}
    for source, line, owner, name in reading().private:
        out.setdefault(f"private: {source} -> {owner}.{name}", []).append(f"line {line}")
    for name, m in modules().items():
        lines = m.text.count("\n")
        if lines > MAX_LINES:
            out[f"size: {name}"] = [f"{lines} lines"]
    for e in reading().edges:
        if layer_of(e.target) > layer_of(e.source):
            out.setdefault(f"layer: {e.source} -> {e.target}", []).append(
                f"{LAYERS[layer_of(e.source)][0]} imports {LAYERS[layer_of(e.target)][0]}"
                f" ({e.how}, line {e.line})")
    trees = {n: m.tree for n, m in modules().items()}
    for what, shape in SHAPES.items():
        for home in homes(trees, shape):
            if home != "reconkin.kinematics":
                out[f"home: {what}: {home}"] = ["written outside reconkin.kinematics"]
    return {k: list(dict.fromkeys(v)) for k, v in out.items()}


def _known(kind: str) -> dict[str, str]:
    return {k: v for k, v in KNOWN_FINDINGS.items() if k.startswith(kind + ": ")}


def _known_edges() -> set[tuple[str, str]]:
    return {tuple(k.partition(": ")[2].split(" -> ")) for k in _known("cycle")}


def test_no_import_cycles():
    known = _known_edges()
    g = graph([e for e in reading().edges if (e.source, e.target) not in known])
    found = [_describe(g, c) for c in cycles(g)]
    assert not found, "import cycles:\n" + "\n".join(found)


def test_each_known_cycle_edge_is_still_on_a_cycle():
    """An allowed edge whose cycle is gone is deleted from KNOWN_FINDINGS."""
    g = graph()
    gone = [f"{a} -> {b}" for a, b in sorted(_known_edges())
            if b not in g[a] or path(g, b, a, set(g)) is None]
    assert not gone, f"no longer on a cycle, delete from KNOWN_FINDINGS: {gone}"


@pytest.mark.parametrize("kind", ["private", "size", "layer", "home"])
def test_no_findings(kind):
    found = {k: v for k, v in findings().items() if k.startswith(kind + ": ")}
    new = {k: v for k, v in found.items() if k not in KNOWN_FINDINGS}
    gone = sorted(set(_known(kind)) - set(found))
    assert not new, "\n".join(f"{k}: {', '.join(v)}" for k, v in sorted(new.items()))
    assert not gone, f"fixed, delete from KNOWN_FINDINGS: {gone}"


def test_every_module_has_a_layer():
    assert [m for m in modules() if layer_of(m) is None] == []


def test_every_dynamic_import_is_read():
    """An ``import_module`` of a name the test cannot read, in a module without a table
    of the names it imports, would hide an edge."""
    assert reading().unread == []


def test_the_known_findings_have_reasons():
    assert all(v.strip() for v in KNOWN_FINDINGS.values())
    assert all(k.partition(": ")[0] in {"cycle", "private", "size", "layer", "home"}
               for k in KNOWN_FINDINGS)


# --- the checks check --------------------------------------------------------------


def _read_source(code: str, name: str = "reconkin.fake.mod") -> Reading:
    """What :func:`_read_module` reads in ``code`` as if it were module ``name``."""
    module = Module(name, Path("mod.py"), False, code, ast.parse(code))
    out = Reading(tables=set(reading().tables))
    _read_module(module, _helpers(), out)
    out.unread = _unexplained(out)
    return out


@pytest.mark.parametrize("name, code, target", [
    ("reconkin.fake.mod", "def f():\n    from ..cli import main", "reconkin.cli"),
    ("reconkin.a.b.mod", "from ... import api", "reconkin.api"),
    ("reconkin.a.b.mod", "from ...api import _frames", "reconkin.api"),
    ("reconkin.catalogue.fake", "import importlib\n"
     "importlib.import_module(f'{__package__}.worker')", "reconkin.catalogue.worker"),
    ("reconkin.fake", "from importlib import import_module\n"
     "import_module('reconkin.kernels')", "reconkin.kernels"),
    ("reconkin.cli.fake", "import importlib\nfrom . import commands\n"
     "importlib.import_module(f'{commands.__name__}.fk')", "reconkin.cli.commands.fk"),
    ("reconkin.fake", "JOBS = {'x': ('select.worker', 'run')}", "reconkin.select.worker"),
    ("reconkin.fake", "CHILD = 'from reconkin.ik.solver import ikine'", "reconkin.ik.solver"),
    ("reconkin.cli.b.mod", "import pkgutil\nfrom .. import commands\n"
     "names = pkgutil.iter_modules(commands.__path__)", "reconkin.cli.commands.fk"),
])
def test_the_reader_sees_the_import(name, code, target):
    assert target in {e.target for e in _read_source(code, name).edges}


def test_a_docstring_naming_a_module_is_no_import():
    assert _read_source('"""reconkin.select.worker"""').edges == []
    assert [e.target for e in _read_source('"""The job."""\nJOB = "reconkin.select.worker"'
                                           ).edges] == ["reconkin.select.worker"]


def test_a_new_cycle_is_found():
    known = _known_edges()
    edges = [e for e in reading().edges if (e.source, e.target) not in known]
    edges.append(Edge("reconkin.model", "reconkin.cli", 1, "import"))
    assert any(c[0] == "reconkin.cli" and "reconkin.model" in c for c in cycles(graph(edges)))


def test_the_reader_resolves_a_module_helper():
    code = ("import importlib\n"
            "def _module(name):\n"
            "    return importlib.import_module(f'{__package__}.{name}')\n"
            "def f():\n"
            "    return _module('singularity.measures').manipulability\n")
    module = Module("reconkin.fake", Path("fake.py"), False, code, ast.parse(code))
    helpers = _helpers_of({"reconkin.fake": module})
    assert ("reconkin.fake", "_module") in helpers
    out = Reading(tables=set())
    _read_module(module, helpers, out)
    assert "reconkin.singularity.measures" in {e.target for e in out.edges
                                               if "_module" in e.how}


def test_the_reader_sees_private_names_of_another_package():
    code = "from ..api import _frames\nfrom .. import api\napi._tool_pose_jacobian(1)"
    assert {(o, n) for _, _, o, n in _read_source(code).private} == {
        ("reconkin.api", "_frames"), ("reconkin.api", "_tool_pose_jacobian")}
    assert _read_source("from .sibling import _x", "reconkin.sibling2").private == []
    assert [(o, n) for _, _, o, n in _read_source(
        "import reconkin.interop._common\nfrom ..interop._common import row_matrix"
    ).private] == [("reconkin.interop", "_common"), ("reconkin.interop._common",
                                                     "row_matrix")]


def test_the_reader_wants_a_table_for_a_name_it_cannot_read():
    assert _read_source("import importlib\nimportlib.import_module(x)").unread == [
        ("reconkin.fake.mod", 2)]


def test_the_cycle_finder_reports_paths():
    g = {"a": {"b": 0}, "b": {"c": 0}, "c": {"a": 0}, "d": {"a": 0}}
    assert cycles(g) == [["a", "b", "c", "a"]]


@pytest.mark.parametrize("code, found", [
    ("A = (cos(t), -cos(al)*sin(t), sin(al)*sin(t), a*cos(t), sin(t), cos(t)*cos(al), "
     "-cos(t)*sin(al), a*sin(t), 0, sin(al), cos(al), d)", True),
    ("M = np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],"
     "[0.0, sa, ca, d], [0, 0, 0, 1]])", True),
    ("M = [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, ct * sa, a * st],"
     "[0.0, sa, ca, d]]", False),                                 # a sign off
    ("M = [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],"
     "[0.0, ca, ca, d]]", False),                                 # Ks = Kc
])
def test_the_shape_of_eq_1_is_found_whatever_the_names(code, found):
    assert homes({"m": ast.parse(code)}, SHAPES["link transform, eq. 1"]) == (
        ["m"] if found else [])


def test_the_equations_are_found_in_kinematics():
    trees = {"k": modules()["reconkin.kinematics"].tree}
    assert all(homes(trees, shape) == ["k"] for shape in SHAPES.values())


def test_the_numeric_path_does_not_import_sympy():
    code = ("import sys, reconkin; m = reconkin.load('pa10-6c'); "
            "m.jacobian([0.1] * 6); m.fkine([0.1] * 6); "
            "m.jacobian([0.1] * 6, method='newton-euler', frame='base'); "
            "print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


