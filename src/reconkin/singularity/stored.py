"""Singular conditions stored as text (a catalogue row), read back without evaluating code.

A catalogue keeps each structure's singular conditions as the text SymPy prints
(``a2*cos(q2) + d4*sin(q3)``, ``sin(q5)``). This module reads such text with a small
parser of its own: numbers, the names of joint variables and geometry symbols
(``q1``, ``a2``, ``d4``, ``theta3``, ``Ks1``, ``Kc2``, ``R1``, ``T2``), ``pi``, the
operators ``+ - * / **``, parentheses and the functions ``sin``, ``cos`` and
``sqrt``. Anything else (another name, an attribute, a string, a call of another
function) is refused: text from a file never becomes code, and no SymPy is needed.
The expression is kept as a small tree of tuples and evaluated over NumPy arrays.

:func:`catalogue_conditions` turns a catalogue row into ``(label, tree)`` pairs
ready for a concrete machine of that structure: the values the catalogue's geometry
template fixed (``theta_i = 0``, ``a4 = a5 = d5 = 0`` for the wrist-centre template)
must be those of the machine, or the conditions do not apply to it and are skipped
with the reason.

Examples
--------
>>> import numpy as np
>>> tree = parse("a2*cos(q2) + 2*d4**2*sin(q3)")
>>> float(evaluate(tree, {"a2": 1.0, "d4": 0.5, "q2": 0.0, "q3": np.pi / 2}))
1.5
>>> parse("__import__(os)")
Traceback (most recent call last):
...
reconkin.errors.MachineError: condition text: unknown name '__import__' at column 1
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..errors import MachineError

__all__ = ["parse", "evaluate", "names", "catalogue_conditions", "MAX_TEXT", "MAX_DEPTH"]

#: Longest condition text read (characters).
MAX_TEXT = 200_000
#: Deepest nesting of parentheses, powers and unary signs.
MAX_DEPTH = 100

_NAME = re.compile(r"(q|a|d|theta|Ks|Kc|R|T)([1-9][0-9]?)")
_FUNCTIONS = {"sin": np.sin, "cos": np.cos, "sqrt": np.sqrt}
_TOKEN = re.compile(r"\s*(?:(\d+\.\d*(?:[eE][-+]?\d+)?|\d+(?:[eE][-+]?\d+)?|\.\d+)"
                    r"|([A-Za-z_][A-Za-z_0-9]*)|(\*\*|[-+*/()]))")


def _tokens(text: str) -> list[tuple[str, str, int]]:
    """``(kind, text, column)`` of each token: ``num``, ``name`` or ``op``."""
    out, pos = [], 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            col = pos + len(text[pos:]) - len(text[pos:].lstrip()) + 1
            raise MachineError(f"condition text: unexpected {text[col - 1]!r} at column "
                               f"{col}")
        kind = "num" if m.group(1) else "name" if m.group(2) else "op"
        out.append((kind, m.group(m.lastindex), m.start(m.lastindex) + 1))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, text: str) -> None:
        self.tokens = _tokens(text)
        self.i = 0

    def peek(self) -> tuple[str, str, int] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self) -> tuple[str, str, int]:
        token = self.peek()
        if token is None:
            raise MachineError("condition text: ends in the middle of an expression")
        self.i += 1
        return token

    def expect(self, op: str) -> None:
        kind, text, col = self.take()
        if kind != "op" or text != op:
            raise MachineError(f"condition text: expected {op!r} at column {col}, got "
                               f"{text!r}")

    def expr(self, depth: int) -> tuple:
        node = self.term(depth)
        while (t := self.peek()) is not None and t[0] == "op" and t[1] in "+-":
            self.take()
            node = ("add" if t[1] == "+" else "sub", node, self.term(depth))
        return node

    def term(self, depth: int) -> tuple:
        node = self.unary(depth)
        while (t := self.peek()) is not None and t[0] == "op" and t[1] in ("*", "/"):
            self.take()
            node = ("mul" if t[1] == "*" else "div", node, self.unary(depth))
        return node

    def unary(self, depth: int) -> tuple:
        if depth > MAX_DEPTH:
            raise MachineError(f"condition text: nested deeper than {MAX_DEPTH}")
        t = self.peek()
        if t is not None and t[0] == "op" and t[1] in "+-":
            self.take()
            inner = self.unary(depth + 1)
            return inner if t[1] == "+" else ("neg", inner)
        return self.power(depth)

    def power(self, depth: int) -> tuple:
        base = self.atom(depth)
        t = self.peek()
        if t is not None and t[0] == "op" and t[1] == "**":
            self.take()
            return ("pow", base, self.unary(depth + 1))
        return base

    def atom(self, depth: int) -> tuple:
        kind, text, col = self.take()
        if kind == "num":
            return ("num", float(text))
        if kind == "op" and text == "(":
            node = self.expr(depth + 1)
            self.expect(")")
            return node
        if kind == "name":
            if text in _FUNCTIONS:
                self.expect("(")
                node = self.expr(depth + 1)
                self.expect(")")
                return ("call", text, node)
            if text == "pi":
                return ("num", math.pi)
            if _NAME.fullmatch(text):
                return ("var", text)
            raise MachineError(f"condition text: unknown name {text[:40]!r} at column "
                               f"{col}")
        raise MachineError(f"condition text: unexpected {text!r} at column {col}")


def parse(text: str) -> tuple:
    """The expression tree of condition ``text`` (see the module docstring).

    Raises
    ------
    MachineError
        Text that is not such an expression, longer than :data:`MAX_TEXT` or nested
        deeper than :data:`MAX_DEPTH`: one line naming the column.
    """
    if not isinstance(text, str):
        raise MachineError(f"condition text must be a str, got {type(text).__name__}")
    if len(text) > MAX_TEXT:
        raise MachineError(f"condition text: {len(text)} characters; at most {MAX_TEXT}")
    p = _Parser(text)
    node = p.expr(0)
    if p.peek() is not None:
        kind, token, col = p.peek()
        raise MachineError(f"condition text: unexpected {token!r} at column {col}")
    return node


def names(tree: tuple) -> set[str]:
    """The variable names a tree uses."""
    kind = tree[0]
    if kind == "var":
        return {tree[1]}
    if kind == "num":
        return set()
    if kind == "call":
        return names(tree[2])
    return set().union(*(names(t) for t in tree[1:]))


_BINARY = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
           "pow": np.power}


def evaluate(tree: tuple, values: dict[str, Any]) -> Any:
    """The value of ``tree`` with ``values`` (name → number or NumPy array, broadcast
    together); MachineError for a name without a value."""
    kind = tree[0]
    if kind == "num":
        return tree[1]
    if kind == "var":
        try:
            return values[tree[1]]
        except KeyError:
            raise MachineError(f"condition: no value for {tree[1]}") from None
    if kind == "neg":
        return np.negative(evaluate(tree[1], values))
    if kind == "call":
        return _FUNCTIONS[tree[1]](evaluate(tree[2], values))
    return _BINARY[kind](evaluate(tree[1], values), evaluate(tree[2], values))


def _geometry_values(machine) -> dict[str, float]:
    """``theta_i`` (rad), ``d_i``, ``a_i`` of a concrete GKM machine's table, as the
    catalogue's symbols name them (the table values, not the joint variables)."""
    out = {}
    for i, row in enumerate(machine.dh, start=1):
        out[f"theta{i}"], out[f"d{i}"], out[f"a{i}"] = row.theta, row.d, row.a
    return out


def catalogue_conditions(row: dict, machine) -> tuple[list[tuple[str, tuple, dict]],
                                                      list[str]]:
    """The stored singular conditions of a catalogue ``row`` for ``machine`` (a concrete
    machine of the same structure): ``[(label, tree, values)]`` with the geometry
    values to evaluate each tree with (the joint variables ``q1..qn`` still to add;
    ``shift_qi``: an offset to add to ``qi``), and the reasons for what is skipped.

    The row's conditions hold for the catalogue's geometry template: a value it fixed
    (``substitutions``: e.g. ``theta2 = 0``, ``a4 = 0``) that the machine's table does
    not have means the conditions are not the machine's, and all are skipped, except
    the offset of a joint's own variable (θ of an R joint, d of a T joint), which only
    adds to it (the conditions are then evaluated at ``q_i + Δ_i``). The lengths the
    template left as symbols take the machine's values.
    """
    report = row.get("singularity") if isinstance(row, dict) else None
    if not isinstance(report, dict) or not isinstance(report.get("factors"), list):
        return [], ["the catalogue row holds no singular conditions"]
    values = _geometry_values(machine)
    fixed = report.get("substitutions") or {}
    shifts = {}
    for name, text in sorted(fixed.items()):
        if name not in values:
            continue                              # Ks, Kc: the structure's own twists
        want = float(evaluate(parse(str(text)), {}))
        have = values[name]
        if math.isclose(want, have, rel_tol=1e-9, abs_tol=1e-9):
            continue
        kind, joint = re.fullmatch(r"(theta|d|a)(\d+)", name).groups()
        rot = machine.dh[int(joint) - 1].rot
        if (kind == "theta" and rot) or (kind == "d" and not rot):
            # the offset of a joint's own variable only adds to it: q_i -> q_i + Δ
            shifts[f"q{joint}"] = have - want
            continue
        return [], [f"the catalogue's conditions assume {name} = {text}; this "
                    f"machine has {have:g}: they are not its conditions"]
    values = dict(values, **{f"shift_{k}": v for k, v in shifts.items()})
    skipped, out = [], []
    if not report["factors"]:
        return [], ["the catalogue row has no singular condition: the structure is "
                    + ("singular everywhere" if report.get("singular_everywhere")
                       else "never singular")]
    if not report.get("complete", True):
        skipped.append("the catalogue's singularity report is incomplete: only the "
                       "factors it found are evaluated")
    for factor in report["factors"]:
        text = factor.get("expr") if isinstance(factor, dict) else None
        label = (f"{factor.get('class', '?')}: {factor.get('condition', text)}"
                 if isinstance(factor, dict) else str(factor))
        if not isinstance(text, str):
            skipped.append(f"{label[:80]}: no expression stored")
            continue
        try:
            tree = parse(text)
        except MachineError as exc:
            skipped.append(f"{label[:80]}: {exc}")
            continue
        unknown = sorted(n for n in names(tree) if n not in values
                         and not re.fullmatch(r"q\d+", n))
        if unknown:
            skipped.append(f"{label[:80]}: symbols without a value ({', '.join(unknown)})")
            continue
        out.append((label, tree, values))
    return out, skipped
