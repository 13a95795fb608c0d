"""Expressions evaluated at many points: numbers of SymPy or SymEngine trees, forms
after common subexpression elimination, and the package's one random-point equality
check (:func:`check_equal`), with which the simplified Jacobians
(:mod:`reconkin.symbolic.simplify`) and the singular conditions' factors are checked. A
machine's random joint values come from its one pose sampler,
:func:`reconkin.poses.sample_poses` (:func:`machine_sampler`).

Examples
--------
>>> import numpy as np, sympy as sp
>>> x = sp.Symbol("x")
>>> evaluate([x * x + 1], {x: np.array([1.0, 2.0])})[0].tolist()
[2.0, 5.0]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from ..errors import InternalError
from ..model import MachineModel as Machine
from ..poses import sample_poses
from ..transforms import joint_symbols

__all__ = ["SimplificationError", "Sampler", "CSEForm", "evaluate", "check_equal",
           "count_ops", "machine_sampler"]

#: Random values of every free symbol: ``sampler(n, rng) -> {symbol: ndarray (n,)}``.
Sampler = Callable[[int, np.random.Generator], dict]


class SimplificationError(InternalError):
    """A simplified expression differs from its input at a random point (a bug)."""


def evaluate(exprs: Sequence[Any], values: Mapping[Any, np.ndarray],
             memo: dict | None = None) -> list[np.ndarray]:
    """Evaluate expression trees at many points at once, sharing common subtrees.

    Parameters
    ----------
    exprs : sequence of SymPy or SymEngine expressions
        Built from symbols, numbers, ``+``, ``*``, powers, ``sin``, ``cos`` (evaluated
        here); any other subexpression is evaluated by ``sympy.lambdify``.
    values : mapping symbol -> ndarray, shape (N,)
        A value per point for every free symbol.
    memo : dict, optional
        Cache of evaluated subtrees, to share between calls.

    Returns
    -------
    list of ndarray, each shape (N,)

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> evaluate([sp.cos(x) ** 2 + 1], {x: np.array([0.0, np.pi])})[0]
    array([2., 2.])
    """
    memo = {} if memo is None else memo
    n = len(next(iter(values.values()))) if values else 1

    def ev(e):
        hit = memo.get(e)
        if hit is not None:
            return hit
        if e in values:
            out = np.asarray(values[e], dtype=float)
        else:
            kind = type(e).__name__
            args = e.args
            if kind == "Add":
                out = ev(args[0])
                for a in args[1:]:
                    out = out + ev(a)
            elif kind == "Mul":
                out = ev(args[0])
                for a in args[1:]:
                    out = out * ev(a)
            elif kind == "Pow":
                out = ev(args[0]) ** float(args[1]) if not args[1].free_symbols \
                    else ev(args[0]) ** ev(args[1])
            elif kind == "sin":
                out = np.sin(ev(args[0]))
            elif kind == "cos":
                out = np.cos(ev(args[0]))
            elif not e.free_symbols:
                out = np.full(n, float(e))
            else:
                out = _lambdified(e, values)
        memo[e] = out
        return out

    return [np.broadcast_to(ev(e), (n,)) if hasattr(e, "args") else np.full(n, float(e))
            for e in exprs]


def _lambdified(e: Any, values: Mapping[Any, np.ndarray]) -> np.ndarray:
    """``e`` (a function :func:`evaluate` does not know, e.g. ``tan``) by
    ``sympy.lambdify`` at the points of ``values``."""
    expr = sp.sympify(e)
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    missing = [s for s in syms if s not in values]
    if missing:
        raise ValueError(f"cannot evaluate {e}: no values for {missing[0]}")
    f = sp.lambdify(syms, expr, "numpy")
    return np.asarray(f(*[np.asarray(values[s], dtype=float) for s in syms]), dtype=float)


def count_ops(exprs: Sequence[Any], form: str = "simplified") -> int:
    """The operations of a sequence of expressions (SymEngine converted), as
    :func:`reconkin.symbolic.opcount.count` defines them: their total."""
    from .opcount import count
    return count(exprs, form).total


@dataclass(frozen=True)
class CSEForm:
    """Expressions as a straight-line program: temporaries, then the entries.

    Attributes
    ----------
    temps : tuple of (symbol, expr)
        Each temporary may use the earlier ones.
    entries : tuple of expr
        The result, row-major, in the symbols and the temporaries.
    shape : tuple of int
    """

    temps: tuple
    entries: tuple
    shape: tuple[int, int]

    def operations(self):
        """Operations of the temporaries (each once) plus those of the entries
        (:func:`reconkin.symbolic.opcount.count`, form ``"after CSE"``)."""
        from .opcount import count
        return count(self.entries, "after CSE", self.temps)

    def count_ops(self) -> int:
        """The total of :meth:`operations`."""
        return self.operations().total

    def nonzero(self) -> int:
        """Number of entries that are not exactly zero."""
        return sum(1 for e in self.entries if e != 0)

    def evaluate(self, values: Mapping[Any, np.ndarray]) -> list[np.ndarray]:
        """Entries at many points (see :func:`evaluate`)."""
        vals = dict(values)
        memo: dict = {}
        for sym, expr in self.temps:
            vals[sym] = evaluate([expr], vals, memo)[0]
        return evaluate(self.entries, vals, memo)

    def matrix(self) -> sp.Matrix:
        """The entries with every temporary substituted back, a SymPy Matrix."""
        sub: dict = {}
        for sym, expr in self.temps:
            sub[sp.sympify(sym)] = sp.sympify(expr).xreplace(sub)
        return sp.Matrix(*self.shape, [sp.sympify(e).xreplace(sub) for e in self.entries])

    def subs(self, values: Mapping[Any, Any]) -> "CSEForm":
        """Substitute exact values for symbols (SymPy), keeping the program form."""
        values = {sp.sympify(k): sp.sympify(v) for k, v in values.items()}
        temps, sub = [], dict(values)
        for sym, expr in self.temps:
            new = sp.sympify(expr).xreplace(sub)
            if new.is_Atom or (new.is_Mul and len(new.args) == 2 and new.args[0] == -1
                               and new.args[1].is_Atom):
                sub[sp.sympify(sym)] = new
            else:
                temps.append((sp.sympify(sym), new))
        return CSEForm(tuple(temps), tuple(sp.sympify(e).xreplace(sub) for e in self.entries),
                       self.shape)


def check_equal(original: Sequence[Any], simplified: Sequence[Any] | CSEForm,
                sampler: Sampler, *, n_points: int = 16, rtol: float = 1e-9,
                seed: int = 20140218, rng: np.random.Generator | None = None,
                what: str = "expression",
                then: Callable[[list], Sequence] | None = None) -> float:
    """Compare two forms of the same expressions at random points; raise if they differ.

    The package's one random-point equality check: simplified Jacobians
    (:func:`simplify_unified`, :func:`simplify_machine_jacobian`) and the simplified
    factors of the singular conditions (:mod:`reconkin.singularity.checks`) use it.

    Parameters
    ----------
    original, simplified : sequence of expressions, or CSEForm for ``simplified``
    sampler : callable (n, rng) -> dict symbol -> ndarray (n,)
        Random values of every free symbol, drawn where the identities used hold.
    n_points : int, default 16
    rtol : float, default 1e-9
        Allowed ``|a − b| ≤ rtol · (1 + max|a|)``, per entry.
    seed : int
        Seed of the points (deterministic).
    rng : numpy.random.Generator, optional
        Draw the points from this generator instead of a new one seeded by ``seed``.
    what : str
        Named in the error.
    then : callable, optional
        Applied to the values of ``original`` (a list of arrays) before the
        comparison: ``original`` are then the factors of what ``simplified`` is, e.g.
        a Jacobian and a rotation whose product (eq. 21) is formed numerically.

    Returns
    -------
    float
        The largest difference seen.

    Raises
    ------
    SimplificationError
        The forms differ at some point (a value that is not finite in one form only,
        or NaN in either, is a difference).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> sample = lambda n, rng: {x: rng.uniform(-3, 3, n)}
    >>> check_equal([sp.sin(2 * x)], [2 * sp.sin(x) * sp.cos(x)], sample) < 1e-12
    True
    """
    values = sampler(n_points, np.random.default_rng(seed) if rng is None else rng)
    a = evaluate(original, values)
    a = np.array(a if then is None else then(a))
    b = np.array(simplified.evaluate(values) if isinstance(simplified, CSEForm)
                 else evaluate(simplified, values))
    with np.errstate(invalid="ignore", over="ignore"):
        diff = np.where(a == b, 0.0, np.abs(a - b))      # equal infinities agree
        scale = 1.0 + np.abs(np.where(np.isfinite(a), a, 0.0)).max(axis=1, keepdims=True)
        bad = ~(diff <= rtol * scale)                    # NaN is a difference
    if bad.any():
        k = int(np.argwhere(bad.any(axis=1))[0][0])
        raise SimplificationError(f"simplified {what} differs from the original at entry "
                                  f"{k} by {diff[k].max():.3g}: a bug in reconkin.symbolic.simplify")
    return float(diff.max()) if diff.size else 0.0


def machine_sampler(machine: Machine, reach: float | None = None) -> Sampler:
    """A :data:`Sampler` of the joint symbols ``q1..qn``: poses of
    :func:`reconkin.poses.sample_poses` (``reach``: see there)."""
    qs = joint_symbols(machine.n)

    def sample(n: int, rng: np.random.Generator) -> dict:
        Q = sample_poses(machine, n, rng=rng, reach=reach)
        return {q: Q[:, k] for k, q in enumerate(qs)}
    return sample
