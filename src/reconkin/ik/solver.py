"""The inverse kinematics of one target or a batch: first attempts and restarts.

See :mod:`reconkin.ik` for the method; the iteration of each attempt is
:mod:`reconkin.ik.iteration` (in Python) or the compiled solver
(:mod:`reconkin.ik.compiled`); this module holds the starts of the attempts (the seed
table, the restarts) over a per-machine context of constants.
"""

from __future__ import annotations

import threading
import warnings

import numpy as np

from ..support.display import one_line
from ..errors import BuildError, MachineError
from ..compiled_state import compiled, on_forget
from ..model import MachineModel as Machine
from ..tasks import Task, task_of
from . import seeds as _seeds
from .constants import DEFAULT_MAX_ITERATIONS, DEFAULT_RESTARTS
from .iteration import attempts, evaluator
from .targets import _random_q, solver_constants

__all__ = ["DEFAULT_MAX_ITERATIONS", "DEFAULT_RESTARTS"]


class _Context:
    """What the solver needs of one machine, computed once and kept in its compiled
    state (:func:`context`)."""

    def __init__(self, machine: Machine) -> None:
        from ..transforms import joint_weights
        L, lo, hi, rot, col_scale, free = solver_constants(machine)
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


def context(machine: Machine) -> _Context:
    """The :class:`_Context` of ``machine``, kept in its compiled state
    (:func:`reconkin.compiled`), made once by one thread."""
    return compiled(machine).part("ik", lambda: _Context(machine))


def _tolerance(ctx: _Context, tol_position) -> float:
    return 1e-6 * ctx.L if tol_position is None else float(tol_position)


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
    the compiled solver, ``"reference"`` the Python iteration with N = 1."""
    ctx = context(machine)
    t = task_of(task)
    tol_p = _tolerance(ctx, tol_position)
    compiled = ctx.compiled if backend == "c" else None
    tab = _seeds.table(machine, seeds, ctx, backend) if seeds else None
    scores = None
    if q0 is not None:
        q = q0 if type(q0) is list else q0.tolist()
    elif tab is not None:
        scores = tab.scores(Tt, t)
        q = tab.q_lists[int(scores.argmax())]
    else:
        q = np.clip(np.zeros(ctx.n), ctx.lo, ctx.hi).tolist()
    if compiled is not None:
        q, ok, it, pos, ang, E = compiled.attempt(q, Tt, t.name, tol_p, tol_angle,
                                                  max_iterations)
    else:
        q, ok, it, pos, ang, E = _attempt(ctx, Tt, q, t, tol_p, tol_angle, max_iterations)
    if ok or not restarts:
        return np.array(q), ok, it, pos, ang, 1
    Qr = _restart_starts(ctx, tab, Tt, t, scores, q0 is not None, restarts, seed)
    iterations = it
    if compiled is not None:                 # all restarts in one call
        rq, rok, rit, rpos, rang, rE, used = compiled.restarts(Qr, Tt, t.name, tol_p,
                                                              tol_angle, max_iterations)
        iterations += rit
        if rok:
            return rq, True, iterations, rpos, rang, 1 + used
        if rE < E:
            q, pos, ang = rq, rpos, rang
        return np.array(q), False, iterations, pos, ang, restarts + 1
    best = (q, E, pos, ang)
    for i, qs in enumerate(Qr):
        q, ok, it, pos, ang, E = _attempt(ctx, Tt, qs, t, tol_p, tol_angle, max_iterations)
        iterations += it
        if ok:
            return np.array(q), True, iterations, pos, ang, i + 2
        if E < best[1]:
            best = (q, E, pos, ang)
    q, _, pos, ang = best
    return np.array(q), False, iterations, pos, ang, restarts + 1


def _attempt(ctx: _Context, Tt: np.ndarray, q, task: Task, tol_p: float, tol_a: float,
             max_iterations: int) -> tuple:
    """One attempt of the Python iteration at one target, from ``q``: ``(q, success,
    iterations, position, angle, E)``."""
    r = _attempts(ctx, Tt[None], np.array([q], dtype=float), task, tol_p, tol_a,
                  max_iterations, "reference")
    return r[0][0], bool(r[1][0]), int(r[2][0]), float(r[3][0]), float(r[4][0]), \
        float(r[5][0])


def _attempts(ctx: _Context, Tt: np.ndarray, Q: np.ndarray, task: Task, tol_p: float,
              tol_a: float, max_iterations: int, backend: str) -> tuple:
    """One attempt per row of ``Q`` at the targets ``Tt`` (:func:`.iteration.attempts`):
    in the compiled solver for ``backend="c"``, else in Python with the poses and
    Jacobians of that backend's batch kernels."""
    if backend == "c":
        return ctx.compiled.attempts(Tt, Q, task.name, tol_p, tol_a, max_iterations)
    from ..toolpoint import tool_pose_jacobian

    def batch(Qa: np.ndarray) -> tuple:
        return tool_pose_jacobian(ctx.machine, Qa, task.name, backend)
    return attempts(ctx, Q, task, tol_p, tol_a, max_iterations,
                    evaluator(ctx, task, Tt, batch))


def _restart_starts(ctx: _Context, tab, Tt: np.ndarray, task: Task, scores, given: bool,
                    restarts: int, seed) -> np.ndarray:
    """The starts of the restarts of one target, in order, shape ``(restarts, n)``:
    the next-nearest seeds of the table (:func:`_seed_order`; ``given``: the first
    attempt started from the caller's q0, so the nearest seed comes first), then
    random joint values (``seed``)."""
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
    return Q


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
    except (BuildError, MachineError) as exc:   # no build, or too many joints
        with _LOCK:
            if ctx.n not in _NO_SOLVER:
                _NO_SOLVER.add(ctx.n)
                warnings.warn(f"reconkin: no compiled solver for {ctx.n} joints "
                              f"({one_line(str(exc), 200)}); the Python iteration solves "
                              f"instead", RuntimeWarning, stacklevel=3)
        return "reference"
    return "c"


#: Numbers of joints whose compiled solver could not be built or loaded in this
#: process (:func:`_batch_backend`); forgotten with the compiled states
#: (:func:`reconkin.kernels.clear_cache`).
_NO_SOLVER: set = set()
on_forget(_NO_SOLVER.clear)


def _solve(machine: Machine, Tt: np.ndarray, Q0: np.ndarray | None, task: str,
           tol_position: float | None, tol_angle: float, max_iterations: int,
           restarts: int, seed, backend: str, seeds: int = 0) -> tuple:
    """N targets: a vectorised first attempt from ``Q0`` (None: each target's
    nearest seed of the table of size ``seeds``), then the restarts as smaller
    batches of the rows not yet solved, from the next-nearest seeds, then random
    joint values. Returns q, success, iterations, position and angle residuals, and
    the attempts of each row."""
    ctx = context(machine)
    task = task_of(task)
    tol_p = _tolerance(ctx, tol_position)
    rng = np.random.default_rng(seed)
    tab = _seeds.table(machine, seeds, ctx, backend) if seeds else None
    start = None                 # the seed of each row's first attempt
    if Q0 is None:
        if tab is not None:
            start = tab.nearest_batch(Tt, task, 1, _seeds.BATCH_FIRST)[:, 0]
            Q0 = tab.Q[start]
        else:
            Q0 = np.broadcast_to(np.clip(np.zeros(ctx.n), ctx.lo, ctx.hi), (len(Tt), ctx.n))
    q, success, its, pos, ang, E = _attempts(ctx, Tt, np.array(Q0, dtype=float), task,
                                             tol_p, tol_angle, max_iterations, backend)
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
        r = _attempts(ctx, Tt[rows], Qr, task, tol_p, tol_angle, max_iterations, backend)
        its[rows] += r[2]
        attempts[rows] += 1
        take = r[1] | (r[5] < E[rows])          # solved, or the best so far
        sel = rows[take]
        q[sel], success[sel], pos[sel], ang[sel], E[sel] = (r[0][take], r[1][take],
                                                            r[3][take], r[4][take],
                                                            r[5][take])
    return q, success, its, pos, ang, attempts
