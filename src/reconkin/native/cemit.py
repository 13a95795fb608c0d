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

The task errors of :mod:`reconkin.tasks` (run over this algebra for the compiled
inverse kinematics) need more: ``/``, comparisons, ``abs``, ``sqrt``, ``atan2``, and
the algebra's ``where``, which writes a C ``if`` (:meth:`Lines.where`).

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

from ..algebra import Algebra

__all__ = ["Expr", "Lines", "operation_count"]


class Expr:
    """A scalar of the C-expression algebra: a C name or literal, and its value when
    it is a known number (else None). Python numbers mixed in are constants."""

    __slots__ = ("code", "value", "out")

    def __init__(self, code: str, out: "Lines", value: float | None = None) -> None:
        self.code, self.value, self.out = code, value, out

    def _lift(self, other) -> "Expr":
        return other if isinstance(other, Expr) else self.out.const(other)

    def __add__(self, other) -> "Expr":
        other = self._lift(other)
        a, b = self.value, other.value
        if a is not None and b is not None:
            return self.out.const(a + b)
        if a == 0.0:
            return other
        if b == 0.0:
            return self
        return self.out.temp(f"{self.code} + {other.code}", "+")

    def __sub__(self, other) -> "Expr":
        other = self._lift(other)
        a, b = self.value, other.value
        if a is not None and b is not None:
            return self.out.const(a - b)
        if b == 0.0:
            return self
        if a == 0.0:
            return -other
        return self.out.temp(f"{self.code} - {other.code}", "+")

    def __mul__(self, other) -> "Expr":
        other = self._lift(other)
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

    def __truediv__(self, other) -> "Expr":
        other = self._lift(other)
        if other.value == 1.0:
            return self
        return self.out.temp(f"{self.code} / {other.code}", "/")

    def __radd__(self, other) -> "Expr":
        return self._lift(other) + self

    def __rsub__(self, other) -> "Expr":
        return self._lift(other) - self

    def __rmul__(self, other) -> "Expr":
        return self._lift(other) * self

    def __rtruediv__(self, other) -> "Expr":
        return self._lift(other) / self

    def __neg__(self) -> "Expr":
        if self.value is not None:
            return self.out.const(-self.value)
        return self.out.temp(f"-{self.code}", "-")

    def __abs__(self) -> "Expr":
        return self.out.call("fabs", self)

    def _test(self, op: str, other) -> "Expr":
        """A condition: 1.0 where it holds, else 0.0 (a C comparison)."""
        return self.out.temp(f"({self.code} {op} {self._lift(other).code})", "?")

    def __lt__(self, other) -> "Expr":
        return self._test("<", other)

    def __le__(self, other) -> "Expr":
        return self._test("<=", other)

    def __gt__(self, other) -> "Expr":
        return self._test(">", other)

    def __ge__(self, other) -> "Expr":
        return self._test(">=", other)

    def __or__(self, other) -> "Expr":
        return self._test("||", other)

    def __and__(self, other) -> "Expr":
        return self._test("&&", other)


class Lines:
    """The C statements recorded so far, and the algebra that records them.

    Attributes
    ----------
    lines : list of str
        One ``const double tK = ...;`` per operation, in order, and the ``if`` blocks
        of :meth:`where`.
    counts : dict
        Operations recorded: ``"+"`` (additions and subtractions), ``"*"``
        (multiplications), ``"-"`` (negations), ``"f"`` (function calls, added by
        :meth:`call`), ``"/"`` (divisions), ``"?"`` (comparisons and branches).
    """

    def __init__(self, prefix: str = "t") -> None:
        self.lines: list[str] = []
        self.prefix = prefix
        self.counts = {"+": 0, "*": 0, "-": 0, "f": 0, "/": 0, "?": 0}
        self._names = 0
        self.zero = Expr("0.0", self, 0.0)
        self.one = Expr("1.0", self, 1.0)
        self.algebra = Algebra("c-code", self.zero, self.one, sqrt=self._sqrt,
                               atan2=self._atan2, where=self.where)

    def _name(self) -> str:
        name = f"{self.prefix}{self._names}"
        self._names += 1
        return name

    def temp(self, code: str, op: str) -> Expr:
        """A new temporary holding ``code`` (one operation of kind ``op``)."""
        name = self._name()
        self.lines.append(f"    const double {name} = {code};")
        self.counts[op] += 1
        return Expr(name, self)

    def call(self, function: str, *arguments: Expr) -> Expr:
        """``function(arguments)`` (a function of C's math.h that :mod:`math` has
        too: ``sin``, ``cos``, ``sqrt``, ``atan2``, ``fabs``), folded when every
        argument is a known number."""
        arguments = tuple(self.lift(a) for a in arguments)
        if all(a.value is not None for a in arguments):
            return self.const(getattr(math, function)(*(a.value for a in arguments)))
        name = self._name()
        self.lines.append(f"    const double {name} = "
                          f"{function}({', '.join(a.code for a in arguments)});")
        self.counts["f"] += 1
        return Expr(name, self)

    def _sqrt(self, x: Expr) -> Expr:
        return self.call("sqrt", x)

    def _atan2(self, y: Expr, x: Expr) -> Expr:
        return self.call("atan2", y, x)

    def where(self, cond: Expr, then, otherwise) -> tuple:
        """The algebra's ``where``: a C ``if`` whose branches record the statements
        of ``then()`` and ``otherwise()`` (each a tuple of the same length); the
        branch of a known condition alone."""
        if cond.value is not None:
            return then() if cond.value else otherwise()
        start = len(self.lines)
        a = [self.lift(x) for x in then()]
        a_lines = self.lines[start:]
        del self.lines[start:]
        b = [self.lift(x) for x in otherwise()]
        b_lines = self.lines[start:]
        del self.lines[start:]
        names = [self._name() for _ in a]
        self.counts["?"] += 1
        self.lines += [f"    double {', '.join(names)};", f"    if ({cond.code}) {{",
                       *("    " + x for x in a_lines),
                       *(f"        {r} = {x.code};" for r, x in zip(names, a)),
                       "    } else {", *("    " + x for x in b_lines),
                       *(f"        {r} = {x.code};" for r, x in zip(names, b)), "    }"]
        return tuple(Expr(r, self) for r in names)

    def lift(self, x) -> Expr:
        """``x`` as an expression: a Python number becomes a constant."""
        return x if isinstance(x, Expr) else self.const(x)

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
    multiplications, function calls, negations and their sum (``"total"``; the
    kinematics have no divisions or branches)."""
    c = lines.counts
    return {"additions": c["+"], "multiplications": c["*"], "functions": c["f"],
            "negations": c["-"], "total": c["+"] + c["*"] + c["f"] + c["-"]}
