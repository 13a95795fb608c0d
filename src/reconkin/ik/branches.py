"""Every solution of a target: the numeric solver from many starts, verified and
deduplicated, with the wraps of the R joints that turn more than once and a label
per configuration.

Method (``method="numeric"``): for each target, one attempt of the solver of
:func:`reconkin.ik.ikine` from each of ``starts`` start values, the attempts of up
to 512 targets in one batch call (the compiled solver when there is one): the ``starts -
starts // 2`` seeds of the table nearest to the target (:mod:`reconkin.ik.seeds`)
and ``starts // 2`` spread ones (a fixed sample of the table, the same for every
target). The attempts run on the machine with its limits removed (the clipping at
a limit would stop an attempt on its way to a solution near that limit); the
converged ones are polished (a second attempt from each with 1000 times tighter
tolerances, kept when it converges), verified against the forward kinematics of the
reference kernels (a solution whose residual exceeds the tolerances is dropped) and
deduplicated: two solutions are the same when every joint differs by at most
``tol_distinct`` (rad for R joints, compared modulo 2π; T joints in units of the
characteristic length L). Each is then placed within the limits
(``within_limits=True``): an R joint at each value ``q + 2πk`` within its range (a
range that spans more than one turn gives several solutions: the wraps), a
solution with a joint that cannot be within its range dropped; an R joint without
limits is returned in (−π, π]. The method may miss a solution that none of the
starts converges to (see docs/ik.md for the measured rates).

Each solution gets a label that says which configuration it is
(:func:`reconkin.ik.labels.labels`: ``RUN`` for a spherical-wrist arm, ``A+``/``A-``
for a five-axis machine, signs otherwise).

A machine with more joints than the task has rows (the position task of a 6-axis
machine) has infinitely many solutions everywhere: the solutions found are samples,
and ``singular`` says so.

When the task Jacobian (scaled, as :func:`reconkin.singularity.measures.singular_values`)
loses rank at the solutions (σ_min ≤ ``tol_singular``), the target lies on a
singular set with infinitely many solutions: ``singular`` says which joints move
along it (the right singular vector of σ_min) and gives one solution as a sample.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import BACKENDS, check_option
from ..tasks import check_task, select_rows, task_error_batch, task_of, task_rows
from ..toolpoint import tool_pose_jacobian
from . import closed_compiled, closed_form, seeds as _seeds
from .constants import DEFAULT_MAX_ITERATIONS
from .labels import labels
from .reasons import _without_limits
from .results import IKSolutions, IKSolutionsBatch
from .solver import _attempts, _batch_backend, _tolerance, context
from .targets import _positive, check_targets

__all__ = ["ikine_all", "ikine_all_batch", "nearest_closed", "nearest_batch",
           "DEFAULT_STARTS"]

#: Start values per target (half the nearest seeds, half spread ones).
DEFAULT_STARTS = 96
#: Seeds of the table the starts are drawn from.
_TABLE = _seeds.DEFAULT_SEEDS
_TWO_PI = 2 * math.pi
#: Targets solved in one batch call (the attempts of a chunk, starts × chunk rows,
#: are in memory at once).
_CHUNK = 512
#: A joint is free on a singular set when its entry of the null direction is above
#: this fraction of the largest.
_FREE = 1e-3
#: A solution this far outside a limit (rad; T joints in units of L) is at the
#: limit (the rounding of a solution computed exactly at it).
LIMIT_SLACK = 1e-9


def ikine_all(machine: Machine, T, task: str = "pose", *, within_limits: bool = True,
              starts: int = DEFAULT_STARTS, tol_position: float | None = None,
              tol_angle: float = 1e-6, tol_distinct: float = 1e-3,
              tol_singular: float = 1e-4, max_iterations: int = DEFAULT_MAX_ITERATIONS,
              backend: str = "auto", method: str = "auto") -> IKSolutions:
    """Every solution found of the target ``T`` (4×4): see the module docstring.

    Parameters
    ----------
    machine : Machine
    T : array_like, shape (4, 4)
        The target in the world frame.
    task : {"pose", "position", "tool-axis"}
    within_limits : bool, default True
        Only solutions within the joint limits; False: the limits dropped.
    starts : int, default DEFAULT_STARTS (96)
        Attempts per target.
    tol_position, tol_angle, max_iterations
        As for :func:`reconkin.ik.ikine` (``tol_position`` default 1e-6 × L).
    tol_distinct : float, default 1e-3
        Largest joint difference (rad; T joints in units of L) of the same solution.
    tol_singular : float, default 1e-4
        σ_min of the scaled task Jacobian at or below which the target is singular.
    backend : {"auto", "c", "numpy", "reference"}
        Where the attempts of the numeric method run, as for
        :func:`reconkin.ik.ikine_batch`.
    method : {"auto", "closed-form", "numeric"}
        ``auto``: the closed form when the machine has one for the task
        (:mod:`reconkin.ik.closed_form`), else the numeric method; ``closed-form``
        refuses a machine without one. ``starts``, ``max_iterations`` and
        ``backend`` are the numeric method's: the closed form does not use them.

    Returns
    -------
    IKSolutions

    Raises
    ------
    MachineError
        T not one finite 4×4 homogeneous transform, an unknown task, a bad option.
    """
    Tt, single = check_targets(T)
    if not single:
        raise MachineError(f"T must have shape (4, 4), got {np.shape(T)}; use "
                           f"ikine_all_batch for several targets")
    return _solve_all(machine, Tt, task, within_limits, starts, tol_position, tol_angle,
                      tol_distinct, tol_singular, max_iterations, backend, method)[0]


def ikine_all_batch(machine: Machine, Ts, task: str = "pose", *,
                    within_limits: bool = True, starts: int = DEFAULT_STARTS,
                    tol_position: float | None = None, tol_angle: float = 1e-6,
                    tol_distinct: float = 1e-3, tol_singular: float = 1e-4,
                    max_iterations: int = DEFAULT_MAX_ITERATIONS,
                    backend: str = "auto", method: str = "auto") -> IKSolutionsBatch:
    """:func:`ikine_all` for N targets ``Ts`` (N, 4, 4): their attempts in batch
    calls of up to 512 targets. Options as for :func:`ikine_all`.

    Returns
    -------
    IKSolutionsBatch
        ``q`` (N, K, n) NaN-padded (K the most solutions of a target), ``count``
        (N,), ``branch`` (N, K) with ``""`` padding, ``singular`` (N,).
    """
    Tt, single = check_targets(Ts, "Ts")
    if single:
        raise MachineError(f"Ts must have shape (N, 4, 4), got {np.shape(Ts)}; use "
                           f"ikine_all for one target")
    sols = _solve_all(machine, Tt, task, within_limits, starts, tol_position, tol_angle,
                      tol_distinct, tol_singular, max_iterations, backend, method)
    K = max([len(s.branch) for s in sols], default=0)
    q = np.full((len(sols), K, machine.n), np.nan)
    branch = np.full((len(sols), K), "", dtype=object)
    for i, s in enumerate(sols):
        q[i, :len(s.branch)] = s.q
        branch[i, :len(s.branch)] = s.branch
    method = _method(machine, check_task(task), method)[0]
    return IKSolutionsBatch(q, np.array([len(s.branch) for s in sols], dtype=int),
                            branch.astype(str), method, tuple(s.singular for s in sols))


def _method(machine, task: str, method: str) -> tuple:
    """``(method, closed form or None)`` that :func:`ikine_all` uses."""
    method = check_option("method", method, ("auto", "closed-form", "numeric"))
    cf = None if method == "numeric" else closed_form.closed_form(machine, task)
    if method == "closed-form" and cf is None:
        raise MachineError(f"machine {machine.name!r} has no closed form for the "
                           f"{task} task: {closed_form.why_not(machine, task)}")
    return ("numeric" if cf is None else "closed-form"), cf


def _solve_all(machine, Tt, task, within_limits, starts, tol_position, tol_angle,
               tol_distinct, tol_singular, max_iterations, backend, method) -> list:
    """The :class:`IKSolutions` of each target of ``Tt`` (N, 4, 4)."""
    task = check_task(task)
    cf = _method(machine, task, method)[1]
    _positive(starts, "starts", integer=True)
    _positive(tol_angle, "tol_angle")
    _positive(tol_distinct, "tol_distinct")
    _positive(tol_singular, "tol_singular", zero=True)
    _positive(max_iterations, "max_iterations", integer=True)
    if tol_position is not None:
        _positive(tol_position, "tol_position")
    solver = _without_limits(machine)
    ctx = context(solver)
    backend = _batch_backend(ctx, check_option("backend", backend, ("auto",) + BACKENDS))
    opts = (task_of(task), within_limits, starts, _tolerance(ctx, tol_position), tol_angle,
            tol_distinct, tol_singular, max_iterations, backend)
    out: list = []
    for s in range(0, len(Tt), _CHUNK):
        if cf is None:
            out += _solve_chunk(machine, solver, Tt[s:s + _CHUNK], *opts)
        else:
            out += _solve_closed(machine, solver, cf, Tt[s:s + _CHUNK], *opts[:2],
                                 *opts[3:7])
    reason = cf.everywhere if cf is not None else closed_form.why_not(machine, task)
    if reason and reason.startswith("singular everywhere"):
        out = [dataclasses.replace(r, singular=f"{reason} (infinitely many solutions "
                                   f"where there are any); these are samples")
               for r in out]
    return out


def _solve_chunk(machine, solver, Tt, t, within_limits, starts, tol_p, tol_angle,
                 tol_distinct, tol_singular, max_iterations, backend) -> list:
    """:func:`_solve_all` of a chunk of targets: all their attempts in one call."""
    ctx, limited = context(solver), context(machine)
    N = len(Tt)
    Q0 = (_starts(machine, limited, Tt, t, starts, backend) if within_limits   # (N, S, n)
          else _starts(solver, ctx, Tt, t, starts, backend))
    S = Q0.shape[1]
    Trep = np.repeat(Tt, S, axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        q, ok = _attempts(ctx, Trep, Q0.reshape(N * S, -1), t, tol_p, tol_angle,
                          max_iterations, backend)[:2]
        rows = np.flatnonzero(ok)
        rows = rows[_coarse(ctx, q[rows], rows // S, tol_distinct)]     # one per cell
        if rows.size:
            fine = _attempts(ctx, Trep[rows], q[rows], t, tol_p * 1e-3, tol_angle * 1e-3,
                             max_iterations, backend)
            q[rows[fine[1]]] = fine[0][fine[1]]
    return _verified(machine, solver, q, rows, S, Trep[rows], t, within_limits, tol_p,
                     tol_angle, tol_distinct, tol_singular, "numeric")


def _solve_closed(machine, solver, cf, Tt, t, within_limits, tol_p, tol_angle,
                  tol_distinct, tol_singular) -> list:
    """:func:`_solve_all` of targets by the closed form ``cf``
    (:mod:`reconkin.ik.closed_form`)."""
    Q, ok = closed_form.verified(machine, cf, Tt, tol_p, tol_angle)[:2]    # (N, S, n)
    N, S = ok.shape
    rows = np.flatnonzero(ok.ravel())
    return _verified(machine, solver, Q.reshape(N * S, -1), rows, S, Tt[rows // S], t,
                     within_limits, tol_p, tol_angle, tol_distinct, tol_singular,
                     "closed-form", checked=True)


def nearest_closed(machine: Machine, cf, T: np.ndarray, q0, task: str,
                   tol_position: float | None, tol_angle: float) -> "tuple | None":
    """The closed-form solution of ``T`` (4×4) within the limits nearest to ``q0``
    (scaled joint units, summed; default q = 0), verified by the forward kinematics
    of the reference kernels: ``(q, (position residual, angle residual))``, or None
    when there is none (what :func:`reconkin.ik.ikine` uses)."""
    solver = _without_limits(machine)
    ctx, limited = context(solver), context(machine)
    got = closed_compiled.nearest(machine, cf, T, q0, limited, LIMIT_SLACK,
                                  _tolerance(ctx, tol_position), tol_angle)
    if got is not False:
        return got
    hint = None if q0 is None else np.asarray(q0, dtype=float)[None]
    Q, ok, _, res = closed_form.verified(machine, cf, T[None],
                                         _tolerance(ctx, tol_position), tol_angle, hint)
    Q = Q[0][ok[0]]
    Qi, _, r = _in_range(limited, Q, np.zeros(Q.shape, dtype=bool), res[0][ok[0]])
    if not len(Qi):
        return None
    centre = np.zeros(machine.n) if q0 is None else np.asarray(q0, dtype=float)
    best = int(np.argmin((np.abs(Qi - centre) / ctx.col_scale).sum(axis=1)))
    return Qi[best], (float(r[best, 0]), float(r[best, 1]))


def nearest_batch(machine: Machine, cf, Tt: np.ndarray, guess: np.ndarray,
                  tol_position: float | None = None, tol_angle: float = 1e-6
                  ) -> np.ndarray:
    """For each target of ``Tt`` (N, 4, 4), its closed-form solution within the limits
    nearest to ``guess`` (N, n) (summed scaled distance; each R joint at its value
    ``q + 2πk`` nearest to the guess): (N, n), NaN rows where there is none."""
    solver = _without_limits(machine)
    ctx, limited = context(solver), context(machine)
    Q, ok = closed_form.verified(machine, cf, Tt, _tolerance(ctx, tol_position),
                                 tol_angle)[:2]
    g = np.asarray(guess, dtype=float)[:, None]
    rot = ctx.rot
    Q = np.where(rot, Q + _TWO_PI * np.round((g - Q) / _TWO_PI), Q)
    slack = LIMIT_SLACK * ctx.col_scale
    ok &= ((Q >= limited.lo - slack) & (Q <= limited.hi + slack)).all(axis=2)
    d = np.where(ok, (np.abs(Q - g) / ctx.col_scale).sum(axis=2), np.inf)
    best = np.argmin(d, axis=1)
    out = np.clip(Q[np.arange(len(Q)), best], limited.lo, limited.hi)
    out[~ok.any(axis=1)] = np.nan
    return out


def _verified(machine, solver, q, rows, S, Trows, t, within_limits, tol_p, tol_angle,
              tol_distinct, tol_singular, method: str, checked: bool = False) -> list:
    """The :class:`IKSolutions` of each target from the candidate rows ``rows`` of
    ``q`` (S candidates a target, ``Trows`` their targets): verified by the forward
    kinematics of the reference kernels (unless ``checked``: the closed form's were),
    deduplicated, within the limits, sorted; all targets at once."""
    ctx, limited = context(solver), context(machine)
    N = len(q) // S
    if checked and _batch_backend(ctx, "auto") == "c":      # the compiled solver's
        F, J = ctx.compiled.pose_jacobian(q[rows])           # (tool point, world)
        J = select_rows(J, t.name, "base", F[:, :3, :3])
    else:
        F, J = tool_pose_jacobian(solver, q[rows], t.name, "reference")
    if not checked:
        good = _within(task_error_batch(F, Trows, t.name), tol_p, tol_angle)
        rows, J = rows[good], J[good]
    sigma, free = _free_joints(ctx, J, tol_singular)
    target = rows // S
    keep = _distinct(ctx, q[rows], free, target, N, tol_distinct)
    box = limited if within_limits else ctx
    Qi, Fi, st = _in_range(box, q[rows[keep]], free[keep],
                           np.column_stack([sigma[keep], target[keep]]))
    order = np.lexsort((*Qi.T[::-1], st[:, 1]))
    Qi, Fi, si, ti = Qi[order], Fi[order], st[order, 0], st[order, 1]
    bounds = np.searchsorted(ti, np.arange(N + 1))            # rows of each target
    found = [(Qi[a:b], Fi[a:b], si[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]
    return _results(machine, t.name, found, method)


def _results(machine, task: str, found: list, method: str) -> list:
    """The :class:`IKSolutions` of each target from its (q, free, sigma) rows."""
    group = np.repeat(np.arange(len(found)), [len(f[0]) for f in found])
    names = labels(machine, np.concatenate([f[0] for f in found]), task, group)
    ends = np.cumsum([0] + [len(f[0]) for f in found])
    n, dof = machine.n, task_rows(task)
    redundant = (f"redundant: {n} joints for {dof} task rows, infinitely many "
                 f"solutions (sets of dimension {n - dof}); these are samples"
                 if n > dof else None)
    joints = machine.joint_names
    return [IKSolutions(Qi, names[ends[i]:ends[i + 1]], method,
                        redundant or _singular(si, Fi, Qi, joints))
            for i, (Qi, Fi, si) in enumerate(found)]


def _coarse(ctx, Q: np.ndarray, target: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the first row of each target in each cell of a grid of side 10 ×
    ``tol`` (scaled joint units; R joints modulo 2π), in order: a cheap first
    deduplication (two rows of one solution in neighbouring cells are left to
    :func:`_distinct`)."""
    X = Q / ctx.col_scale
    X[:, ctx.rot] = np.remainder(X[:, ctx.rot], _TWO_PI)
    keys = np.column_stack([target, np.floor(X / (10 * tol))]).astype(np.int64)
    return np.sort(np.unique(keys, axis=0, return_index=True)[1])


def _starts(machine, ctx, Tt, t, starts: int, backend: str) -> np.ndarray:
    """Start values (N, S, n): the ``starts - starts // 2`` nearest seeds of each
    target and ``starts // 2`` spread ones (every so many of the table)."""
    tab = _seeds.table(machine, _TABLE, ctx, backend)
    near = starts - starts // 2
    idx = tab.nearest_batch(Tt, t, near)
    spread = np.arange(starts // 2) * (tab.K // max(starts // 2, 1))
    Q = np.concatenate([tab.Q[idx], np.broadcast_to(tab.Q[spread],
                                                    (len(Tt), len(spread), ctx.n))], 1)
    return Q


def _within(err: np.ndarray, tol_p: float, tol_a: float) -> np.ndarray:
    pos = np.linalg.norm(err[:, :3], axis=1) <= tol_p
    if err.shape[1] == 3:
        return pos
    return pos & (np.linalg.norm(err[:, 3:], axis=1) <= tol_a)


def _free_joints(ctx, J: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """σ_min of each task Jacobian (K, rows, n), scaled as the measures'
    (:func:`reconkin.singularity.measures.singular_values`), and the joints free on
    a singular set (K, n): none where σ_min > ``tol``, else those of the right
    singular vector of σ_min above :data:`_FREE` of its largest entry."""
    if not len(J):
        return np.zeros(0), np.zeros((0, ctx.n), dtype=bool)
    scale = np.ones(J.shape[1:])
    scale[:3] /= ctx.L
    Js = J * scale * ctx.col_scale
    sigma = np.full(len(J), np.inf)
    free = np.zeros((len(J), ctx.n), dtype=bool)
    near = np.ones(len(J), dtype=bool)
    if J.shape[1] == J.shape[2]:
        # σ_min = |det| / (σ_1 ⋯ σ_{n−1}) ≥ |det| / (‖Ĵ‖_F² / (n − 1))^((n − 1)/2): most
        # rows need no SVD
        m = J.shape[2] - 1
        bound = (np.einsum("kij,kij->k", Js, Js) / max(m, 1)) ** (m / 2)
        near = np.abs(np.linalg.det(Js)) <= tol * bound
    if near.any():
        _, s, Vt = np.linalg.svd(Js[near])
        null = np.abs(Vt[:, -1])
        sigma[near] = s[:, -1]
        free[near] = (s[:, -1] <= tol)[:, None] & (null > _FREE * null.max(axis=1)[:, None])
    return sigma, free


def _distinct(ctx, Q: np.ndarray, free: np.ndarray, target: np.ndarray, N: int,
              tol: float) -> np.ndarray:
    """Which rows of ``Q`` are not the same as an earlier row of the same target
    (``target``: non-decreasing, in 0 … N − 1): every joint within ``tol`` (scaled,
    R joints modulo 2π); two rows on singular sets (``free``: the joints that move
    along them) are the same when the joints free in neither agree (points of one
    set of solutions). All targets at once, padded to the most rows of one."""
    if not len(Q):
        return np.zeros(0, dtype=bool)
    counts = np.bincount(target, minlength=N)
    pos = np.arange(len(Q)) - np.repeat(np.cumsum(counts) - counts, counts)
    K, n = int(counts.max()), Q.shape[1]
    keep = np.zeros(len(Q), dtype=bool)
    step = max(1, (1 << 21) // (K * K * n))
    for a in range(0, N, step):                           # blocks of targets
        mine = (target >= a) & (target < a + step)
        t, p = target[mine] - a, pos[mine]
        P = np.full((min(step, N - a), K, n), np.nan)
        Fr = np.zeros(P.shape, dtype=bool)
        P[t, p], Fr[t, p] = Q[mine], free[mine]
        d = P[:, :, None] - P[:, None]                    # (m, K, K, n)
        d[..., ctx.rot] = np.remainder(d[..., ctx.rot] + math.pi, _TWO_PI) - math.pi
        d = np.abs(d) / ctx.col_scale
        d[Fr[:, :, None] | Fr[:, None]] = 0.0             # free in either row
        singular = Fr.any(axis=2)
        with np.errstate(invalid="ignore"):
            same = (d.max(axis=3, initial=0.0) <= tol) & (
                singular[:, :, None] == singular[:, None])
        first = same.argmax(axis=1)                       # the first row each equals
        keep[mine] = first[t, p] == p
    return keep


def _in_range(ctx, Q: np.ndarray, free: np.ndarray, sigma: np.ndarray) -> tuple:
    """The solutions ``Q`` (of the machine without limits) within the limits of
    ``ctx``, with their ``free`` and ``sigma`` rows: each R joint at each value
    ``q + 2πk`` within its range (one when the range spans at most a turn, or the
    joint is ``free`` on a singular set, whose other values are on the same set;
    without limits in (−π, π]); rows with a joint that cannot be within its range
    dropped."""
    lo, hi = ctx.lo, ctx.hi
    slack = LIMIT_SLACK * ctx.col_scale
    Q = np.array(Q, dtype=float)
    rot = ctx.rot
    for cols, value in ((rot & np.isfinite(lo),                    # lowest value ≥ lo
                         lambda q, c: lo[c] + np.remainder(q - lo[c] + slack[c], _TWO_PI)
                         - slack[c]),
                        (rot & ~np.isfinite(lo) & np.isfinite(hi),
                         lambda q, c: hi[c] - np.remainder(hi[c] - q, _TWO_PI)),
                        (rot & ~np.isfinite(lo) & ~np.isfinite(hi),
                         lambda q, c: math.pi - np.remainder(math.pi - q, _TWO_PI))):
        if cols.any():
            Q[:, cols] = value(Q[:, cols], cols)
    span = hi - lo
    more = np.isfinite(span) & (span > _TWO_PI + slack)       # more than one turn: wraps
    for j in np.flatnonzero(rot & more):
        parts = []
        for k in range(int((span[j] + slack[j]) // _TWO_PI) + 1):
            v = Q[:, j] + k * _TWO_PI
            ok = (v <= hi[j] + slack[j]) & ((k == 0) | ~free[:, j])
            C = Q[ok].copy()
            C[:, j] = v[ok]
            parts.append((C, free[ok], sigma[ok]))
        Q, free, sigma = (np.concatenate(x) for x in zip(*parts))
    inside = ((Q >= lo - slack) & (Q <= hi + slack)).all(axis=1)
    return np.clip(Q[inside], lo, hi), free[inside], sigma[inside]


def _singular(sigma: np.ndarray, free: np.ndarray, Q: np.ndarray, joints: tuple):
    """One line when solutions (rows of ``Q``) lie on a singular set (``free``: its
    joints, called ``joints`` in the line), else None."""
    low = np.flatnonzero(free.any(axis=1))
    if not low.size:
        return None
    k = low[0]
    names = [joints[j] for j in np.flatnonzero(free[k])]
    which = names[0] + " is" if len(names) == 1 else ", ".join(names) + " are"
    sample = ", ".join(f"{x:.10g}" for x in Q[k])
    return (f"singular target (sigma_min {sigma[k]:.2g} of the scaled task Jacobian): "
            f"{which} free (infinitely many solutions), e.g. q = [{sample}]")
