"""The Levenberg–Marquardt iteration (Sugihara 2011), one target or a batch.

See :mod:`reconkin.ik` for the method; this module holds the iteration, its damping
and restarts, over a per-machine context of constants.
"""

from __future__ import annotations

import math
import threading
import warnings

import numpy as np

from ..algebra import FLOAT
from ..display import one_line
from ..errors import MachineError
from ..kinematics import chain, compose, position_of, rotation_of, vector_columns
from ..compiled_state import compiled
from ..model import MachineModel as Machine
from ..tasks import error_rows, task_error_batch
from ..transforms import numeric_links
from . import seeds as _seeds
from .constants import (_ACTIVE_SET, _BIAS, _MU0, _MU_MAX, _MU_MIN, _STALL_STEPS, _WINDOW,
                        DEFAULT_MAX_ITERATIONS, DEFAULT_RESTARTS)
from .targets import _constants, _random_q

__all__ = ["DEFAULT_MAX_ITERATIONS", "DEFAULT_RESTARTS"]


# --- the solver ----------------------------------------------------------------------
#
# One iteration evaluates the chain once: kinematics.chain from the base placement
# gives every frame in world coordinates, so ⁰Tₙ (then the tool pose) and the
# vector-method columns at the tool point (kinematics.vector_columns with
# point = the tool point) come from the same products; there is no separate fkine
# and Jacobian, and no screw transform. The damped normal equations
# (ĴᵀĴ + λI) h = Ĵᵀê are solved with NumPy (one small system per iteration for one
# target, stacked systems for a batch).

class _Context:
    """What the solver needs of one machine, computed once per machine object."""

    def __init__(self, machine: Machine) -> None:
        from ..transforms import joint_weights
        L, lo, hi, rot, col_scale, free = _constants(machine)
        self.machine, self.n, self.L = machine, machine.n, L
        self.lo, self.hi, self.rot, self.col_scale = lo, hi, rot, col_scale
        self.lo_list, self.hi_list = lo.tolist(), hi.tolist()
        self.cs = col_scale.tolist()
        self.weights = joint_weights(machine)
        base, tool = compiled(machine).frames
        self.base = None if base is None else tuple(base[:3].ravel().tolist())
        self.tool = None if tool is None else tuple(tool[:3].ravel().tolist())
        self.eye = np.eye(self.n)
        self.free_list = np.flatnonzero(free).tolist()
        self._compiled = None

    @property
    def compiled(self):
        """The compiled solver of this machine (:mod:`reconkin.ik.compiled`), loaded
        on first use, by one thread (MachineError without a C compiler, or when it
        cannot be built or loaded)."""
        if self._compiled is None:
            with _LOCK:
                if self._compiled is None:
                    from .compiled import Solver
                    self._compiled = Solver(self)
        return self._compiled

    def fkine_batch(self, Q: np.ndarray, backend: str) -> np.ndarray:
        """Tool poses (N, 4, 4) at ``Q``: the compiled solver's kinematics for
        ``"c"``, else the reference batch (neither generates code per machine)."""
        if backend == "c":
            return self.compiled.pose_jacobian(Q)[0]
        return self.machine.fkine_batch(Q, backend="reference")


#: Held while a context or a compiled solver is made (once, by one
#: thread; the others wait for it and use it).
_LOCK = threading.RLock()


def _context(machine: Machine) -> _Context:
    """The :class:`_Context` of ``machine``, kept in its compiled state
    (:func:`reconkin.compiled`), made once by one thread."""
    return compiled(machine).part("ik", lambda: _Context(machine))


def _evaluate(ctx: _Context, q: list) -> tuple:
    """``(R, p, columns)`` at ``q``: the tool's world rotation (9 floats row-major)
    and position, and the geometric Jacobian's columns ``(v, ω)`` of the tool point
    in the world frame, from one chain (see above)."""
    frames = chain(numeric_links(ctx.machine, q), FLOAT, ctx.base)
    T = frames[-1] if ctx.tool is None else compose(frames[-1], ctx.tool)
    p = position_of(T)
    return rotation_of(T), p, vector_columns(frames, ctx.weights, FLOAT, p)


def _scaled_error(ctx: _Context, R, p, Rt, pt, task: str) -> tuple:
    """``(ê, E, position residual, angle residual)``: the rows of
    :func:`reconkin.tasks.error_rows` with the position divided by L."""
    e = error_rows(R, p, Rt, pt, task)
    L = ctx.L
    dx, dy, dz = e[0], e[1], e[2]
    pos2 = dx * dx + dy * dy + dz * dz
    ang2 = 0.0
    for x in e[3:]:
        ang2 += x * x
    return ((dx / L, dy / L, dz / L) + e[3:], 0.5 * (pos2 / (L * L) + ang2),
            math.sqrt(pos2), math.sqrt(ang2))


def _scaled_columns(ctx: _Context, R, columns, task: str) -> np.ndarray:
    """The scaled task Jacobian, transposed: ``(n, rows)`` (linear rows / L, T
    columns × L; the tool-axis rows of :func:`reconkin.tasks.select_rows`)."""
    L = ctx.L
    out = []
    if task == "tool-axis":
        x0, y0, x1, y1, x2, y2 = R[0], R[1], R[3], R[4], R[6], R[7]
    for (vx, vy, vz, wx, wy, wz), s in zip(columns, ctx.cs):
        k = s / L
        if task == "pose":
            out.append((vx * k, vy * k, vz * k, wx * s, wy * s, wz * s))
        elif task == "position":
            out.append((vx * k, vy * k, vz * k))
        else:
            out.append((vx * k, vy * k, vz * k, (wx * y0 + wy * y1 + wz * y2) * s,
                        -(wx * x0 + wy * x1 + wz * x2) * s))
    return np.array(out)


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


def _gain_update(mu: float, nu: float, rho: float) -> tuple[float, float]:
    """Nielsen's update of the damping factor after an accepted step of gain
    ratio ``rho``."""
    return max(mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), _MU_MIN), 2.0


def _attempt_one(ctx: _Context, q: list, Rt: tuple, pt: tuple, task: str, tol_p: float,
                 tol_a: float, max_iterations: int, start: tuple | None = None) -> tuple:
    """One attempt from ``q`` (a list, within the limits): ``(q, success, iterations,
    position, angle, E)`` of the last accepted point (the attempt's best).
    ``start``: ``_evaluate(ctx, q)`` and the scaled task Jacobian (transposed) and
    its ``JᵀJ`` at ``q``, when they are known (a seed of the table)."""
    lo, hi, cs = ctx.lo_list, ctx.hi_list, ctx.cs
    if start is None:
        R, p, cols = _evaluate(ctx, q)
        Jt = None
    else:
        R, p, cols, Jt, A = start
    e, E, pos, ang = _scaled_error(ctx, R, p, Rt, pt, task)
    if pos <= tol_p and ang <= tol_a:
        return q, True, 0, pos, ang, E
    if Jt is None:
        Jt = _scaled_columns(ctx, R, cols, task)
        A = Jt @ Jt.T
    g = Jt @ e
    eye = ctx.eye
    mu, nu, flat, E_ref = _MU0, 2.0, 0, E
    touching = _ACTIVE_SET and any(x <= a or x >= b for x, a, b in zip(q, lo, hi))
    for it in range(1, max_iterations + 1):
        if it % _WINDOW == 0:                # slow progress: a local minimum
            if E > 0.5 * E_ref:
                return q, False, it - 1, pos, ang, E
            E_ref = E
        lam = mu * (E + _BIAS)
        h = _solve_spd(A + lam * eye, g).tolist()
        gl = g
        held = None
        if touching:                     # some joint of q at a limit
            held = [j for j, (qi, hj, a, b) in enumerate(zip(q, h, lo, hi))
                    if (qi <= a and hj < 0) or (qi >= b and hj > 0)]
            if held:                     # joints at a limit pushed outwards: held there
                Jh = Jt.copy()
                Jh[held] = 0.0
                gl = Jh @ e
                h = _solve_spd(Jh @ Jh.T + lam * eye, gl).tolist()
        raw = [qi + hj * sj for qi, hj, sj in zip(q, h, cs)]
        q_new = [min(max(x, a), b) for x, a, b in zip(raw, lo, hi)]
        R, p, cols = _evaluate(ctx, q_new)
        e_new, E_new, p_new, a_new = _scaled_error(ctx, R, p, Rt, pt, task)
        if E_new < E:
            pred = 0.0
            for hj, gj in zip(h, gl.tolist()):
                pred += hj * (lam * hj + gj)
            rho = (E - E_new) / (0.5 * pred) if pred > 0 else 1.0
            mu, nu = _gain_update(mu, nu, rho)
            flat = 0 if E_new < E * (1 - 1e-4) else flat + 1
            q, e, E, pos, ang = q_new, e_new, E_new, p_new, a_new
            # a joint clipped to a limit, or held at one
            touching = _ACTIVE_SET and (raw != q_new or bool(held))
            if pos <= tol_p and ang <= tol_a:
                return q, True, it, pos, ang, E
            Jt = _scaled_columns(ctx, R, cols, task)
            A, g = Jt @ Jt.T, Jt @ e
        else:
            flat += 1
            mu, nu = mu * nu, nu * 2.0
            if mu >= _MU_MAX:
                return q, False, it, pos, ang, E
        if flat >= _STALL_STEPS:
            return q, False, it, pos, ang, E
    return q, False, max_iterations, pos, ang, E


def _seed_start(ctx: _Context, q: list, task: str) -> tuple:
    """The evaluation at a seed that an attempt starts from: tool rotation, position,
    Jacobian columns, the scaled task Jacobian ``Jt`` (transposed) and ``JᵀJ``."""
    R, p, cols = _evaluate(ctx, q)
    Jt = _scaled_columns(ctx, R, cols, task)
    return R, p, cols, Jt, Jt @ Jt.T


def _tolerance(ctx: _Context, tol_position) -> float:
    return 1e-6 * ctx.L if tol_position is None else float(tol_position)


def _target(Tt: np.ndarray) -> tuple[tuple, tuple]:
    return tuple(Tt[:3, :3].ravel().tolist()), tuple(Tt[:3, 3].tolist())


def _seed_order(tab, scores: np.ndarray, first: bool) -> list:
    """Seed indices for the restarts: by distance, the nearest first (left out when
    ``first`` is False: it was the first attempt), each one at least
    :data:`_SEED_SPREAD` (scaled joint units, max norm) from those before it, so
    that the restarts try other configurations, not the same basin again."""
    cand = np.argpartition(-scores, _SEED_POOL)[:_SEED_POOL] if len(scores) > _SEED_POOL \
        else np.arange(len(scores))
    cand = cand[np.argsort(-scores[cand], kind="stable")]
    Qs = tab.Qs[cand]
    D = np.zeros((len(cand), len(cand)))
    for x in Qs.T:                        # max norm over the joints, one joint at a time
        np.maximum(D, np.abs(x[:, None] - x[None, :]), out=D)
    # row j as a bit set: the candidates farther than the spread from candidate j
    far = np.packbits(D > _SEED_SPREAD, axis=1, bitorder="little")
    if far.shape[1] == 8:                             # 64 candidates: one word a row
        masks = far.view("<u8")[:, 0].tolist()
    else:
        masks = [int.from_bytes(row.tobytes(), "little") for row in far]
    chosen = [0]
    left = masks[0]             # candidates far from every one chosen so far
    while left and len(chosen) <= _SEED_RESTARTS:
        j = (left & -left).bit_length() - 1              # the nearest of them
        chosen.append(j)
        left &= masks[j]
    order = cand[chosen].tolist()
    return order if first else order[1:]


_SEED_POOL = 64
_SEED_SPREAD = 1.0


#: Restarts from the next-nearest seeds of the table before the random ones
#: (spread: :func:`_seed_order`).
_SEED_RESTARTS = 20


def _solve_one(machine: Machine, Tt: np.ndarray, q0: np.ndarray | None, task: str,
               tol_position: float | None, tol_angle: float, max_iterations: int,
               restarts: int, seed, seeds: int = 0, backend: str = "reference") -> tuple:
    """One target: the first attempt from ``q0`` (None: the nearest seed of the
    table of size ``seeds``), then up to ``restarts`` from the next-nearest seeds and
    random joint values; returns q, success, iterations, position and angle
    residuals and the number of attempts. ``backend``: ``"c"`` runs each attempt in
    the compiled solver, ``"reference"`` in Python (:func:`_attempt_one`)."""
    ctx = _context(machine)
    tol_p = _tolerance(ctx, tol_position)
    Rt, pt = _target(Tt)
    compiled = ctx.compiled if backend == "c" else None
    tab = _seeds.table(machine, seeds, ctx, backend) if seeds else None
    scores = start = None
    if q0 is not None:
        q = q0 if type(q0) is list else q0.tolist()
    elif tab is not None:
        scores = tab.scores(Tt, task)
        k = int(scores.argmax())
        q = tab.q_lists[k]
        if compiled is None:
            start = tab.start(ctx, k, task, _seed_start)
    else:
        q = np.clip(np.zeros(ctx.n), ctx.lo, ctx.hi).tolist()
    q, ok, it, pos, ang, E = _run(ctx, compiled, q, start, Tt, Rt, pt, task, tol_p,
                                  tol_angle, max_iterations)
    if ok or not restarts:
        return np.array(q), ok, it, pos, ang, 1
    Qr, order = _restart_starts(ctx, tab, Tt, task, scores, q0 is not None, restarts, seed)
    iterations = it
    if compiled is not None:                 # all restarts in one call
        rq, rok, rit, rpos, rang, rE, used = compiled.restarts(Qr, Tt, task, tol_p,
                                                              tol_angle, max_iterations)
        iterations += rit
        if rok:
            return rq, True, iterations, rpos, rang, 1 + used
        if rE < E:
            q, pos, ang = rq, rpos, rang
        return np.array(q), False, iterations, pos, ang, restarts + 1
    best = (q, E, pos, ang)
    for i, qs in enumerate(Qr.tolist()):
        start = tab.start(ctx, order[i], task, _seed_start) if i < len(order) else None
        q, ok, it, pos, ang, E = _attempt_one(ctx, qs, Rt, pt, task, tol_p, tol_angle,
                                              max_iterations, start)
        iterations += it
        if ok:
            return np.array(q), True, iterations, pos, ang, i + 2
        if E < best[1]:
            best = (q, E, pos, ang)
    q, _, pos, ang = best
    return np.array(q), False, iterations, pos, ang, restarts + 1


def _run(ctx: _Context, compiled, q: list, start, Tt: np.ndarray, Rt: tuple, pt: tuple,
         task: str, tol_p: float, tol_a: float, max_iterations: int) -> tuple:
    """One attempt, in the compiled solver when it is given, else in Python."""
    if compiled is not None:
        return compiled.attempt(q, Tt, task, tol_p, tol_a, max_iterations)
    return _attempt_one(ctx, q, Rt, pt, task, tol_p, tol_a, max_iterations, start)


def _restart_starts(ctx: _Context, tab, Tt: np.ndarray, task: str, scores, given: bool,
                    restarts: int, seed) -> tuple[np.ndarray, list]:
    """The starts of the restarts of one target, in order, shape ``(restarts, n)``:
    the next-nearest seeds of the table (:func:`_seed_order`; ``given``: the first
    attempt started from the caller's q0, so the nearest seed comes first), then
    random joint values (``seed``); and the seed indices of the first rows."""
    order: list = []
    if tab is not None:
        if scores is None:
            scores = tab.scores(Tt, task)
        order = _seed_order(tab, scores, given)[:restarts]
    Q = np.empty((restarts, ctx.n))
    Q[:len(order)] = tab.Q[order] if order else 0.0
    if restarts > len(order):
        rng = np.random.default_rng(seed)
        Q[len(order):] = _random_q(rng, restarts - len(order), ctx.lo, ctx.hi, ctx.rot,
                                   ctx.L)
    return Q, order


def _batch_backend(ctx: _Context, backend: str) -> str:
    """``"auto"``: ``"c"`` (the compiled solver) when a C compiler is found and the
    solver for the machine's number of joints can be built and loaded; ``"reference"``
    (nothing to generate or compile, no SymPy) without a compiler, and when the
    solver cannot be had (the compiler fails, the cache cannot be written, too many
    joints), said in one warning line once per number of joints and process, and
    not tried again in the process."""
    if backend != "auto":
        return backend
    from .compiled import available
    if not available():
        return "reference"
    if ctx.n in _NO_SOLVER:
        return "reference"
    try:
        ctx.compiled
    except MachineError as exc:
        with _LOCK:
            if ctx.n not in _NO_SOLVER:
                _NO_SOLVER.add(ctx.n)
                warnings.warn(f"reconkin: no compiled solver for {ctx.n} joints "
                              f"({one_line(str(exc), 200)}); the Python iteration solves "
                              f"instead", RuntimeWarning, stacklevel=3)
        return "reference"
    return "c"


#: Numbers of joints whose compiled solver could not be built or loaded in this
#: process (:func:`_batch_backend`).
_NO_SOLVER: set = set()


#: Below this many unsolved rows, a batch attempt finishes them one by one (the
#: scalar iteration costs less than NumPy's per-call overhead on tiny arrays).
_SCALAR_TAIL = 8


def _attempt_batch(ctx: _Context, Tt: np.ndarray, targets: list, Q: np.ndarray, task: str,
                   tol_p: float, tol_a: float, max_iterations: int, backend: str) -> tuple:
    """One attempt for every row of ``Q`` (within the limits), vectorised: returns
    q, success, iterations, position, angle and E arrays (the last accepted point).
    With ``backend="c"``, the compiled solver runs the scalar iteration on each row."""
    if backend == "c":
        return ctx.compiled.attempts(Tt, Q, task, tol_p, tol_a, max_iterations)
    from ..toolpoint import tool_pose_jacobian
    N, n = Q.shape
    L, lo, hi, cs = ctx.L, ctx.lo, ctx.hi, ctx.col_scale
    machine = ctx.machine

    def evaluate(Qa, Tta):
        T, J = tool_pose_jacobian(machine, Qa, task, backend)
        e = task_error_batch(T, Tta, task)
        dp2 = (e[:, :3] ** 2).sum(axis=1)
        a2 = (e[:, 3:] ** 2).sum(axis=1)
        e[:, :3] /= L
        J[:, :3, :] /= L
        J *= cs
        return e, J, 0.5 * (dp2 / (L * L) + a2), np.sqrt(dp2), np.sqrt(a2)

    q = Q.copy()
    e, J, E, pos, ang = evaluate(q, Tt)
    its = np.zeros(N, dtype=int)
    success = (pos <= tol_p) & (ang <= tol_a)
    active = np.flatnonzero(~success)
    mu, nu = np.full(N, _MU0), np.full(N, 2.0)
    flat = np.zeros(N, dtype=int)
    E_ref = E.copy()
    for it in range(1, max_iterations + 1):
        if it % _WINDOW == 0:
            slow = E[active] > 0.5 * E_ref[active]
            active = active[~slow]
            E_ref[active] = E[active]
        if active.size <= _SCALAR_TAIL:
            break
        Ja, ea = J[active], e[active]
        JT = np.swapaxes(Ja, 1, 2)
        lam = mu[active] * (E[active] + _BIAS)
        g = np.einsum("krn,kr->kn", Ja, ea)
        A = JT @ Ja
        A.reshape(len(A), -1)[:, ::n + 1] += lam[:, None]          # + λI, in place
        h = _solve_spd(A, g)
        qa = q[active]
        if _ACTIVE_SET:                # joints at a limit pushed outwards: held there
            held = ((qa <= lo) & (h < 0)) | ((qa >= hi) & (h > 0))
            rows = np.flatnonzero(held.any(axis=1))
            if rows.size:
                Jh = Ja[rows] * ~held[rows][:, None, :]
                gh = np.einsum("krn,kr->kn", Jh, ea[rows])
                Ah = np.swapaxes(Jh, 1, 2) @ Jh
                Ah.reshape(len(Ah), -1)[:, ::n + 1] += lam[rows, None]
                g[rows], h[rows] = gh, _solve_spd(Ah, gh)
        q_new = np.clip(qa + h * cs, lo, hi)
        e_new, J_new, E_new, p_new, a_new = evaluate(q_new, Tt[active])
        its[active] = it
        better = E_new < E[active]
        pred = 0.5 * (h * (lam[:, None] * h + g)).sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = np.where(pred > 0, (E[active] - E_new) / pred, 1.0)
        factor = np.maximum(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
        mu_a, nu_a = mu[active], nu[active]
        mu[active] = np.where(better, np.maximum(mu_a * factor, _MU_MIN), mu_a * nu_a)
        nu[active] = np.where(better, 2.0, nu_a * 2.0)
        flat[active] = np.where(better & (E_new < E[active] * (1 - 1e-4)), 0,
                                flat[active] + 1)
        acc = active[better]
        if acc.size:
            q[acc], e[acc], J[acc] = q_new[better], e_new[better], J_new[better]
            E[acc], pos[acc], ang[acc] = E_new[better], p_new[better], a_new[better]
            success[acc] = (pos[acc] <= tol_p) & (ang[acc] <= tol_a)
        keep = ~success[active] & (flat[active] < _STALL_STEPS) & (mu[active] < _MU_MAX)
        active = active[keep]
        if not active.size:
            break
    else:
        active = active[:0]
    for k in active:                  # the few left: scalar iterations, same rule
        left = max_iterations - int(its[k])
        Rt, pt = targets[k]
        qk, ok, it, pk, ak, Ek = _attempt_one(ctx, q[k].tolist(), Rt, pt, task, tol_p,
                                              tol_a, max(left, 1))
        q[k], success[k], its[k], pos[k], ang[k], E[k] = qk, ok, its[k] + it, pk, ak, Ek
    return q, success, its, pos, ang, E


class _Targets:
    """``_target`` of each row of ``Tt``, converted on first use (the scalar tail
    needs few)."""

    def __init__(self, Tt: np.ndarray, rows: np.ndarray | None = None) -> None:
        self.Tt, self.rows = Tt, rows

    def __getitem__(self, k):
        return _target(self.Tt[k if self.rows is None else self.rows[k]])

    def subset(self, rows: np.ndarray) -> "_Targets":
        return _Targets(self.Tt, rows if self.rows is None else self.rows[rows])


def _solve(machine: Machine, Tt: np.ndarray, Q0: np.ndarray | None, task: str,
           tol_position: float | None, tol_angle: float, max_iterations: int,
           restarts: int, seed, backend: str, seeds: int = 0) -> tuple:
    """N targets: a vectorised first attempt from ``Q0`` (None: each target's
    nearest seed of the table of size ``seeds``), then the restarts as smaller
    batches of the rows not yet solved, from the next-nearest seeds, then random
    joint values. Returns q, success, iterations, position and angle residuals, and
    the attempts of each row."""
    ctx = _context(machine)
    tol_p = _tolerance(ctx, tol_position)
    rng = np.random.default_rng(seed)
    targets = _Targets(Tt)
    tab = _seeds.table(machine, seeds, ctx, backend) if seeds else None
    start = None                 # the seed of each row's first attempt
    if Q0 is None:
        if tab is not None:
            start = tab.nearest_batch(Tt, task, 1, _seeds.BATCH_FIRST)[:, 0]
            Q0 = tab.Q[start]
        else:
            Q0 = np.broadcast_to(np.clip(np.zeros(ctx.n), ctx.lo, ctx.hi), (len(Tt), ctx.n))
    q, success, its, pos, ang, E = _attempt_batch(ctx, Tt, targets, np.array(Q0, dtype=float),
                                                  task, tol_p, tol_angle, max_iterations,
                                                  backend)
    attempts = np.ones(len(Tt), dtype=int)
    near = None
    for attempt in range(restarts):
        rows = np.flatnonzero(~success)
        if not rows.size:
            break
        if tab is not None and attempt < _SEED_RESTARTS:
            # the attempt-th nearest seed of each row, the first attempt's left out;
            # the nearest seeds of the rows left after the first attempt, found once
            if near is None:
                count = min(restarts, _SEED_RESTARTS) + 1
                near = np.zeros((len(Tt), count), dtype=np.intp)
                idx = tab.nearest_batch(Tt[rows], task, count)
                if start is not None:
                    other = np.argsort(idx == start[rows, None], axis=1, kind="stable")
                    idx = np.take_along_axis(idx, other, 1)
                near[rows] = idx
            Qr = tab.Q[near[rows, attempt]]
        else:
            Qr = _random_q(rng, rows.size, ctx.lo, ctx.hi, ctx.rot, ctx.L)
        r = _attempt_batch(ctx, Tt[rows], targets.subset(rows), Qr, task, tol_p,
                           tol_angle, max_iterations, backend)
        its[rows] += r[2]
        attempts[rows] += 1
        take = r[1] | (r[5] < E[rows])          # solved, or the best so far
        sel = rows[take]
        q[sel], success[sel], pos[sel], ang[sel], E[sel] = (r[0][take], r[1][take],
                                                            r[3][take], r[4][take],
                                                            r[5][take])
    return q, success, its, pos, ang, attempts
