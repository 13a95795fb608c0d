"""The nodes of the global plan of :func:`reconkin.path.follow`: the candidate
configurations of each pose (:mod:`reconkin.path_plan` chooses among them).

* **Closed form** (:func:`closed_nodes`, a machine with a closed form for the task,
  :mod:`reconkin.ik.closed_form`): every solution of every pose, verified by the
  forward kinematics, within the limits with its wraps (each ``q + 2πk`` of an R
  joint whose range is wider than a turn), without repeats, at most
  :data:`MAX_NODES` a pose. Where a joint is free (the wrist's joint 4 on its
  singularity, a five-axis machine's first rotary axis at the pole) the samples take
  that joint from each node of the nearest poses on each side where it is not, so
  that the plan may hold it there or turn it there.
* **Branch tracking** (:func:`nodes`, any other machine): the distinct solutions of
  the first pose, found from many starts of the seed table (its nearest seeds and a
  spread of the table), converged, within the limits and de-duplicated (R joints
  compared modulo 2π; an R joint whose range is wider than a turn gives each
  ``q + 2πk`` within it as a start of its own); each is then tracked along the path
  by the warm-started local solver, all branches at once (one
  :func:`reconkin.ik.ikine_batch` a pose); a branch that fails is re-seeded from the
  table, and a new branch found so is tracked back along the path too.
"""

from __future__ import annotations

import numpy as np

from .ik import closed_form, ikine, ikine_batch
from .ik.seeds import DEFAULT_SEEDS, table
from .ik.solver import context
from .ik.targets import solver_constants
from .model import MachineModel as Machine
from .tasks import task_of

__all__ = ["nodes", "closed_nodes", "FIRST_STARTS", "MAX_BRANCHES", "MAX_NODES",
           "SAME_TOL"]

#: Starts of the first pose: this many nearest seeds, and as many spread over the table.
FIRST_STARTS = 64
#: Most distinct solutions of the first pose kept (before their wraps): a 6R arm has at
#: most 16; a task with fewer dimensions than joints has infinitely many, of which
#: the first found (from the starts nearest to the target and spread over the table,
#: in turn) are kept.
MAX_BRANCHES = 16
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
        turns = (int((hi[j] - lo[j] + slack[j]) // two_pi)     # more than one turn: wraps
                 if hi[j] - lo[j] > two_pi + slack[j] else 0)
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


def closed_nodes(machine: Machine, cf, poses: np.ndarray, task: str, q0, options: dict,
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
    tol = (options["tol_position"] or 1e-6 * L, options["tol_angle"])
    Q, ok, free, _ = closed_form.verified(machine, cf, poses, *tol)
    N, K, n = Q.shape
    if free.any() and not free.all():
        Q, ok = _free_samples(machine, cf, poses, Q, ok, free, tol)
    centre = np.zeros(n) if q0 is None else q0
    Q, ok = _compact(Q, ok)
    d = Q[:, :, None] - Q[:, None]                                 # repeats, before the
    d = np.where(rot, np.abs(np.mod(d + np.pi, 2 * np.pi) - np.pi), np.abs(d))  # wraps
    same = (d / scale < SAME_TOL).all(axis=3) & ok[:, :, None] & ok[:, None]
    ok &= ~np.tril(same, -1).any(axis=2)
    Q, ok = _place(Q, ok, lo, hi, rot, centre, 1e-9 * scale)
    Q, ok = _compact(Q, ok)
    dist = np.where(ok, (np.abs(Q - centre) / scale).sum(axis=2), np.inf)
    order = np.argsort(dist, axis=1, kind="stable")[:, :MAX_NODES]
    Q = np.take_along_axis(Q, order[..., None], axis=1)
    ok = np.take_along_axis(ok, order, axis=1)
    lost = np.flatnonzero(~ok.any(axis=1))     # not reached: the solver's best attempts
    if len(lost):                              # from zeros (no seed table is made)
        best = ikine_batch(machine, poses[lost], task=task, wrap=False, seeds=0,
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


def _free_samples(machine: Machine, cf, poses, Q, ok, free, tol: tuple):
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
    Qf, okf = closed_form.verified(machine, cf, Tt, *tol, hint=hints.reshape(-1, n))[:2]
    Qf = Qf.reshape(F, 2 * K * K, n)
    okf = (okf & hint_ok.reshape(-1)[:, None]).reshape(F, 2 * K * K)
    Qn = np.full((N, 2 * K * K, n), np.nan)
    okn = np.zeros((N, 2 * K * K), dtype=bool)
    Qn[:, :K], okn[:, :K] = Q, ok
    Qn[idx], okn[idx] = Qf, okf
    return np.nan_to_num(Qn), okn
