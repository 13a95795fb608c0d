"""Sign proofs: factors of the determinant that never vanish.

A factor on which no real pose is found (:mod:`~reconkin.singularity.roots`) may have
no real zero at all (e.g. ``0.022·cos q3 + 1``): it is then no singular condition.
When the factor has numeric coefficients and involves rotational joints only, it is a
2π-periodic trigonometric polynomial; a grid over ``[-π, π]^k`` of its k joints and a
bound ``D_j`` of each partial derivative (:func:`_trig_bounds`) prove
``|f| ≥ min_grid |f| − Σ_j D_j·h/2`` (h the grid spacing). When that bound is positive
and the grid has one sign, the factor becomes a
:class:`~reconkin.singularity.report.NonvanishingFactor` with the sign and the bound:
it stays in the determinant (``constant · Π factors · Π nonvanishing``) but is no
condition. A factor with geometry symbols or a translational joint, or whose bound
cannot be proved, is kept as a condition.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..model import MachineModel as Machine
from ..transforms import joint_symbols
from .report import Condition, NonvanishingFactor

__all__: list[str] = []


def _trig_bounds(expr: sp.Expr, syms: list[sp.Symbol]):
    """``(B, D)``: ``B ≥ sup |expr|`` and ``D[j] ≥ sup |∂expr/∂syms[j]|`` over all real
    values of ``syms``, for an expression built of numbers, ``+``, ``·``, positive
    integer powers and ``sin``/``cos`` of ``Σ k_j·q_j + c`` with integer ``k_j`` (then
    ``expr`` is 2π-periodic in every variable). ``None`` for anything else.

    Rules: ``|sin u| ≤ 1``, ``|∂ sin u/∂q_j| ≤ |∂u/∂q_j|``, sums add, products follow
    the product rule, ``|∂u^m| ≤ m·B_u^(m-1)·D_u``.
    """
    k = len(syms)
    if expr.is_number:
        if not expr.is_real:
            return None
        return float(abs(expr)), [0.0] * k
    if isinstance(expr, (sp.sin, sp.cos)):
        arg = expr.args[0]
        if not arg.is_polynomial(*syms):
            return None
        D = []
        for q in syms:
            d = arg.diff(q)
            if not (d.is_number and d.is_integer):
                return None
            D.append(float(abs(d)))
        return 1.0, D
    if expr.is_Add or expr.is_Mul:
        parts = [_trig_bounds(a, syms) for a in expr.args]
        if any(p is None for p in parts):
            return None
        if expr.is_Add:
            return (sum(b for b, _ in parts),
                    [sum(d[j] for _, d in parts) for j in range(k)])
        B = float(np.prod([b for b, _ in parts]))
        D = [sum(d[j] * float(np.prod([b for l, (b, _) in enumerate(parts) if l != i]))
                 for i, (_, d) in enumerate(parts)) for j in range(k)]
        return B, D
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        inner = _trig_bounds(expr.base, syms)
        if inner is None:
            return None
        b, d = inner
        m = int(expr.exp)
        return b ** m, [m * b ** (m - 1) * dj for dj in d]
    return None


def _nonvanishing(cond: Condition, machine: Machine):
    """A :class:`NonvanishingFactor` when ``cond.expr`` provably never vanishes, else a
    short reason (str) why that could not be shown.

    Proof: ``expr`` is 2π-periodic in its k rotational joints (:func:`_trig_bounds`),
    so ``[-π, π]^k`` covers every pose. On a grid of N points per joint (spacing
    ``h = 2π/(N-1)``) every pose lies within ``h/2`` of a grid point in each joint,
    hence ``|expr| ≥ min_grid |expr| − Σ_j D_j·h/2``. When that bound is positive
    (beyond a rounding margin) and the sign is the same at every grid point, ``expr``
    has the sign of the grid everywhere. Grids of 2^12, 2^16, 2^20 points are tried.
    """
    qs = joint_symbols(machine.n)
    syms = [qs[j - 1] for j in cond.joints]
    if cond.expr.free_symbols - set(syms):
        return "coefficients in geometry symbols: sign not decided"
    if any(not machine.joints[j - 1].is_rotational for j in cond.joints):
        return "a translational joint: unbounded, sign not decided"
    bounds = _trig_bounds(cond.expr, syms)
    if bounds is None:
        return "not a trigonometric polynomial of the expected form: sign not decided"
    B, D = bounds
    f = sp.lambdify(syms, cond.expr, "numpy")
    k = len(syms)
    for budget in _GRID_BUDGETS:
        N = max(3, int(round(budget ** (1.0 / k))))
        t = np.linspace(-np.pi, np.pi, N)
        grids = np.meshgrid(*([t] * k), indexing="ij", sparse=True)
        with np.errstate(all="ignore"):     # non-finite: refused just below
            v = np.broadcast_to(np.asarray(f(*grids), dtype=float), (N,) * k)
        lo, hi = float(v.min()), float(v.max())
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return "not finite on the grid"
        if lo <= 0 <= hi:
            return f"it changes sign or vanishes on a {N}^{k} grid"
        h = 2 * np.pi / (N - 1)
        bound = min(abs(lo), abs(hi)) - sum(D) * h / 2 - 1e-9 * B
        if bound > 0:
            return NonvanishingFactor(cond.expr, cond.joints, cond.power, cond.block,
                                      1 if lo > 0 else -1, bound, N ** k)
    return (f"constant sign on a {N}^{k} grid, min |f| = {min(abs(lo), abs(hi)):.3g}, "
            f"but not proved nonzero")


_GRID_BUDGETS = (2 ** 12, 2 ** 16, 2 ** 20)   # grid points tried in turn
