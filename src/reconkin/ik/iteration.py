"""The Levenberg–Marquardt iteration (Sugihara 2011): one definition for N targets.

One attempt per row of a batch of starts, N = 1 for a single target; the compiled
solver (:mod:`reconkin.ik.csource`) runs the same rules on each row in C, its task
rows and errors generated from the same :class:`reconkin.tasks.Task` objects.

Per row: the damped normal equations ``(ĴᵀĴ + λI) h = Ĵᵀê`` with
``λ = μ (E + b)``, ``E = ½|ê|²`` (Sugihara's bias b, Nielsen's update of μ after an
accepted step of gain ratio ρ, μ·ν and ν·2 after a rejected one); the joints at a
limit that the step pushes outwards are held there (their columns zeroed, the step
solved again); the step ``q + h·scale`` clipped to the limits. A row stops when it
reaches the tolerances, when E has not halved over :data:`~.constants._WINDOW`
iterations, after :data:`~.constants._STALL_STEPS` steps without a relative decrease
of 1e-4, when μ reaches its bound, or after ``max_iterations``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..algebra import ARRAY, FLOAT
from ..kinematics import chain, compose, position_of, rotation_of, vector_columns
from ..tasks import Task, task_error_batch
from ..transforms import numeric_links
from .constants import _ACTIVE_SET, _BIAS, _MU0, _MU_MAX, _MU_MIN, _STALL_STEPS, _WINDOW

__all__ = ["attempts", "evaluator", "damping", "scaled_error"]

try:     # NumPy's gufunc behind np.linalg.solve, without its Python checks (3 µs of 5)
    from numpy.linalg._umath_linalg import solve1 as _solve1
except ImportError:          # pragma: no cover - another NumPy layout
    _solve1 = None


def _solve_spd(A: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``A⁻¹ g`` for the damped normal equations (A symmetric positive definite, as
    λ > 0): the LAPACK solve of np.linalg.solve, called directly when NumPy has it."""
    if _solve1 is not None:
        return _solve1(A, g)
    return np.linalg.solve(A, g)      # pragma: no cover


def _damped(J: np.ndarray, e: np.ndarray, lam: np.ndarray) -> tuple:
    """``(g, h)``: ``g = Ĵᵀê`` and the step of ``(ĴᵀĴ + λI) h = g``, per row."""
    JT = np.swapaxes(J, 1, 2)
    g = (JT @ e[:, :, None])[:, :, 0]
    A = JT @ J
    n = A.shape[-1]
    A.reshape(len(A), -1)[:, ::n + 1] += lam[:, None]              # + λI, in place
    return g, _solve_spd(A, g)


def attempts(ctx, Q: np.ndarray, task: Task, tol_p: float, tol_a: float,
             max_iterations: int, evaluate: Callable) -> tuple:
    """One attempt from each row of ``Q`` (N, n; within the limits).

    ``evaluate(Q, rows)`` gives, at the joint values ``Q`` of the targets ``rows``
    (indices into the N), the scaled error ``ê`` (k, m), Jacobian ``Ĵ`` (k, m, n),
    ``E`` and the position and angle residuals (k) (:func:`evaluator`). Returns q,
    success, iterations, position, angle and E arrays of the last accepted point of
    each row (the attempt's best).
    """
    N, n = Q.shape
    lo, hi, cs = ctx.lo, ctx.hi, ctx.col_scale
    q = Q.copy()
    e, J, E, pos, ang = evaluate(q, np.arange(N))
    its = np.zeros(N, dtype=int)
    success = (pos <= tol_p) & (ang <= tol_a)
    active = np.flatnonzero(~success)
    mu, nu = np.full(N, _MU0), np.full(N, 2.0)
    flat = np.zeros(N)
    E_ref = E.copy()
    for it in range(1, max_iterations + 1):
        if it % _WINDOW == 0:                         # slow progress: a local minimum
            active = active[~(E[active] > 0.5 * E_ref[active])]
            E_ref[active] = E[active]
        if not active.size:
            break
        # the rows still iterating: all of them (a view), or some
        a = slice(None) if active.size == N else active
        Ja, ea, qa, Ea = J[a], e[a], q[a], E[a]
        lam = mu[a] * (Ea + _BIAS)
        g, h = _damped(Ja, ea, lam)
        low, high = qa <= lo, qa >= hi
        if _ACTIVE_SET and (low | high).any():   # joints at a limit pushed outwards:
            held = (low & (h < 0)) | (high & (h > 0))                   # held there
            rows = np.flatnonzero(held.any(axis=1))
            if rows.size:
                g[rows], h[rows] = _damped(Ja[rows] * ~held[rows][:, None, :], ea[rows],
                                           lam[rows])
        q_new = np.minimum(np.maximum(qa + h * cs, lo), hi)
        e_new, J_new, E_new, p_new, a_new = evaluate(q_new, active)
        its[a] = it
        pred = (h * (lam[:, None] * h + g)).sum(axis=1)
        if N == 1:                  # one row: the same rule over floats, without NumPy's
            mu[0], nu[0], flat[0] = damping(FLOAT, float(Ea[0]), float(E_new[0]),  # costs
                                            float(pred[0]), float(mu[0]), float(nu[0]),
                                            float(flat[0]))
        else:
            mu[a], nu[a], flat[a] = damping(ARRAY, Ea, E_new, pred, mu[a], nu[a], flat[a])
        better = E_new < Ea
        if better.any():                       # the accepted steps (all: no copies)
            acc, take = (a, slice(None)) if better.all() else (active[better], better)
            q[acc], e[acc], J[acc] = q_new[take], e_new[take], J_new[take]
            E[acc], pos[acc], ang[acc] = E_new[take], p_new[take], a_new[take]
            success[acc] = (pos[acc] <= tol_p) & (ang[acc] <= tol_a)
        active = active[~success[a] & (flat[a] < _STALL_STEPS) & (mu[a] < _MU_MAX)]
    return q, success, its, pos, ang, E


def damping(alg, E, E_new, pred, mu, nu, flat) -> tuple:
    """``(μ, ν, flat)`` after a step from error ``E`` to ``E_new`` (accepted when
    smaller) whose model predicted a decrease of ``pred / 2`` (``hᵀ(λh + g)``), in
    the numeric algebra ``alg``: Nielsen's update of μ by the gain ratio ρ after an
    accepted step, μν and 2ν after a rejected one; ``flat`` counts the steps without
    a relative decrease of 1e-4. The compiled solver's C of it is generated from this
    (:mod:`reconkin.ik.csource`)."""
    def accepted() -> tuple:
        rho, = alg.where(pred > 0.0, lambda: ((E - E_new) / (0.5 * pred),), lambda: (1.0,))
        t = 2.0 * rho - 1.0
        f = 1.0 - t * t * t
        f, = alg.where(f > 1.0 / 3.0, lambda: (f,), lambda: (1.0 / 3.0,))
        m = mu * f
        m, = alg.where(m > _MU_MIN, lambda: (m,), lambda: (_MU_MIN,))
        still, = alg.where(E_new < E * (1 - 1e-4), lambda: (0.0,), lambda: (flat + 1.0,))
        return m, 2.0, still

    return alg.where(E_new < E, accepted, lambda: (mu * nu, nu * 2.0, flat + 1.0))


#: Up to this many rows, :func:`evaluator` evaluates row by row with Python floats
#: (NumPy's per-call overhead on tiny arrays costs more than the loop).
_FEW = 8


def evaluator(ctx, task: Task, Tt: np.ndarray, batch: Callable) -> Callable:
    """The ``evaluate`` of :func:`attempts` at the targets ``Tt`` (N, 4, 4):
    ``batch(Q)`` gives the tool poses (k, 4, 4) and the task Jacobians (k, m, n) of
    the tool point at ``Q`` (the batch kernels); up to :data:`_FEW` rows, the chain
    of :mod:`reconkin.kinematics` over floats, row by row, instead."""
    L, cs, lengths = ctx.L, ctx.col_scale, task.lengths
    k = cs / L                     # the scale of the Jacobian's rows of lengths
    targets: dict = {}

    def target(k: int) -> tuple:
        value = targets.get(k)
        if value is None:
            T = Tt[k]
            value = targets[k] = (T[:3, :3].ravel().tolist(), T[:3, 3].tolist())
        return value

    def evaluate(Q: np.ndarray, rows: np.ndarray) -> tuple:
        if len(Q) <= _FEW:
            e, J = _rows_one_by_one(ctx, task, Q, [target(k) for k in rows.tolist()])
        else:
            T, J = batch(Q)
            e = task_error_batch(T, Tt[rows], task.name)
        rows, E, pos, ang = scaled_error(ARRAY, e.T, lengths, L)
        J[:, :lengths, :] *= k
        J[:, lengths:, :] *= cs
        zero = np.zeros(len(Q))                    # a task without lengths or angles
        return np.stack(rows, axis=1), J, E + zero, pos + zero, ang + zero
    return evaluate


def scaled_error(alg, e, lengths: int, L) -> tuple:
    """``(ê, E, position, angle)`` of the task error rows ``e`` in the numeric algebra
    ``alg``: the rows with the first ``lengths`` divided by L, ``E = ½ |ê|²``, and
    the position and angle residuals (the norms of the lengths and of the angles).
    The compiled solver's C of it is generated from this (:mod:`.csource`)."""
    pos2 = sum((x * x for x in e[:lengths]), 0.0)
    ang2 = sum((x * x for x in e[lengths:]), 0.0)
    rows = [x / L for x in e[:lengths]] + list(e[lengths:])
    return rows, 0.5 * (pos2 / (L * L) + ang2), alg.sqrt(pos2), alg.sqrt(ang2)


def _rows_one_by_one(ctx, task: Task, Q: np.ndarray, targets: list) -> tuple:
    """``(e, J)``: the task error and Jacobian rows at each row of ``Q``, from one
    chain of the links over floats per row (the tool pose and the vector-method
    columns at the tool point from the same products)."""
    e, J = [], []
    for q, (Rt, pt) in zip(Q.tolist(), targets):
        frames = chain(numeric_links(ctx.machine, q), FLOAT, ctx.base)
        T = frames[-1] if ctx.tool is None else compose(frames[-1], ctx.tool)
        R, p = rotation_of(T), position_of(T)
        cols = vector_columns(frames, ctx.weights, FLOAT, p)
        e.append(task.error(FLOAT, R, p, Rt, pt))
        J.append([task.jacobian(R, c[:3], c[3:]) for c in cols])
    return np.array(e), np.swapaxes(np.array(J), 1, 2)
