"""The global plan of :func:`reconkin.path.follow`: the best sequence of
configurations over the whole path.

The *nodes* of each pose (:mod:`reconkin.path_nodes`: every solution from the
closed form, or the branches tracked by the numeric solver) are chosen among by
:func:`plan`, by dynamic programming between consecutive poses: a step within the
jump thresholds costs the weighted joint motion (T joints in units of the machine's
characteristic length), plus a small cost near a joint limit and near a singularity;
a step above the thresholds (a reconfiguration) costs :data:`RECONFIGURATION_COST`,
so the fewest are made. Of sequences that cost the same, the one that starts
nearest to q = 0 is taken, then the lower node index (the nodes are in a fixed
order).
"""

from __future__ import annotations

import numbers

import numpy as np

from .errors import MachineError
from .ik import closed_form, ikine_batch
from .ik.targets import solver_constants
from .model import MachineModel as Machine, real_numbers
from .path_nodes import closed_nodes, nodes
from .tasks import task_error_batch, task_of

__all__ = ["follow_global", "plan", "RECONFIGURATION_COST", "TIE_WEIGHT"]

#: Cost of one step above the jump thresholds (joint motion costs about 1 a radian).
RECONFIGURATION_COST = 1e6
#: Candidates whose singular values are computed at once.
_CHUNK = 4096
#: Cost per scaled joint unit of the first pose's |q|: of sequences that cost the
#: same, the one starting nearest to q = 0 (e.g. C = 20° rather than -340°).
TIE_WEIGHT = 1e-4
#: The defaults of :func:`plan`: the band near a limit (scaled joint units) and near a
#: singularity, and the most each costs a node.
LIMIT_BAND, LIMIT_WEIGHT, SINGULAR_BAND, SINGULAR_WEIGHT = 0.05, 1e-3, 0.05, 1e-3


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
        The nodes (:func:`reconkin.path_nodes.nodes`); a pose without any gets its entry of ``misses``
        (the solver's best attempt), else the previous pose's values.
    task : str
    threshold : ndarray, shape (n,)
        The largest step of each joint that is no jump.
    start : int, optional
        The node of the first pose to start at (default: the one the plan prefers).
    misses : dict, optional
        The best attempts at the poses without nodes, as
        :func:`reconkin.path_nodes.nodes` gives them.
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
        P, valid = closed_nodes(machine, cf, Ts, task, q0, options, misses)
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
    :func:`reconkin.ik.labels.labels`, e.g. ``"RUN"``, ``"A+"``)."""
    from .ik.labels import labels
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
