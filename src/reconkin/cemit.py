"""An algebra of C expressions: run :mod:`reconkin.kinematics` to write straight-line C.

The generic equations of :mod:`reconkin.kinematics` use only ``+``, ``-``, ``*`` and
the zero and one of an :class:`~reconkin.algebra.Algebra`. Run over the scalars of
this module, every operation they perform becomes one C statement
(``const double t7 = t3 * t5;``), so compiled kernels come from the one written form
of each equation, without SymPy and in milliseconds.

Constants are folded as the operations are recorded: a product with 0 vanishes, with
1 or −1 it is the other factor (or its negation), a sum with 0 is the other term, and
an operation on two known numbers is done here, in the same IEEE double arithmetic
the C would do, so the folded code computes what the unfolded one would, bit for
bit, except that a zero may lose its sign. Numbers are written with ``repr(float)``
(exact); nothing but numbers and the names this module makes reaches the source.

Examples
--------
>>> from reconkin.kinematics import chain
>>> out = Lines()
>>> c, s = out.name("c0"), out.name("s0")
>>> frames = chain([(c, s, out.const(0.0), out.const(2.0), out.const(0.0),
...                  out.const(1.0))], out.algebra)
>>> [x.code for x in frames[-1]]            # a planar link of length 2, α = 0
['c0', 't0', '0.0', 't1', 's0', 'c0', '0.0', 't2', '0.0', '0.0', '1.0', '0.0']
>>> out.lines
['    const double t0 = -s0;', '    const double t1 = 2.0 * c0;', '    const double t2 = 2.0 * s0;']
"""

from __future__ import annotations

import math

from .algebra import Algebra

__all__ = ["Expr", "Lines", "operation_count"]


class Expr:
    """A scalar of the C-expression algebra: a C name or literal, and its value when
    it is a known number (else None)."""

    __slots__ = ("code", "value", "out")

    def __init__(self, code: str, out: "Lines", value: float | None = None) -> None:
        self.code, self.value, self.out = code, value, out

    def __add__(self, other: "Expr") -> "Expr":
        a, b = self.value, other.value
        if a is not None and b is not None:
            return self.out.const(a + b)
        if a == 0.0:
            return other
        if b == 0.0:
            return self
        return self.out.temp(f"{self.code} + {other.code}", "+")

    def __sub__(self, other: "Expr") -> "Expr":
        a, b = self.value, other.value
        if a is not None and b is not None:
            return self.out.const(a - b)
        if b == 0.0:
            return self
        if a == 0.0:
            return -other
        return self.out.temp(f"{self.code} - {other.code}", "+")

    def __mul__(self, other: "Expr") -> "Expr":
        a, b = self.value, other.value
        if a is not None and b is not None:
            return self.out.const(a * b)
        if a == 0.0 or b == 0.0:
            return self.out.zero
        if a == 1.0:
            return other
        if b == 1.0:
            return self
        if a == -1.0:
            return -other
        if b == -1.0:
            return -self
        return self.out.temp(f"{self.code} * {other.code}", "*")

    def __rmul__(self, other: float) -> "Expr":
        """``number · self``: a known number (a joint type's weight) times an
        expression."""
        return self.out.const(other) * self

    def __neg__(self) -> "Expr":
        if self.value is not None:
            return self.out.const(-self.value)
        return self.out.temp(f"-{self.code}", "-")


class Lines:
    """The C statements recorded so far, and the algebra that records them.

    Attributes
    ----------
    lines : list of str
        One ``const double tK = ...;`` per operation, in order.
    counts : dict
        Operations recorded: ``"+"`` (additions and subtractions), ``"*"``
        (multiplications), ``"-"`` (negations), ``"f"`` (function calls, added by
        :meth:`call`).
    """

    def __init__(self, prefix: str = "t") -> None:
        self.lines: list[str] = []
        self.prefix = prefix
        self.counts = {"+": 0, "*": 0, "-": 0, "f": 0}
        self.zero = Expr("0.0", self, 0.0)
        self.one = Expr("1.0", self, 1.0)
        self.algebra = Algebra("c-code", self.zero, self.one)

    def temp(self, code: str, op: str) -> Expr:
        """A new temporary holding ``code`` (one operation of kind ``op``)."""
        name = f"{self.prefix}{len(self.lines)}"
        self.lines.append(f"    const double {name} = {code};")
        self.counts[op] += 1
        return Expr(name, self)

    def call(self, function: str, argument: Expr) -> Expr:
        """``function(argument)`` (``sin`` or ``cos``), folded when the argument is a
        known number."""
        if argument.value is not None:
            return self.const(getattr(math, function)(argument.value))
        name = f"{self.prefix}{len(self.lines)}"
        self.lines.append(f"    const double {name} = {function}({argument.code});")
        self.counts["f"] += 1
        return Expr(name, self)

    def name(self, code: str) -> Expr:
        """An input: a C name (or expression) whose value is not known here."""
        return Expr(code, self)

    def const(self, value: float) -> Expr:
        """A known number, written exactly (``repr`` of the double)."""
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"a generated kernel cannot hold the number {value!r}")
        if value == 0.0:
            return self.zero
        if value == 1.0:
            return self.one
        text = repr(value)
        return Expr(f"({text})" if value < 0 else text, self, value)


def operation_count(lines: Lines) -> dict:
    """The operations of the recorded code: additions (with subtractions),
    multiplications, function calls, negations and their sum (``"total"``)."""
    c = lines.counts
    return {"additions": c["+"], "multiplications": c["*"], "functions": c["f"],
            "negations": c["-"], "total": c["+"] + c["*"] + c["f"] + c["-"]}
