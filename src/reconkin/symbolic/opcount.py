"""Operation counts: one definition, used wherever reconkin reports the size of equations.

The form published robot libraries quote (Maple's ``codegen[cost]``): additions,
multiplications and function calls counted apart, plus their sum, of straight-line
code. Each count also says which form of the equations it counts:

* ``"raw"``: as derived, expanded into one expression per entry;
* ``"simplified"``: after the exact simplification, still one expression per entry;
* ``"after CSE"``: the simplified entries with their common subexpressions as
  temporaries, each temporary counted once;
* ``"compiled"``: the straight-line C of :mod:`reconkin.native`, as compiled.

The rules, for a SymPy expression tree (each occurrence of a subtree counts):

* a sum of k terms: k − 1 additions (a subtraction is an addition; a term's sign
  costs nothing);
* a product of k factors: k − 1 multiplications, plus one for a numeric coefficient
  other than ±1; a division is a multiplication;
* an integer power x**k: |k| − 1 multiplications (one more, the division, for a
  negative k standing alone); a negation standing alone (not a term of a sum): one
  addition (0 − x);
* a function call (sin, cos, sqrt, a non-integer power, ...): one function;
* numbers and symbols: nothing.

Examples
--------
>>> import sympy as sp
>>> x, y = sp.symbols("x y")
>>> print(count([x * y + 2 * sp.sin(x) - y ** 3], "raw"))
2 additions, 4 multiplications, 1 function (7 operations, raw)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

__all__ = ["OperationCount", "count", "FORMS"]

#: The forms a count may be of.
FORMS = ("raw", "simplified", "after CSE", "compiled")


@dataclass(frozen=True)
class OperationCount:
    """Additions, multiplications and function calls of one form of some equations.

    Attributes
    ----------
    additions, multiplications, functions : int
    form : str
        One of :data:`FORMS` (what was counted).
    """

    additions: int
    multiplications: int
    functions: int
    form: str

    @property
    def total(self) -> int:
        """Additions + multiplications + functions."""
        return self.additions + self.multiplications + self.functions

    def as_dict(self) -> dict:
        """The count as plain numbers (and the form), for JSON."""
        return {"additions": self.additions, "multiplications": self.multiplications,
                "functions": self.functions, "total": self.total, "form": self.form}

    def __add__(self, other: "OperationCount") -> "OperationCount":
        return OperationCount(self.additions + other.additions,
                              self.multiplications + other.multiplications,
                              self.functions + other.functions, self.form)

    def __str__(self) -> str:
        def n(k: int, word: str) -> str:
            return f"{k} {word}" + ("" if k == 1 else "s")
        return (f"{n(self.additions, 'addition')}, {n(self.multiplications, 'multiplication')}"
                f", {n(self.functions, 'function')} ({n(self.total, 'operation')}, {self.form})")


def _walk(e, counts: list, in_sum: bool = False, in_product: bool = False) -> None:
    """Add the operations of SymPy expression ``e`` to ``counts`` [add, mul, fn]."""
    import sympy as sp
    if e.is_Atom:
        return
    if e.is_Add:
        counts[0] += len(e.args) - 1
        for a in e.args:
            _walk(a, counts, in_sum=True)
        return
    if e.is_Mul:
        coeff, factors = e.as_coeff_mul()
        if not factors:
            return
        counts[1] += len(factors) - 1
        if coeff not in (1, -1):
            counts[1] += 1
        elif coeff == -1 and not in_sum:
            counts[0] += 1                      # a negation standing alone: 0 − x
        for f in factors:
            _walk(f, counts, in_product=True)
        return
    if e.is_Pow:
        base, exp = e.args
        if exp.is_Integer:
            k = abs(int(exp))
            counts[1] += k - 1 + (1 if int(exp) < 0 and not in_product else 0)
        else:
            counts[2] += 1                      # sqrt and other roots: a function
        _walk(base, counts)
        if not exp.is_Integer:
            _walk(exp, counts)
        return
    if isinstance(e, sp.Function) or e.is_Function:
        counts[2] += 1
        for a in e.args:
            _walk(a, counts)
        return
    for a in e.args:                            # anything else: its parts
        _walk(a, counts)


def count(exprs: Iterable[Any], form: str, temps: Iterable[Any] = ()) -> OperationCount:
    """The operations of the expressions ``exprs`` (and of the right-hand sides of the
    common-subexpression temporaries ``temps``, pairs ``(symbol, expr)``, each counted
    once), of the form ``form`` (:data:`FORMS`).

    SymEngine expressions are converted to SymPy first.
    """
    import sympy as sp
    if form not in FORMS:
        raise ValueError(f"form must be one of {', '.join(FORMS)}, got {form!r}")
    counts = [0, 0, 0]
    for _, e in temps:
        _walk(sp.sympify(e), counts)
    for e in exprs:
        _walk(sp.sympify(e), counts)
    return OperationCount(counts[0], counts[1], counts[2], form)


def compiled(counts: dict) -> OperationCount:
    """The count of a compiled kernel from :func:`reconkin.native.cemit.operation_count`
    (its negations are additions, as above)."""
    return OperationCount(counts["additions"] + counts["negations"],
                          counts["multiplications"], counts["functions"], "compiled")
