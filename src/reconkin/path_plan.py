"""The global plan of :func:`reconkin.path.follow`: every branch tracked, the best
sequence chosen over the whole path.

The *nodes* of a pose are its distinct solutions (:func:`nodes`): those of the first
pose are found from many starts of the seed table (its nearest seeds and a spread of
the table), converged, within the limits and de-duplicated (R joints compared modulo
2π; an R joint whose range is wider than a turn gives each ``q + 2πk`` within it as a
start of its own); each is then tracked along the path by the warm-started local
solver, all branches at once (one :func:`reconkin.ik.ikine_batch` a pose); a
branch that fails is re-seeded from the table, and a new branch found so is tracked
back along the path too. :func:`plan` chooses one node a pose
by dynamic programming between consecutive poses: a step within the jump thresholds
costs the weighted joint motion (T joints in units of the machine's characteristic
length), plus a small cost near a joint limit and near a singularity; a step above
the thresholds (a reconfiguration) costs :data:`RECONFIGURATION_COST`, so the fewest
are made. Of sequences that cost the same, the one that starts nearest to q = 0 is
taken, then the lower node index (the nodes are in a fixed order).
"""

from __future__ import annotations

import numbers

import numpy as np

from .errors import MachineError
from .ik import closed_form, ikine, ikine_batch
from .ik.seeds import DEFAULT_SEEDS, table
from .ik.solver import context
from .ik.targets import solver_constants
from .model import MachineModel as Machine, real_numbers
from .tasks import task_error_batch, task_of

__all__ = ["follow_global", "nodes", "plan", "RECONFIGURATION_COST", "FIRST_STARTS",
           "MAX_BRANCHES"]

#: Cost of one step above the jump thresholds (joint motion costs about 1 a radian).
RECONFIGURATION_COST = 1e6
#: Starts of the first pose: this many nearest seeds, and as many spread over the table.
FIRST_STARTS = 64
#: Candidates whose singular values are computed at once.
_CHUNK = 4096
#: Cost per scaled joint unit of the first pose's |q|: of sequences that cost the
#: same, the one starting nearest to q = 0 (e.g. C = 20° rather than -340°).
TIE_WEIGHT = 1e-4
#: Most distinct solutions of the first pose kept (before their wraps): a 6R arm has at
#: most 16; a task with fewer dimensions than joints has infinitely many, of which
#: the first found (from the starts nearest to the target and spread over the table,
#: in turn) are kept.
MAX_BRANCHES = 16
#: The defaults of :func:`plan`: the band near a limit (scaled joint units) and near a
#: singularity, and the most each costs a node.
LIMIT_BAND, LIMIT_WEIGHT, SINGULAR_BAND, SINGULAR_WEIGHT = 0.05, 1e-3, 0.05, 1e-3
#: Most nodes a pose keeps from the closed form, wraps included (those nearest to the
#: start first).
MAX_NODES = 64
#: Two solutions are the same when every joint differs by less than this (rad, or
#: length unit × L), R joints modulo 2π.
SAME_TOL = 1e-5


def _distinct(Q: np.ndarray, rot: np.ndarray, scale: np.ndarray, wrap: bool) -> np.ndarray:
    """The rows of ``Q`` without repeats (the first of each kept), R joints compared
    modulo 2π when ``wrap``."""
    d = np.abs(Q[:, None, :] - Q[None, :, :])
    if wrap:
        d = np.where(rot, np.abs(np.mod(d + np.pi, 2 * np.pi) - np.pi), d)
    same = (d / scale < SAME_TOL).all(axis=2)
    return Q[~np.tril(same, -1).any(axis=1)]


def _wraps(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray, rot: np.ndarray,
           centre: np.ndarray) -> np.ndarray:
    """Each row of ``Q`` with every ``q + 2πk`` of its R joints within finite limits
    more than a turn apart; R joints without limits within π of ``centre``."""
    free = rot & ~(np.isfinite(lo) & np.isfinite(hi))
    Q = np.where(free, centre + np.mod(Q - centre + np.pi, 2 * np.pi) - np.pi, Q)
    out = [q for q in Q]
    for i in np.flatnonzero(rot & ~free & (hi - lo > 2 * np.pi)):
        more = []
        for q in out:
            for k in range(int(np.ceil((lo[i] - q[i]) / (2 * np.pi))),
                           int(np.floor((hi[i] - q[i]) / (2 * np.pi))) + 1):
                if k:
                    more.append(q.copy())
                    more[-1][i] += 2 * np.pi * k
        out += more
    return np.array(out).reshape(-1, Q.shape[1])


def _first(machine: Machine, T0: np.ndarray, task: str, q0, options: dict,
           misses: dict) -> np.ndarray:
    """The distinct solutions of the first pose (see the module docstring); with
    ``q0``, the solution from ``q0`` first; none: the best attempt in ``misses[0]``."""
    ctx = context(machine)
    tab = table(machine, DEFAULT_SEEDS, ctx)
    near = tab.nearest_batch(T0[None], task_of(task), FIRST_STARTS)[0]
    spread = np.linspace(0, tab.K - 1, FIRST_STARTS).astype(int)
    order = np.stack([near, spread], axis=1).ravel()          # nearest and spread, in turn
    starts = tab.Q[order[np.sort(np.unique(order, return_index=True)[1])]]
    if q0 is not None:
        starts = np.vstack([np.asarray(q0, dtype=float)[None], starts])
    r = ikine_batch(machine, np.broadcast_to(T0, (len(starts), 4, 4)), q0=starts,
                    task=task, restarts=0, wrap=False, **options)
    found = r.q[r.success]
    if not len(found):
        s = ikine(machine, T0, q0=q0, task=task, wrap=False, method="numeric", **options)
        found = s.q[None] if s.success else found
        if not s.success:
            misses[0] = s.q
    _, lo, hi, rot, scale, _ = solver_constants(machine)
    centre = np.zeros(machine.n) if q0 is None else np.asarray(q0, dtype=float)
    return _wraps(_distinct(found, rot, scale, True)[:MAX_BRANCHES], lo, hi, rot, centre)


def _warm(machine: Machine, T: np.ndarray, Q: np.ndarray, task: str,
          options: dict) -> tuple[np.ndarray, np.ndarray]:
    """Each row of ``Q`` solved for ``T`` from itself, no restart: ``(q, success)``."""
    if not len(Q):
        return Q.copy(), np.zeros(0, dtype=bool)
    r = ikine_batch(machine, np.broadcast_to(T, (len(Q), 4, 4)), q0=Q, task=task,
                    restarts=0, wrap=False, **options)
    return r.q, r.success


def _new(Q: np.ndarray, known: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Which rows of ``Q`` are none of the rows of ``known``."""
    if not len(known):
        return np.ones(len(Q), dtype=bool)
    d = np.abs(Q[:, None, :] - known[None, :, :]) / scale
    return ~(d < SAME_TOL).all(axis=2).any(axis=1)


def _backwards(machine: Machine, poses: np.ndarray, out: list, k: int, Q: np.ndarray,
               task: str, threshold: np.ndarray, options: dict) -> None:
    """Track the branches ``Q`` that appear at pose ``k`` back along the path, adding
    them to the nodes ``out`` of the earlier poses while they are continuous and new."""
    scale = solver_constants(machine)[4]
    for j in range(k - 1, -1, -1):
        q, ok = _warm(machine, poses[j], Q, task, options)
        ok &= (np.abs(q - Q) <= threshold).all(axis=1)
        ok &= _new(q, out[j], scale)
        if not ok.any():
            return
        Q = _distinct(q[ok], np.zeros(len(scale), dtype=bool), scale, False)
        out[j] = np.vstack([out[j], Q])


def nodes(machine: Machine, poses: np.ndarray, task: str, threshold: np.ndarray, *,
          q0=None, options=None, progress=None, misses: dict | None = None
          ) -> list[np.ndarray]:
    """The candidate configurations of each pose by branch tracking: a list of N
    arrays (k_i, n), k_i ≥ 0 (0: no branch reaches pose i).

    A branch that fails is re-seeded; when that gives a branch not continuous with
    the one it came from, the new branch is also tracked back along the path (so the
    plan may take it earlier, where the change costs least).

    Parameters
    ----------
    machine : Machine
    poses : ndarray, shape (N, 4, 4)
    task : str
    threshold : ndarray, shape (n,)
        The largest step of each joint that is no jump.
    q0 : array_like, optional
        One more start of the first pose.
    options : dict, optional
        Passed to :func:`reconkin.ik.ikine_batch` (tolerances, iterations, seed,
        backend); ``restarts`` is used for a branch that fails.
    progress : callable, optional
        Called once per pose.
    misses : dict, optional
        Receives, for each pose that no branch reaches, the solver's best attempt
        (pose index → q).
    """
    options = dict(options or {})
    misses = {} if misses is None else misses
    restarts = options.pop("restarts", None)
    again = {} if restarts is None else {"restarts": restarts}
    scale = solver_constants(machine)[4]
    plain = np.zeros(machine.n, dtype=bool)
    out = [_first(machine, poses[0], task, q0, options, misses)]
    if progress is not None:
        progress()
    for k in range(1, len(poses)):
        Q = out[k - 1]
        new, ok = _warm(machine, poses[k], Q, task, options)
        fresh = []
        for i in np.flatnonzero(~ok):                # re-seeded from the table
            s = ikine(machine, poses[k], q0=Q[i], task=task, wrap=False, method="numeric",
                      **options, **again)
            new[i], ok[i] = s.q, s.success
            if s.success and (np.abs(s.q - Q[i]) > threshold).any():
                fresh.append(s.q)
        if not ok.any():
            s = ikine(machine, poses[k], task=task, wrap=False, method="numeric",
                      **options, **again)
            new, ok = s.q[None], np.array([s.success])
            fresh = [s.q] if s.success else []
            if not s.success:
                misses[k] = s.q
        out.append(_distinct(new[ok], plain, scale, False))
        if fresh:
            _backwards(machine, poses, out, k, np.array(fresh), task, threshold, options)
        if progress is not None:
            progress()
    return out


def _place(Q: np.ndarray, ok: np.ndarray, lo, hi, rot, centre, slack
           ) -> tuple[np.ndarray, np.ndarray]:
    """The candidates ``Q`` (N, K, n) within the limits, with the wraps of the R
    joints whose range spans more than a turn (each value ``q + 2πk`` in the range);
    R joints without limits within π of ``centre``: ``(Q, ok)`` (N, K', n)."""
    two_pi = 2 * np.pi
    for j in np.flatnonzero(rot):
        if not (np.isfinite(lo[j]) and np.isfinite(hi[j])):
            Q[..., j] = centre[j] + np.mod(Q[..., j] - centre[j] + np.pi, two_pi) - np.pi
            continue
        base = lo[j] + np.mod(Q[..., j] - lo[j] + slack[j], two_pi) - slack[j]
        turns = int((hi[j] - lo[j] + slack[j]) // two_pi)
        if not turns:
            Q[..., j] = base
            continue
        parts, oks = [], []
        for k in range(turns + 1):
            C = Q.copy()
            C[..., j] = base + k * two_pi
            parts.append(C)
            oks.append(ok & (C[..., j] <= hi[j] + slack[j]))
        Q, ok = _compact(np.concatenate(parts, axis=1), np.concatenate(oks, axis=1))
    ok = ok & ((Q >= lo - slack) & (Q <= hi + slack)).all(axis=2)
    return np.clip(Q, lo, hi), ok


def _closed_nodes(machine: Machine, cf, poses: np.ndarray, task: str, q0, options: dict,
                  misses: dict) -> tuple[np.ndarray, np.ndarray]:
    """The nodes (N, K, n) of every pose, NaN-padded, and which are nodes (N, K),
    from the closed form (:mod:`reconkin.ik.closed_form`):
    every solution, verified by the forward kinematics, within the limits with its
    wraps, without repeats, at most :data:`MAX_NODES` a pose (those nearest to the
    start first). Where a joint is free (the wrist's joint 4 on its singularity, a
    five-axis machine's first rotary axis at the pole) the samples take that joint
    from each node of the nearest poses before and after where it is not free, so
    the plan may hold it or turn it there."""
    L, lo, hi, rot, scale, _ = solver_constants(machine)
    Q, ok, free = closed_form.solve(machine, cf, poses)
    N, K, n = Q.shape
    if free.any() and not free.all():
        Q, ok = _free_samples(machine, cf, poses, Q, ok, free)
        K = Q.shape[1]
    tol_p = options["tol_position"] or 1e-6 * L
    rows = np.flatnonzero(ok.ravel())
    F = machine.fkine_batch(Q.reshape(-1, n)[rows], backend="auto")
    e = task_error_batch(F, poses[rows // K], task)
    k = task_of(task).lengths
    ok.ravel()[rows] = ((np.linalg.norm(e[:, :k], axis=1) <= tol_p)
                        & (np.linalg.norm(e[:, k:], axis=1) <= options["tol_angle"]))
    centre = np.zeros(n) if q0 is None else q0
    Q, ok = _compact(Q, ok)
    Q, ok = _place(Q, ok, lo, hi, rot, centre, 1e-9 * scale)
    Q, ok = _compact(Q, ok)
    d = np.abs(Q[:, :, None] - Q[:, None]) / scale                 # repeats
    same = (d < SAME_TOL).all(axis=3) & ok[:, :, None] & ok[:, None]
    ok &= ~np.tril(same, -1).any(axis=2)
    dist = np.where(ok, (np.abs(Q - centre) / scale).sum(axis=2), np.inf)
    order = np.argsort(dist, axis=1, kind="stable")[:, :MAX_NODES]
    Q = np.take_along_axis(Q, order[..., None], axis=1)
    ok = np.take_along_axis(ok, order, axis=1)
    lost = np.flatnonzero(~ok.any(axis=1))             # the solver's best attempts
    if len(lost):
        best = ikine_batch(machine, poses[lost], task=task, wrap=False,
                           **dict(options, restarts=0)).q
        misses.update(zip(lost.tolist(), best))
    return np.where(ok[..., None], Q, np.nan), ok


def _compact(Q: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The candidates that are ``ok`` first in each row, the others dropped from the
    end: (N, K', n) with K' the most a row has."""
    order = np.argsort(~ok, axis=1, kind="stable")
    K = max(int(ok.sum(axis=1).max(initial=0)), 1)
    order = order[:, :K]
    return (np.take_along_axis(Q, order[..., None], axis=1),
            np.take_along_axis(ok, order, axis=1))


def _free_samples(machine: Machine, cf, poses, Q, ok, free):
    """The candidates with those of the free poses replaced by samples whose free
    joint comes from the nodes of the nearest poses on each side where it is not."""
    N, K, n = Q.shape
    fixed = np.flatnonzero(~free)
    idx = np.flatnonzero(free)
    at = np.searchsorted(fixed, idx)
    sides = [fixed[np.maximum(at - 1, 0)], fixed[np.minimum(at, len(fixed) - 1)]]
    hints = np.concatenate([Q[s] for s in sides], axis=1)        # (F, 2K, n)
    hint_ok = np.concatenate([ok[s] for s in sides], axis=1)
    F = len(idx)
    Tt = np.repeat(poses[idx], 2 * K, axis=0)
    Qf, okf, _ = closed_form.solve(machine, cf, Tt, hint=hints.reshape(-1, n))
    Qf = Qf.reshape(F, 2 * K * K, n)
    okf = (okf & hint_ok.reshape(-1)[:, None]).reshape(F, 2 * K * K)
    Qn = np.full((N, 2 * K * K, n), np.nan)
    okn = np.zeros((N, 2 * K * K), dtype=bool)
    Qn[:, :K], okn[:, :K] = Q, ok
    Qn[idx], okn[idx] = Qf, okf
    return np.nan_to_num(Qn), okn


def _node_costs(machine: Machine, P: np.ndarray, valid: np.ndarray, task: str,
                limit_band: float, limit_weight: float, singular_band: float,
                singular_weight: float) -> np.ndarray:
    """Per node of ``P`` (N, K, n) (``valid`` (N, K); the others cost ∞): the small
    cost of being within ``limit_band`` of a limit (scaled joint units) and within
    ``singular_band`` of a singularity: of the geometric mean of the singular values
    of the scaled task Jacobian, ``|det Ĵ|^(1/r)`` (``det(Ĵ Ĵᵀ)^(1/2r)`` when Ĵ is not
    square; r rows; 0 exactly where σ_min is; one determinant a node, not a
    decomposition)."""
    from .singularity.measures import scaled_task_jacobians
    _, lo, hi, _, scale, _ = solver_constants(machine)
    flat = P[valid]
    margin = np.minimum(flat - lo, hi - flat) / scale
    cost = limit_weight * np.clip(1 - margin / limit_band, 0, None).sum(axis=1)
    if singular_weight and len(flat):
        mean = np.empty(len(flat))
        for i in range(0, len(flat), _CHUNK):       # in chunks: the Jacobians are large
            with np.errstate(over="ignore", invalid="ignore"):
                J = scaled_task_jacobians(machine, flat[i:i + _CHUNK], task,
                                          backend="reference")
                if J.shape[1] == J.shape[2]:
                    power, det = 1 / J.shape[1], np.abs(np.linalg.det(J))
                else:
                    power, det = 0.5 / J.shape[1], np.abs(np.linalg.det(
                        J @ np.swapaxes(J, 1, 2)))
            mean[i:i + _CHUNK] = np.nan_to_num(det ** power)
        cost = cost + singular_weight * np.clip(1 - mean / singular_band, 0, None)
    out = np.full(valid.shape, np.inf)
    out[valid] = cost
    return out


def _padded(Qs: list, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The node lists ``Qs`` as one array (N, K, n), NaN-padded, and which are nodes."""
    sizes = np.array([len(Q) for Q in Qs], dtype=int)
    K = max(int(sizes.max(initial=0)), 1)
    P = np.full((len(Qs), K, n), np.nan)
    valid = np.arange(K) < sizes[:, None]
    if len(Qs):
        P[valid] = np.vstack([np.asarray(Q, dtype=float).reshape(-1, n) for Q in Qs])
    return P, valid


def plan(machine: Machine, Ts: np.ndarray, Qs: list[np.ndarray], task: str,
         threshold: np.ndarray, *, start: int | None = None, misses: dict | None = None,
         limit_band: float = LIMIT_BAND, limit_weight: float = LIMIT_WEIGHT,
         singular_band: float = SINGULAR_BAND, singular_weight: float = SINGULAR_WEIGHT
         ) -> tuple[np.ndarray, np.ndarray]:
    """The sequence of nodes with the least cost (see the module docstring):
    ``(q (N, n), found (N,))``, ``found`` False where the pose had no node.

    Parameters
    ----------
    machine : Machine
    Ts : ndarray, shape (N, 4, 4)
    Qs : list of ndarray (k_i, n)
        The nodes (:func:`nodes`); a pose without any gets its entry of ``misses``
        (the solver's best attempt), else the previous pose's values.
    task : str
    threshold : ndarray, shape (n,)
        The largest step of each joint that is no jump.
    start : int, optional
        The node of the first pose to start at (default: the one the plan prefers).
    misses : dict, optional
        The best attempts at the poses without nodes, as :func:`nodes` gives them.
    limit_band, limit_weight : float, default 0.05, 1e-3
        A node whose joint is within ``limit_band`` (rad, T joints in units of the
        characteristic length) of a limit costs up to ``limit_weight`` more.
    singular_band, singular_weight : float, default 0.05, 1e-3
        The same for the geometric mean of the singular values of the scaled task
        Jacobian below ``singular_band`` (:func:`_node_costs`).
    """
    P, valid = _padded(list(Qs), machine.n)
    return _plan(machine, P, valid, task, threshold, start, misses or {}, limit_band,
                 limit_weight, singular_band, singular_weight)


def _plan(machine: Machine, P: np.ndarray, valid: np.ndarray, task: str,
          threshold: np.ndarray, start, misses: dict, *costs) -> tuple:
    """:func:`plan` of the nodes ``P`` (N, K, n) of which ``valid`` (N, K) are."""
    scale = solver_constants(machine)[4]
    N, K, n = P.shape
    empty = ~valid.any(axis=1)
    for k in np.flatnonzero(empty).tolist():      # the best attempt, or stay
        best = misses.get(k)
        P[k, 0] = (np.asarray(best, dtype=float) if best is not None
                   else P[k - 1][valid[k - 1]][0] if k else np.zeros(n))
        valid[k, 0] = True
    node_cost = _node_costs(machine, P, valid, task, *costs)
    total = node_cost[0] + TIE_WEIGHT * np.nan_to_num(np.abs(P[0]) / scale).sum(axis=1)
    if start is not None:
        count = int(valid[0].sum())
        if not 0 <= start < count:
            raise MachineError(f"branch {start}: the first pose has {count} "
                               f"solution(s), numbered 0 to {count - 1}")
        total[np.arange(K) != start] = np.inf
    back = np.zeros((N, K), dtype=np.intp)
    cols = np.arange(K)
    for k, C in _transitions(P, 1 / scale, threshold):
        S = total[:, None] + C
        best = np.argmin(S, axis=0)
        back[k] = best
        total = S[best, cols] + node_cost[k]
    idx = np.zeros(N, dtype=np.intp)
    idx[-1] = int(np.argmin(total))
    for k in range(N - 1, 0, -1):
        idx[k - 1] = back[k, idx[k]]
    return P[np.arange(N), idx], ~empty


#: Entries of the transition costs computed at once (poses × nodes × nodes × joints).
_BLOCK = 1 << 21


def _transitions(P: np.ndarray, w: np.ndarray, threshold: np.ndarray):
    """``(k, C)`` for k = 1 … N − 1: the cost (K, K) of each step from a node of pose
    k − 1 to one of pose k (the weighted joint motion, plus
    :data:`RECONFIGURATION_COST` above the thresholds; ∞ from or to a padding
    entry), computed for blocks of poses at once."""
    N, K, n = P.shape
    step = max(1, _BLOCK // max(K * K * n, 1))
    for a in range(1, N, step):
        b = min(a + step, N)
        d = np.abs(P[a:b, None, :, :] - P[a - 1:b - 1, :, None, :])   # (m, prev, next, n)
        with np.errstate(invalid="ignore"):
            C = (d * w).sum(axis=3) + RECONFIGURATION_COST * (d > threshold).any(axis=3)
        C[np.isnan(C)] = np.inf
        yield from zip(range(a, b), C)


def follow_global(machine: Machine, Ts: np.ndarray, task: str, q0, branch, threshold,
            progress, options: dict):
    """:func:`reconkin.path.follow` with ``plan="global"`` (its arguments checked):
    ``(q, reached, residual_position, residual_angle, iterations, starts)``."""
    L, lo, hi, _, scale, _ = solver_constants(machine)
    if q0 is not None:
        if branch is not None:
            raise MachineError("give q0 or branch, not both")
        q0 = _start(machine, q0, lo, hi)
    if branch is not None and not isinstance(branch, str):
        if isinstance(branch, bool) or not isinstance(branch, numbers.Integral):
            raise MachineError(f"branch must be an integer or a label, got {branch!r}")
        branch = int(branch)
    N, n = len(Ts), machine.n
    if not N:
        z = np.zeros(0)
        return np.zeros((0, n)), np.zeros(0, dtype=bool), z, z, np.zeros(0, dtype=int), \
            np.zeros((0, n))
    misses: dict = {}
    cf = closed_form.closed_form(machine, task)
    if cf is None:
        P, valid = _padded(nodes(machine, Ts, task, threshold, q0=q0, options=options,
                                 progress=progress, misses=misses), n)
    else:
        P, valid = _closed_nodes(machine, cf, Ts, task, q0, options, misses)
        if progress is not None:
            for _ in range(N):
                progress()
    first = P[0][valid[0]]
    start = _label_index(machine, first, task, branch) if isinstance(branch, str) else branch
    if q0 is not None and len(first):
        start = int(np.argmin((np.abs(first - q0) / scale).sum(axis=1)))
    Q, found = _plan(machine, P, valid, task, threshold, start, misses, LIMIT_BAND,
                     LIMIT_WEIGHT, SINGULAR_BAND, SINGULAR_WEIGHT)
    tol_p = 1e-6 * L if options["tol_position"] is None else options["tol_position"]
    if cf is None:                                   # the closed form is exact already
        Q = _polished(machine, Ts, Q, task, threshold, dict(options, tol_position=tol_p))
    e = task_error_batch(machine.fkine_batch(Q, backend="reference"), Ts, task)
    k = task_of(task).lengths
    rp, ra = np.linalg.norm(e[:, :k], axis=1), np.linalg.norm(e[:, k:], axis=1)
    reached = found & (rp <= tol_p) & (ra <= options["tol_angle"])
    return Q, reached, rp, ra, np.zeros(N, dtype=int), first


def _label_index(machine: Machine, first: np.ndarray, task: str, label: str) -> int:
    """The index of the first pose's solution labelled ``label`` (the labels of
    :func:`reconkin.ik.branches.labels`, e.g. ``"RUN"``, ``"A+"``)."""
    from .ik.branches import labels
    names = labels(machine, first, task)
    if label not in names:
        known = ", ".join(names) or "none"
        raise MachineError(f"branch {label!r}: the first pose has no solution of that "
                           f"label (it has: {known})")
    return names.index(label)


def _start(machine: Machine, q0, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``q0`` as n finite real numbers, clipped to the limits: the check of every
    joint vector (:func:`reconkin.model.real_numbers`: booleans, complex numbers,
    strings and objects refused); MachineError otherwise."""
    q = real_numbers(q0, f"{machine.name}: q0").astype(float, copy=False)
    if q.shape != (machine.n,) or not np.isfinite(q).all():
        raise MachineError(f"{machine.name}: q0 must be {machine.n} finite numbers, got "
                           f"shape {q.shape}" + ("" if q.shape != (machine.n,) else
                                                 " with a value that is not finite"))
    return np.clip(q, lo, hi)


def _polished(machine: Machine, Ts: np.ndarray, Q: np.ndarray, task: str,
              threshold: np.ndarray, options: dict, factor: float = 1e-3) -> np.ndarray:
    """``Q`` solved again from itself to ``factor`` × the tolerances (the tracked
    branches stop as soon as they are within them); a row that does not get there,
    or moves more than ``factor`` × the jump thresholds, is kept as it was."""
    tight = dict(options, restarts=0, tol_position=factor * options["tol_position"],
                 tol_angle=factor * options["tol_angle"])
    r = ikine_batch(machine, Ts, q0=Q, task=task, wrap=False, **tight)
    keep = r.success & (np.abs(r.q - Q) <= factor * threshold).all(axis=1)
    return np.where(keep[:, None], r.q, Q)
