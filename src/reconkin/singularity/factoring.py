"""Factoring a determinant into primitive factors in trigonometric form.

Each polynomial determinant (:mod:`~reconkin.singularity.determinants`) is factored
over the rationals (:class:`~reconkin.singularity.half_angles.HalfAngleFactorizer`); each
factor is put back in trigonometric form and, when it has at most
:data:`TRIGSIMP_TERMS` terms, passed through ``sympy.trigsimp``, which recognises sums
of angles (``s2·c3 + c2·s3 → sin(q2 + q3)``); larger factors are shown in their normal
form. Every simplified factor is checked against its polynomial
(:mod:`~reconkin.singularity.checks`).

Display: each factor is shown primitive: its rational content is divided out exactly
into the constant (integer coprime coefficients when they are rational); a factor with
float coefficients (twists whose sine and cosine are not exact) is divided by its
largest absolute coefficient, so the largest is ±1. Factors whose integer coefficients
would reach 10^6 (lengths computed in floating point) have a power of ten divided out
instead, so they show as short decimals.

For n ≠ 6 the Gram determinant ``det(JᵀJ)`` (or ``det(JJᵀ)``) is the sum of the
squared maximal minors (Cauchy–Binet), factored the same way when small enough
(:data:`GRAM_FACTOR_TERMS`), else shown expanded.
"""

from __future__ import annotations

import sympy as sp

from ..transforms import joint_symbols
from .checks import _check_equal
from .polys import PolyChain, TooLarge
from .report import Condition

__all__ = ["TRIGSIMP_TERMS", "GRAM_FACTOR_TERMS"]


def _gram_expression(pc: PolyChain, factorizer, minors: list, notes: list, ev, insts,
                     rng, rtol, check) -> sp.Expr | None:
    """det(JᵀJ) (or det(JJᵀ)) = Σ minor² (Cauchy–Binet), factored like det J
    (``11025000000*sin(q2)**2``, not ``11025000000*(1 - cos(q2)**2)``) when small enough;
    expanded when its factorisation passes ``max_terms``; ``None`` and a note when the
    sum itself is too large."""
    size = sum(len(p) ** 2 for p in minors)
    if size > pc.max_terms:
        notes.append(f"Gram determinant not expanded (about {size} terms > max_terms="
                     f"{pc.max_terms}); conditions come from the maximal minors")
        return None
    total = pc.ring.zero
    for p in minors:
        total = pc.reduce(total + p * p)
    if not total:
        return sp.Integer(0)
    half = len(factorizer.to_half(total)) if factorizer.npair else len(total)
    if half > GRAM_FACTOR_TERMS:
        notes.append(f"Gram determinant shown expanded, not factored (its half-angle "
                     f"form has {half} terms > {GRAM_FACTOR_TERMS}); the conditions "
                     f"come from the maximal minors")
        return sp.factor_terms(pc.as_expr(total))
    try:
        constant, fl = factorizer.factor(total)
    except TooLarge:
        return sp.factor_terms(pc.as_expr(total))
    parts = []
    for f, k in fl:
        raw = pc.as_expr(f)
        expr = _trig_form(raw, len(f))
        if check and expr is not raw:
            _check_equal(raw, expr, insts, rng, rtol)
        parts.append(expr ** k)
    return _product(constant, parts)


def _product(constant: sp.Expr, parts) -> sp.Expr:
    """``constant · Π parts``, the constant kept outside a single sum (SymPy would
    distribute ``c·(a + b)`` into ``c·a + c·b``)."""
    prod = sp.Mul(*parts)
    if prod.is_Add and constant != 1:
        return sp.Mul(constant, prod, evaluate=False)
    return constant * prod


def _factor(pc, factorizer, pieces, ev, insts, rng, rtol, check, half=False):
    """Factor every piece, return (constant, [Condition]) with trig-form factors.
    ``half``: the pieces are already half-angle polynomials (a gcd of minors)."""
    constant = sp.Integer(1)
    out = []
    qnames = {q: i for i, q in enumerate(joint_symbols(pc.machine.n), start=1)}
    for block, poly in pieces:
        coeff, fl = (factorizer.factor_half(poly) if half and factorizer.npair
                     else factorizer.factor(poly))
        constant *= coeff
        for f, k in fl:
            raw = pc.as_expr(f)
            expr = _trig_form(raw, len(f))
            if check and expr is not raw:
                _check_equal(raw, expr, insts, rng, rtol)
            if expr.is_number:                          # a constant factor (e.g. sqrt 2)
                constant *= expr ** k
                continue
            content, expr = _primitive(expr)
            constant *= content ** k
            if expr.could_extract_minus_sign():
                expr = -expr
                constant *= (-1) ** k
            joints = tuple(sorted(qnames[s] for s in expr.free_symbols if s in qnames))
            out.append(Condition(expr, joints, "geometry" if not joints else "other",
                                 int(k), block))
    return constant, out


def _trig_form(raw: sp.Expr, terms: int) -> sp.Expr:
    """``sympy.trigsimp(raw)`` (sums of angles: ``s2·c3 + c2·s3 → sin(q2 + q3)``) for a
    factor of at most :data:`TRIGSIMP_TERMS` terms, kept only when it is not longer
    (``sympy.count_ops``); else ``raw`` itself, the normal form (every sine of an angle,
    and every ``Ks_i``, at most linear)."""
    if terms > TRIGSIMP_TERMS:
        return raw
    simple = sp.trigsimp(raw)
    return simple if sp.count_ops(simple) <= sp.count_ops(raw) else raw


def _primitive(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``(content, primitive)`` with ``expr = content · primitive``.

    Exact coefficients: the content is divided out exactly
    (``sympy.Expr.as_content_primitive``: integer, coprime coefficients); when the
    largest of these integers reaches 10^6 (lengths computed in floating point give
    17 digits), a power of ten is divided out instead, so the largest coefficient lies
    in [1, 10) and they print as decimals (:func:`reconkin.transforms.format_expr`). Float
    coefficients (angles whose sine and cosine are not exact): the terms are divided
    by the largest absolute coefficient, so the largest is ±1 (a rescaling at the
    rounding level of the floats; the product check covers it).
    """
    if not expr.has(sp.Float):
        content, prim = expr.as_content_primitive()
        terms = [t.as_coeff_Mul() for t in sp.Add.make_args(prim)]
        big = max(abs(c) for c, _ in terms)
        if big.is_Integer and big >= _BIG_COEFFICIENT:
            # integers of 17 digits (lengths computed in floating point): a power of ten
            # out instead, the largest coefficient in [1, 10), still exact decimals
            scale = sp.Integer(10) ** (len(str(big)) - 1)
            content, prim = content * scale, sp.Add(*[(c / scale) * t for c, t in terms])
        return content, prim
    terms = [t.as_coeff_Mul() for t in sp.Add.make_args(expr)]
    scale = max(abs(c) for c, _ in terms)
    if scale == 0 or scale == 1:
        return sp.Integer(1), expr
    coeffs = [c / scale for c, _ in terms]
    coeffs = [sp.Integer(1 if c > 0 else -1) if float(abs(c)) == 1.0 else c for c in coeffs]
    return scale, sp.Add(*[c * t for c, (_, t) in zip(coeffs, terms)])


TRIGSIMP_TERMS = 12
"""Factors of more terms are shown in their normal form, without ``sympy.trigsimp``:
on large factors it takes tens of seconds and seldom shortens them."""

_BIG_COEFFICIENT = 10 ** 6

GRAM_FACTOR_TERMS = 1000
"""A Gram determinant whose half-angle form has more terms is shown expanded, not
factored: its conditions come from the gcd of the maximal minors anyway, and factoring
it can take tens of seconds (the PA10-6C's 3×6 position Gram determinant, 1747 terms:
about 20 s)."""
