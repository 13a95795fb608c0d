"""Exact automatic simplification of Jacobians, checked at random points.

Two simplifiers, no manual step:

- **The unified CNC-R GKM** (:func:`simplify_unified`): the identities that hold on
  every structure Tables 1 and 2 allow: with ``R_i + T_i = 1`` and ``R_i ∈ {0, 1}``,
  ``cos(R_i(q_i + θ_i) + T_i θ_i) = cos(θ_i + R_i q_i)`` (the binary form
  ``R cos(q+θ) + T cos θ`` collapses to this), ``R_i d_i + T_i(q_i + d_i) = d_i + T_i q_i``,
  ``K_c1 = K_c4 = K_c5 = 0`` (Table 2), ``R_i² = R_i``, ``K_s1² = K_s4² = K_s5² = 1``;
  then the nested expressions are kept nested and common subexpressions are
  eliminated (full expansion would blow up to some 400,000 operations for ``^0T_6``).
- **A concrete machine** (:func:`simplify_machine_jacobian`): every entry becomes a
  polynomial in ``cos q_i``, ``sin q_i`` (R joints) and ``q_i`` (T joints), reduced
  modulo ``sin² + cos² = 1``; sums of angles of parallel consecutive axes
  (twist 0 → ``q_i + q_j``, twist 180° → ``q_i − q_j``) replace their parts where that
  is smaller; the result is written in nested (Horner) form.

Every result is compared with the unsimplified input at random points
(:func:`~reconkin.symbolic.pointwise.check_equal`, the package's one random-point equality
check, with the evaluation of expressions at points: :mod:`reconkin.symbolic.pointwise`,
whose names are importable here too); a mismatch raises :class:`SimplificationError`
— it is a bug, never a result.

Examples
--------
>>> import reconkin
>>> m = reconkin.load("pa10-6c")
>>> J = simplify_machine_jacobian(m, m.symbolic_jacobian())
>>> J[5, 0], J[0, 5]
(1, 0)
"""

from __future__ import annotations

from collections import Counter
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from ..model import MachineModel as Machine
from .pointwise import (CSEForm, Sampler, SimplificationError, check_equal, count_ops,
                        evaluate, machine_sampler)
from ..transforms import joint_symbols

__all__ = [
    "SimplificationError", "CSEForm", "evaluate", "check_equal", "count_ops",
    "simplify_unified", "trig_simplify", "simplify_machine_jacobian",
    "parallel_axis_sums", "machine_sampler", "Sampler",
]

# --- the unified CNC-R GKM ---------------------------------------------------------

def _drop_vanishing(temps: list, entries: list, sampler: Sampler, eng,
                    n_points: int = 32, seed: int = 21) -> tuple[list, list]:
    """Entries that vanish at every one of ``n_points`` random points of the family
    made exactly 0, then the temporaries no entry needs dropped.

    A product of eq. 21 can be identically zero (the angular velocity of the first
    joint seen in another frame: ``R Rᵀ z``) without any factor being zero: only a
    trigonometric identity shows it. An entry that is at most ``1e-12 · (1 + max|J|)``
    at that many random points is zero as a polynomial in the sines and cosines with
    probability 1; the caller's check against the raw form then tests the result at
    other points.
    """
    values = sampler(n_points, np.random.default_rng(seed))
    got = np.array(CSEForm(tuple(temps), tuple(entries), (1, len(entries))).evaluate(values),
                   dtype=float).reshape(len(entries), -1)
    scale = 1.0 + np.abs(got).max(axis=0)
    zero = eng.number(0)
    entries = [zero if np.all(np.abs(v) <= 1e-12 * scale) else e
               for e, v in zip(entries, got)]
    needed: set = set()
    for e in entries:
        needed |= set(getattr(e, "free_symbols", ()))
    kept = []
    for sym, expr in reversed(temps):       # a temporary is needed by later ones only
        if sym in needed:
            kept.append((sym, expr))
            needed |= set(expr.free_symbols)
    return kept[::-1], entries


def simplify_unified(raw: Sequence[Any], rules: dict, eng, sampler: Sampler,
                     shape: tuple[int, int] = (6, 6), check: bool = True,
                     rtol: float = 1e-9, rotation: Sequence[Any] | None = None,
                     transpose: bool = False) -> CSEForm:
    """Simplify unified-GKM expressions exactly: identities, then CSE; checked.

    Parameters
    ----------
    raw : sequence of expressions
        As derived (row-major entries of a ``shape`` matrix).
    rules : dict
        Exact identities of the family, subexpression -> simpler equal
        (:func:`reconkin.gkm.gkm_identities`), applied by ``xreplace``.
    eng : reconkin.symbolic.engines.Engine
        The engine of the expressions.
    sampler : callable
        Random points of the family (allowed configurations only).
    shape : (rows, cols)
    check : bool, default True
        Compare with ``raw`` at random points (:func:`check_equal`).
    rtol : float, default 1e-9
    rotation : sequence of 9 expressions, optional
        ``⁰R₆`` as derived, row-major: the result is then ``diag(R, R) · raw``, the
        Jacobian in the other frame (eq. 21, :func:`reconkin.kinematics.rotate_columns`),
        with ``raw`` a ``(6, n)`` Jacobian. The rotation is simplified and shares its
        temporaries with the Jacobian's; the products are formed in the temporaries,
        never expanded; the check compares with the product of the raw forms.
    transpose : bool, default False
        With ``rotation``: ``diag(Rᵀ, Rᵀ)`` (base to end-effector coordinates).

    Returns
    -------
    CSEForm
    """
    if rotation is None:
        reduced = eng.replace(raw, rules)
        temps, entries = eng.cse(reduced)
        original = list(raw)
    else:
        from ..kinematics import rotate_columns
        rows, n = shape

        def rotated(entries: Sequence[Any], R: Sequence[Any]) -> list:
            cols = rotate_columns([tuple(entries[r * n + c] for r in range(rows))
                                   for c in range(n)], R, transpose)
            return [cols[c][r] for r in range(rows) for c in range(n)]
        original = list(raw) + list(rotation)
        temps, entries = eng.cse(eng.replace(original, rules))
        more, entries = eng.cse(rotated(entries[:-9], entries[-9:]), start=len(temps))
        temps += more
        temps, entries = _drop_vanishing(temps, entries, sampler, eng)
    form = CSEForm(tuple(temps), tuple(entries), tuple(shape))
    if check:                 # with a rotation: the raw product, formed numerically
        check_equal(original, form, sampler, rtol=rtol, what="unified GKM Jacobian",
                    then=None if rotation is None else lambda v: rotated(v[:-9], v[-9:]))
    return form


# --- concrete machines: trigonometric simplification --------------------------------

def parallel_axis_sums(machine: Machine, tol: float = 1e-12) -> list[tuple[int, int, int]]:
    """Consecutive rotational joints about parallel axes, ``(i, j, sign)`` 0-based.

    Joint ``j = i + 1`` turns about an axis parallel to joint ``i``'s when the twist
    of link ``i`` is 0 (``sign = +1``: angles add) or 180° (``sign = −1``: they
    subtract), so ``q_i + sign·q_j`` is one angle of the chain.

    Examples
    --------
    >>> import reconkin
    >>> parallel_axis_sums(reconkin.load("pa10-6c"))
    [(1, 2, 1)]
    """
    out = []
    for i in range(machine.n - 1):
        a, b = machine.dh[i], machine.dh[i + 1]
        if a.rot and b.rot and abs(a.sa) < tol:
            out.append((i, i + 1, 1 if a.ca > 0 else -1))
    return out


def _pythagoras(poly: dict, pairs: list[tuple[int, int]]) -> dict:
    """Reduce a polynomial {exponents: coefficient} modulo s² = 1 − c² for (c, s) pairs."""
    out: dict = {}
    stack = list(poly.items())
    while stack:
        mon, co = stack.pop()
        for ci, si in pairs:
            if mon[si] >= 2:
                m1 = list(mon)
                m1[si] -= 2
                stack.append((tuple(m1), co))
                m1[ci] += 2
                stack.append((tuple(m1), -co))
                break
        else:
            out[mon] = out.get(mon, 0) + co
    return {k: v for k, v in out.items() if v != 0}


def _nested_horner(poly: dict, gens: Sequence[sp.Expr]) -> sp.Expr:
    """A polynomial in nested form: factor out the most frequent generator, recursively."""
    if not poly:
        return sp.Integer(0)
    counts: Counter = Counter()
    for mon in poly:
        for k, e in enumerate(mon):
            if e:
                counts[k] += 1
    if not counts or counts.most_common(1)[0][1] == 1:
        return sp.Add(*[co * sp.Mul(*[g ** e for g, e in zip(gens, mon)])
                        for mon, co in poly.items()])
    k = counts.most_common(1)[0][0]
    with_k, without = {}, {}
    for mon, co in poly.items():
        if mon[k]:
            m1 = list(mon)
            m1[k] -= 1
            with_k[tuple(m1)] = co
        else:
            without[mon] = co
    return gens[k] * _nested_horner(with_k, gens) + _nested_horner(without, gens)


def trig_simplify(expr: sp.Expr, rotational: Sequence[sp.Symbol],
                  sums: Sequence[tuple[int, int, int]] = (),
                  translational: Sequence[sp.Symbol] = ()) -> sp.Expr:
    """Exact trigonometric simplification of a Jacobian entry of a concrete machine.

    Parameters
    ----------
    expr : sympy.Expr
        In ``sin``/``cos`` of the rotational joint variables (plus exact offsets)
        and polynomial in the translational ones.
    rotational : sequence of Symbol
        Joint variables of the R joints, indexed as in ``sums``.
    sums : sequence of (i, j, sign)
        Angles ``q_i + sign·q_j`` of parallel axes (:func:`parallel_axis_sums`),
        indices into ``rotational``-by-joint order (see
        :func:`simplify_machine_jacobian`).
    translational : sequence of Symbol

    Returns
    -------
    sympy.Expr
        The smaller (by ``count_ops``) of the forms with and without the angle
        sums, reduced modulo ``sin² + cos² = 1`` and nested.

    Examples
    --------
    >>> q2, q3 = sp.symbols("q2 q3", real=True)
    >>> e = sp.cos(q2) * sp.cos(q3) - sp.sin(q2) * sp.sin(q3) + sp.sin(q2) ** 2
    >>> trig_simplify(e, {1: q2, 2: q3}, [(1, 2, 1)])
    -cos(q2)**2 + cos(q2 + q3) + 1
    """
    rot = dict(rotational) if isinstance(rotational, Mapping) else dict(enumerate(rotational))
    c = {k: sp.Dummy(f"c{k}") for k in rot}
    s = {k: sp.Dummy(f"s{k}") for k in rot}
    atoms = {sp.cos(q): c[k] for k, q in rot.items()}
    atoms.update({sp.sin(q): s[k] for k, q in rot.items()})
    base = sp.expand(sp.expand_trig(expr).xreplace(atoms))
    gens = [c[k] for k in rot] + [s[k] for k in rot] + list(translational)
    back = {c[k]: sp.cos(q) for k, q in rot.items()}
    back.update({s[k]: sp.sin(q) for k, q in rot.items()})
    pairs = [(gens.index(c[k]), gens.index(s[k])) for k in rot]
    candidates = [_nested(base, gens, pairs).xreplace(back)]
    if sums:
        p, g2, pr, b2 = base, list(gens), list(pairs), dict(back)
        prev = {k: (c[k], s[k], rot[k]) for k in rot}     # current angle of joint k's chain
        for i, j, sign in sums:
            if i not in prev or j not in rot:
                continue
            ci, si, angle_i = prev[i]
            angle = angle_i + sign * rot[j]
            cu, su = sp.Dummy("cu"), sp.Dummy("su")
            # q_j = sign·(u − angle_i): cos q_j = cos(u − a_i), sin q_j = sign·sin(u − a_i)
            p = sp.expand(p.xreplace({c[j]: cu * ci + su * si,
                                      s[j]: sign * (su * ci - cu * si)}))
            g2 += [cu, su]
            pr.append((len(g2) - 2, len(g2) - 1))
            b2.update({cu: sp.cos(angle), su: sp.sin(angle)})
            prev[j] = (cu, su, angle)
        candidates.append(_nested(p, g2, pr).xreplace(b2))
    return min(candidates, key=sp.count_ops)


def _nested(expr: sp.Expr, gens: list, pairs: list) -> sp.Expr:
    if expr == 0:
        return sp.Integer(0)
    poly = sp.Poly(expr, *gens)
    return _nested_horner(_pythagoras(dict(poly.as_dict()), pairs), gens)


def simplify_machine_jacobian(machine: Machine, J: sp.Matrix, check: bool = True,
                              rtol: float = 1e-9) -> sp.Matrix:
    """Simplify a concrete machine's symbolic Jacobian (or any matrix in q1..qn) exactly.

    Parameters
    ----------
    machine : Machine
        Gives the joint types and the parallel axes (:func:`parallel_axis_sums`).
    J : sympy.Matrix
        In the joint variables ``q1..qn`` only (numeric geometry), e.g.
        ``machine.symbolic_jacobian(...)``, shape ``(6, n)``.
    check : bool, default True
        Compare with ``J`` at random joint values (:func:`check_equal`).
    rtol : float, default 1e-9

    Returns
    -------
    sympy.Matrix, same shape as ``J``
    """
    qs = joint_symbols(machine.n)
    rot = {k: q for k, (q, j) in enumerate(zip(qs, machine.joints)) if j.is_rotational}
    trans = [q for q, j in zip(qs, machine.joints) if not j.is_rotational]
    sums = parallel_axis_sums(machine)
    out = sp.Matrix(J.rows, J.cols, [trig_simplify(e, rot, sums, trans) for e in J])
    if check:
        check_equal(list(J), list(out), machine_sampler(machine), rtol=rtol,
                    what=f"{machine.name} Jacobian")
    return out
