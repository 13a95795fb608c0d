"""Inverse kinematics: joint values that bring the tool to a target, by damped least squares.

The motivation of the paper (Filiposka, Djuric, ElMaraghy 2014) is the inverse mapping:
small velocities in the operational space may need large joint velocities near a
singularity. The solver here is the Levenberg–Marquardt method in the form of
Sugihara (2011), *Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt
method*: each step solves

``(ĴᵀĴ + λ I) Δq̂ = Ĵᵀ ê``,   ``λ = c · (E + b)``,   ``E = ½ |ê|²``

where ``ê`` is the task error and ``Ĵ`` the task Jacobian, both scaled so that every
entry is dimensionless: position errors and the linear rows are divided by the
machine's characteristic length L (:func:`reconkin.singularity.measures.characteristic_length`)
and the variables of translational joints are counted in units of L. The damping
grows with the error (large steps far from the target, Gauss–Newton speed near it)
and never falls below the bias ``b``, so the step stays bounded at and near
singular poses, and for unreachable targets (it then converges to the pose of
least error). A step that does not lower E is rejected and ``c`` is raised tenfold;
an accepted one lowers ``c`` again. After every step the joint values are clipped
to the machine's limits. When an attempt does not converge (its iterations are
used up, or E stops falling), the solver restarts from random joint values within
the limits (R joints without limits in ±π, T joints in ± L), seeded, and keeps the
best result.

Tasks (:data:`TASKS`):

* ``"pose"``: position and orientation; error ``[p* − p; θ·u]`` with ``θ·u`` the
  rotation vector of ``R* Rᵀ`` (world frame);
* ``"position"``: the translation of the target only;
* ``"tool-axis"``: the position and the direction of the tool's z axis; the rotation
  about that axis is free. Error ``[p* − p; θ·u]`` with ``θ·u`` the rotation taking
  z to z*, whose direction is that of ``z × z*``.

A result is a success when the position residual is within ``tol_position``
(default 1e-6 × L), the angle residual within ``tol_angle`` (default 1e-6 rad) and
the joint values within the limits. An unreachable target is never a success: the
solver reports the best residual it found.

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.ik import ikine
>>> m = reconkin.load("pa10-6c")
>>> T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
>>> sol = ikine(m, T)
>>> bool(sol.success), bool(np.allclose(m.fkine(sol.q), T, atol=1e-5))
(True, True)
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from .errors import MachineError
from .kinematics import cross
from .model import Machine
from .options import short_repr
from .tasks import TASKS as _TASKS, check_task

__all__ = ["TASKS", "IKSolution", "IKBatch", "Residual", "ikine", "ikine_batch",
           "pose_from_xyzrpy", "rpy_matrix", "task_error", "task_jacobian", "check_targets",
           "ORTHONORMAL_TOL", "DEFAULT_MAX_ITERATIONS", "DEFAULT_RESTARTS", "limits_of"]

#: The task names (:data:`reconkin.tasks.TASKS`).
TASKS = _TASKS

#: A target's rotation must satisfy ``max |RᵀR − I| ≤ ORTHONORMAL_TOL`` and det R > 0,
#: and its last row must be ``[0, 0, 0, 1]`` within the same tolerance.
ORTHONORMAL_TOL = 1e-6

#: Iterations of one attempt (the first one and every restart).
DEFAULT_MAX_ITERATIONS = 100
#: Restarts from random joint values after the first attempt.
DEFAULT_RESTARTS = 10

_BIAS = 1e-8            # b: smallest damping (dimensionless, scaled units)
_C_MIN, _C_MAX = 1.0, 1e12
_STALL_STEPS = 8        # iterations without a 1e-4 relative decrease of E: a stall


# --- inputs -----------------------------------------------------------------------

def _check_task(task: object) -> str:
    """``task`` if it is one of :data:`TASKS`, else MachineError (one line)."""
    return check_task(task)


def limits_of(machine: Machine) -> np.ndarray:
    """The joint limits of ``machine``, shape ``(n, 2)``: :attr:`Machine.limits`
    (rad for R joints, the length unit for T joints, ±inf where there is none)."""
    return np.asarray(machine.limits, dtype=float)


def _length(machine: Machine) -> float:
    return _constants(machine)[0]


_CONSTANTS: dict[int, tuple] = {}


def _constants(machine: Machine) -> tuple:
    """``(L, lo, hi, rot, col_scale, free)`` of ``machine``, kept per machine object:
    its characteristic length, limits, which joints are R, the column scale of the
    task Jacobian (L for T joints), and the R joints without limits."""
    entry = _CONSTANTS.get(id(machine))
    if entry is not None and entry[0]() is machine:
        return entry[1]
    from .singularity.measures import characteristic_length
    L = characteristic_length(machine)
    lim = limits_of(machine)
    lo, hi = lim[:, 0].copy(), lim[:, 1].copy()
    rot = np.array([row.rot for row in machine.dh])
    free = rot & ~np.isfinite(lo) & ~np.isfinite(hi)
    value = (L, lo, hi, rot, np.where(rot, 1.0, L), free)
    for arr in value[1:]:
        arr.flags.writeable = False
    key = id(machine)
    _CONSTANTS[key] = (weakref.ref(machine, lambda _ref: _CONSTANTS.pop(key, None)), value)
    return value


def _check_one(T) -> np.ndarray | None:
    """The fast path of :func:`check_targets` for one valid float (4, 4) array, else
    None (the full check then names what is wrong)."""
    if type(T) is not np.ndarray or T.shape != (4, 4) or T.dtype != np.float64:
        return None
    R = T[:3, :3]
    if (not np.isfinite(T).all()
            or abs(T[3] - _BOTTOM).max() > ORTHONORMAL_TOL
            or abs(R.T @ R - _EYE3).max() > ORTHONORMAL_TOL
            or np.dot(np.cross(R[:, 0], R[:, 1]), R[:, 2]) <= 0):
        return None
    return T


_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])
_EYE3 = np.eye(3)


def check_targets(T, what: str = "T") -> tuple[np.ndarray, bool]:
    """``(Ts of shape (N, 4, 4), single)`` from one pose ``(4, 4)`` or a batch, or
    MachineError (one line) naming the first bad target.

    A target is a homogeneous transform: finite, last row ``[0, 0, 0, 1]``, rotation
    orthonormal within :data:`ORTHONORMAL_TOL` with determinant +1.
    """
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise MachineError(f"{what} must be a 4x4 array of numbers, got "
                           f"{short_repr(T)}") from None
    single = arr.ndim == 2
    Ts = arr[None] if single else arr
    if Ts.ndim != 3 or Ts.shape[1:] != (4, 4):
        raise MachineError(f"{what} must have shape (4, 4)" + ("" if single else
                           " or (N, 4, 4)") + f", got {arr.shape}")
    label = (lambda k: what) if single else (lambda k: f"{what}[{k}]")
    bad = ~np.isfinite(Ts).all(axis=(1, 2))
    if bad.any():
        raise MachineError(f"{label(int(np.argmax(bad)))} must be finite")
    bottom = np.abs(Ts[:, 3, :] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    bad = bottom > ORTHONORMAL_TOL
    if bad.any():
        k = int(np.argmax(bad))
        raise MachineError(f"{label(k)}: last row must be [0, 0, 0, 1], got "
                           f"{Ts[k, 3].tolist()}")
    R = Ts[:, :3, :3]
    ortho = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
    bad = (ortho > ORTHONORMAL_TOL) | (np.linalg.det(R) <= 0)
    if bad.any():
        k = int(np.argmax(bad))
        raise MachineError(f"{label(k)}: the rotation is not orthonormal with det +1 "
                           f"(max |R^T R - I| = {ortho[k]:.3g}, tolerance "
                           f"{ORTHONORMAL_TOL:g})")
    return Ts, single


def _check_q0(machine: Machine, q0, N: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Start values, shape ``(N, n)``, clipped to the limits; zeros when None."""
    if q0 is None:
        Q0 = np.zeros((N, machine.n))
    else:
        try:
            arr = np.asarray(q0, dtype=float)
        except (TypeError, ValueError):
            raise MachineError(f"q0 must be numbers, got {short_repr(q0)}") from None
        if arr.shape == (machine.n,):
            Q0 = np.broadcast_to(arr, (N, machine.n))
        elif arr.shape == (N, machine.n):
            Q0 = arr
        else:
            raise MachineError(f"{machine.name}: q0 must have {machine.n} joint values"
                               + (f" (or shape ({N}, {machine.n}))" if N > 1 else "")
                               + f", got shape {arr.shape}")
        if not np.isfinite(Q0).all():
            raise MachineError(f"{machine.name}: q0 must be finite")
    return np.clip(Q0, lo, hi)


def _positive(value, what: str, integer: bool = False, zero: bool = False):
    ok = (not isinstance(value, bool) and isinstance(value, (int, np.integer) if integer
          else (int, float, np.integer, np.floating)))
    if ok:
        ok = value >= 0 if zero else value > 0
        ok = ok and math.isfinite(value)
    if not ok:
        raise MachineError(f"{what} must be a {'' if zero else 'positive '}"
                           f"{'integer' if integer else 'number'}"
                           f"{' >= 0' if zero else ''}, got {short_repr(value)}")
    return value


# --- orientation --------------------------------------------------------------------

def rpy_matrix(roll, pitch, yaw) -> np.ndarray:
    """``Rz(yaw) · Ry(pitch) · Rx(roll)`` (angles in rad), shape ``(..., 3, 3)``.

    Examples
    --------
    >>> rpy_matrix(0.0, 0.0, np.pi / 2).round(6)[:, 0] + 0.0
    array([0., 1., 0.])
    """
    r, p, y = (np.asarray(v, dtype=float) for v in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    R = np.stack([np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
                  np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
                  np.stack([-sp, cp * sr, cp * cr], -1)], -2)
    return R


def pose_from_xyzrpy(x, y, z, roll=0.0, pitch=0.0, yaw=0.0) -> np.ndarray:
    """A 4×4 pose from a position and roll, pitch, yaw in rad (``Rz·Ry·Rx``);
    array arguments give ``(..., 4, 4)``."""
    R = rpy_matrix(roll, pitch, yaw)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z), R.shape[:-2])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., 0, 3], T[..., 1, 3], T[..., 2, 3] = x, y, z
    T[..., 3, 3] = 1.0
    return T


def _rotation_vector(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vectors ``θ·u`` of rotations ``R`` (N, 3, 3) and their angles θ ∈ [0, π]."""
    v = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0],
                        R[:, 1, 0] - R[:, 0, 1]], axis=-1)
    s = np.sqrt((v * v).sum(axis=1))
    c = 0.5 * (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1.0)
    angle = np.arctan2(s, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(s > 1e-300, angle / s, 1.0)
    e = v * factor[:, None]
    near = (c < 0) & (s < 1e-6)               # near a half turn: axis from R + I
    if near.any():
        B = 0.5 * (R[near] + np.eye(3))
        k = np.argmax(np.diagonal(B, axis1=1, axis2=2), axis=1)
        rows = np.arange(len(k))
        axis = B[rows, :, k] / np.sqrt(np.maximum(B[rows, k, k], 1e-300))[:, None]
        sign = np.where((axis * v[near]).sum(axis=1) < 0, -1.0, 1.0)
        e[near] = axis * (sign * angle[near])[:, None]
    return e, angle


def _axis_error(z: np.ndarray, zt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation vectors taking unit vectors ``z`` to ``zt`` (N, 3) about an axis
    perpendicular to both, and their angles."""
    u = np.cross(z, zt)
    s = np.sqrt((u * u).sum(axis=1))
    c = (z * zt).sum(axis=1)
    angle = np.arctan2(s, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(s > 1e-300, angle / s, 1.0)
    e = u * factor[:, None]
    anti = (c < 0) & (s < 1e-9)                # opposite: any axis perpendicular to z
    if anti.any():
        za = z[anti]
        other = np.where((np.abs(za[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        p = np.cross(za, other)
        p /= np.sqrt((p * p).sum(axis=1))[:, None]
        e[anti] = p * angle[anti][:, None]
    return e, angle


def task_error(T: np.ndarray, Tt: np.ndarray, task: str, length: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scaled task error of poses ``T`` against targets ``Tt`` (both (N, 4, 4)).

    Returns
    -------
    e : ndarray, shape (N, r)
        ``[(p* − p)/L; rotation error]``, r = 6 (pose, tool-axis) or 3 (position).
    position : ndarray, shape (N,)
        ``|p* − p|`` in the length unit.
    angle : ndarray, shape (N,)
        Rotation angle between the orientations (pose) or between the z axes
        (tool-axis), rad; 0 for the position task.
    """
    dp = Tt[:, :3, 3] - T[:, :3, 3]
    position = np.sqrt((dp * dp).sum(axis=1))
    if task == "position":
        return dp / length, position, np.zeros(len(T))
    if task == "pose":
        rot, angle = _rotation_vector(Tt[:, :3, :3] @ np.swapaxes(T[:, :3, :3], 1, 2))
    else:
        rot, angle = _axis_error(T[:, :3, 2], Tt[:, :3, 2])
    return np.concatenate([dp / length, rot], axis=1), position, angle


def task_jacobian(J: np.ndarray, T: np.ndarray, task: str, length: float,
                  col_scale: np.ndarray) -> np.ndarray:
    """The scaled task Jacobian ``(N, r, n)`` from geometric Jacobians ``J`` (N, 6, n)
    (rows (v, ω), world frame) at poses ``T``: linear rows / L, T columns × L; for
    the tool-axis task the angular rows projected on the plane perpendicular to z
    (a rotation about z changes nothing)."""
    Jv = J[:, :3, :] * (col_scale / length)
    if task == "position":
        return Jv
    Jw = J[:, 3:, :] * col_scale
    if task == "tool-axis":
        z = T[:, :3, 2]
        Jw = Jw - z[:, :, None] * np.einsum("ni,nij->nj", z, Jw)[:, None, :]
    return np.concatenate([Jv, Jw], axis=1)


# --- results ---------------------------------------------------------------------

class Residual(NamedTuple):
    """What is left of the error: ``position`` in the length unit, ``angle`` in rad."""

    position: float
    angle: float


@dataclass(frozen=True)
class IKSolution:
    """The result of :func:`ikine`.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint values (rad for R joints, length unit for T joints): the solution, or
        the best found when ``success`` is False.
    success : bool
        The residual is within the tolerances and q within the limits.
    iterations : int
        Iterations over all attempts.
    residual : Residual
        ``(position, angle)``: position error in the length unit, angle error in rad
        (0 for the position task).
    reason : str
        ``"converged"``, or why not.
    """

    q: np.ndarray
    success: bool
    iterations: int
    residual: Residual
    reason: str


@dataclass(frozen=True)
class IKBatch:
    """The result of :func:`ikine_batch`: arrays over the N targets.

    Attributes
    ----------
    q : ndarray, shape (N, n)
    success : ndarray of bool, shape (N,)
    iterations : ndarray of int, shape (N,)
    residual_position : ndarray, shape (N,)
        Length unit.
    residual_angle : ndarray, shape (N,)
        rad (0 for the position task).
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    residual_position: np.ndarray
    residual_angle: np.ndarray

    def __len__(self) -> int:
        return len(self.success)


# --- the solver ----------------------------------------------------------------------

def _random_q(rng: np.random.Generator, count: int, lo: np.ndarray, hi: np.ndarray,
              rot: np.ndarray, length: float) -> np.ndarray:
    """Random joint values within the limits (±π or ±L where there is none)."""
    free = np.where(rot, np.pi, length)
    a = np.where(np.isfinite(lo), lo, np.maximum(-free, np.minimum(hi - 2 * free, -free)))
    b = np.where(np.isfinite(hi), hi, np.minimum(free, np.maximum(lo + 2 * free, free)))
    a = np.where(np.isfinite(lo) | np.isfinite(hi), np.minimum(a, b), a)
    return rng.uniform(a, b, (count, len(lo)))


def _solve(machine: Machine, Tt: np.ndarray, Q0: np.ndarray, task: str,
           fk: Callable[[np.ndarray], np.ndarray], jac: Callable[[np.ndarray], np.ndarray],
           tol_position: float | None, tol_angle: float, max_iterations: int,
           restarts: int, seed) -> tuple:
    """The Levenberg–Marquardt iteration over N targets at once (see the module
    docstring). Returns q, success, iterations, position and angle residuals, and
    the number of attempts each target used."""
    N, n = Q0.shape
    L, lo, hi, rot, col_scale, _ = _constants(machine)
    tol_p = 1e-6 * L if tol_position is None else float(tol_position)
    rng = np.random.default_rng(seed)
    eye = np.eye(n)

    q = Q0.copy()
    T = fk(q)
    e, pres, ares = task_error(T, Tt, task, L)
    E = 0.5 * (e * e).sum(axis=1)
    Jt = task_jacobian(jac(q), T, task, L, col_scale)
    c = np.full(N, _C_MIN)
    iterations = np.zeros(N, dtype=int)
    attempt_it = np.zeros(N, dtype=int)
    attempts = np.ones(N, dtype=int)
    flat = np.zeros(N, dtype=int)
    best = (q.copy(), E.copy(), pres.copy(), ares.copy())
    inside = lambda Q: ((Q >= lo) & (Q <= hi)).all(axis=1)

    def done_mask(pr, ar, Q):
        return (pr <= tol_p) & (ar <= tol_angle) & inside(Q)

    success = done_mask(pres, ares, q)
    active = ~success
    while active.any():
        idx = np.flatnonzero(active)
        Ja = Jt[idx]
        JT = np.swapaxes(Ja, 1, 2)
        lam = c[idx] * (E[idx] + _BIAS)
        A = JT @ Ja + lam[:, None, None] * eye
        g = (JT @ e[idx][:, :, None])[:, :, 0]
        step = np.linalg.solve(A, g[:, :, None])[:, :, 0] * col_scale
        q_new = np.clip(q[idx] + step, lo, hi)
        T_new = fk(q_new)
        e_new, p_new, a_new = task_error(T_new, Tt[idx], task, L)
        E_new = 0.5 * (e_new * e_new).sum(axis=1)
        iterations[idx] += 1
        attempt_it[idx] += 1
        better = E_new < E[idx]
        significant = E_new < E[idx] * (1 - 1e-4)
        acc = idx[better]
        if acc.size:
            q[acc], T[acc], e[acc] = q_new[better], T_new[better], e_new[better]
            E[acc], pres[acc], ares[acc] = E_new[better], p_new[better], a_new[better]
            Jt[acc] = task_jacobian(jac(q[acc]), T[acc], task, L, col_scale)
        c[idx] = np.where(better, np.maximum(c[idx] / 10, _C_MIN),
                          np.minimum(c[idx] * 10, _C_MAX))
        flat[idx] = np.where(significant, 0, flat[idx] + 1)
        success[idx] = done_mask(pres[idx], ares[idx], q[idx])
        improved = idx[E[idx] < best[1][idx]]
        for arr, src in zip(best, (q, E, pres, ares)):
            arr[improved] = src[improved]
        finished = success[idx]
        over = ~finished & ((attempt_it[idx] >= max_iterations) | (flat[idx] >= _STALL_STEPS)
                            | (c[idx] >= _C_MAX))
        restart = idx[over & (attempts[idx] <= restarts)]
        if restart.size:
            q[restart] = _random_q(rng, restart.size, lo, hi, rot, L)
            T[restart] = fk(q[restart])
            e[restart], pres[restart], ares[restart] = task_error(T[restart], Tt[restart],
                                                                  task, L)
            E[restart] = 0.5 * (e[restart] ** 2).sum(axis=1)
            Jt[restart] = task_jacobian(jac(q[restart]), T[restart], task, L, col_scale)
            c[restart], attempt_it[restart], flat[restart] = _C_MIN, 0, 0
            attempts[restart] += 1
            success[restart] = done_mask(pres[restart], ares[restart], q[restart])
        active[idx] = ~success[idx] & ~(over & (attempts[idx] > restarts))
        active[restart] = ~success[restart]
    # the best of every attempt where there is no success
    fail = ~success
    q[fail], pres[fail], ares[fail] = best[0][fail], best[2][fail], best[3][fail]
    return q, success, iterations, pres, ares, attempts


def _error_one(T: np.ndarray, Tt: np.ndarray, task: str, L: float):
    """:func:`task_error` of one pose, with scalar arithmetic (no batch overhead)."""
    dx, dy, dz = Tt[0, 3] - T[0, 3], Tt[1, 3] - T[1, 3], Tt[2, 3] - T[2, 3]
    position = math.sqrt(dx * dx + dy * dy + dz * dz)
    if task == "position":
        return np.array([dx / L, dy / L, dz / L]), position, 0.0
    if task == "pose":
        R = Tt[:3, :3] @ T[:3, :3].T
        vx, vy, vz = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
        c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    else:
        z, zt = T[:3, 2], Tt[:3, 2]
        vx, vy, vz = cross(z, zt)
        c = z[0] * zt[0] + z[1] * zt[1] + z[2] * zt[2]
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    angle = math.atan2(s, c)
    if c < 0 and s < 1e-6:                  # near a half turn: the batch code's branches
        TT, TTt = T[None], Tt[None]
        rot = (_rotation_vector(TTt[:, :3, :3] @ np.swapaxes(TT[:, :3, :3], 1, 2))[0]
               if task == "pose" else _axis_error(TT[:, :3, 2], TTt[:, :3, 2])[0])[0]
        return np.array([dx / L, dy / L, dz / L, *rot]), position, angle
    f = angle / s if s > 1e-300 else 1.0
    return np.array([dx / L, dy / L, dz / L, vx * f, vy * f, vz * f]), position, angle


def _jacobian_one(J: np.ndarray, T: np.ndarray, task: str, L: float,
                  col_scale: np.ndarray) -> np.ndarray:
    """:func:`task_jacobian` of one pose."""
    if task == "position":
        return J[:3] * (col_scale / L)
    Jt = J * col_scale
    Jt[:3] /= L
    if task == "tool-axis":
        z = T[:3, 2]
        Jt[3:] -= np.outer(z, z @ Jt[3:])
    return Jt


def _solve_one(machine: Machine, Tt: np.ndarray, q0: np.ndarray, task: str,
               tol_position: float | None, tol_angle: float, max_iterations: int,
               restarts: int, seed) -> tuple:
    """:func:`_solve` for one target, with the scalar fkine and jacobian."""
    n = machine.n
    L, lo, hi, rot, col_scale, _ = _constants(machine)
    tol_p = 1e-6 * L if tol_position is None else float(tol_position)
    eye = np.eye(n)
    fkine, jacobian = machine.fkine, machine.jacobian
    rng = None
    best = None
    iterations = 0
    q = q0
    for attempt in range(restarts + 1):
        if attempt:
            if rng is None:
                rng = np.random.default_rng(seed)
            q = _random_q(rng, 1, lo, hi, rot, L)[0]
        T = fkine(q)
        e, pres, ares = _error_one(T, Tt, task, L)
        E = 0.5 * float(e @ e)
        if best is None or E < best[1]:
            best = (q, E, pres, ares)
        if pres <= tol_p and ares <= tol_angle:
            return q, True, iterations, pres, ares, attempt + 1
        Jt = _jacobian_one(jacobian(q), T, task, L, col_scale)
        c, flat = _C_MIN, 0
        for _ in range(max_iterations):
            iterations += 1
            JT = Jt.T
            step = np.linalg.solve(JT @ Jt + (c * (E + _BIAS)) * eye, JT @ e) * col_scale
            q_new = np.clip(q + step, lo, hi)
            T_new = fkine(q_new)
            e_new, p_new, a_new = _error_one(T_new, Tt, task, L)
            E_new = 0.5 * float(e_new @ e_new)
            if E_new < E:
                flat = 0 if E_new < E * (1 - 1e-4) else flat + 1
                q, T, e, E, pres, ares = q_new, T_new, e_new, E_new, p_new, a_new
                if E < best[1]:
                    best = (q, E, pres, ares)
                if pres <= tol_p and ares <= tol_angle:
                    return q, True, iterations, pres, ares, attempt + 1
                Jt = _jacobian_one(jacobian(q), T, task, L, col_scale)
                c = max(c / 10, _C_MIN)
            else:
                flat += 1
                c *= 10
                if c >= _C_MAX:
                    break
            if flat >= _STALL_STEPS:
                break
    q, _, pres, ares = best
    return q, False, iterations, pres, ares, restarts + 1


def _options(machine, tol_position, tol_angle, max_iterations, restarts):
    if tol_position is not None:
        _positive(tol_position, "tol_position")
    _positive(tol_angle, "tol_angle")
    _positive(max_iterations, "max_iterations", integer=True)
    _positive(restarts, "restarts", integer=True, zero=True)


def _wrap(machine: Machine, q: np.ndarray) -> np.ndarray:
    """R joints without limits into (−π, π] (the same pose)."""
    free = _constants(machine)[5]
    if free.any():
        q = q.copy()
        q[..., free] = np.pi - np.mod(np.pi - q[..., free], 2 * np.pi)
    return q


def ikine(machine: Machine, T, q0=None, task: str = "pose", tol_position: float | None = None,
          tol_angle: float = 1e-6, max_iterations: int = DEFAULT_MAX_ITERATIONS,
          restarts: int = DEFAULT_RESTARTS, seed=0, wrap: bool = True) -> IKSolution:
    """Joint values that bring the tool of ``machine`` to the pose ``T``.

    Parameters
    ----------
    machine : Machine
    T : array_like, shape (4, 4)
        Target pose in the world frame (a homogeneous transform; see
        :func:`check_targets`). ``"position"`` uses its translation, ``"tool-axis"``
        its translation and its z column.
    q0 : array_like, shape (n,), optional
        Start values (rad for R, length unit for T), clipped to the limits; default
        zeros (clipped).
    task : {"pose", "position", "tool-axis"}
    tol_position : float, optional
        Largest position error of a success, in the length unit; default 1e-6 × L
        (L: :func:`~reconkin.singularity.measures.characteristic_length`).
    tol_angle : float, default 1e-6
        Largest angle error of a success, rad.
    max_iterations : int
        Iterations per attempt.
    restarts : int
        Attempts from random joint values (within the limits) after the first.
    seed : int or None
        Seed of the random restarts (the same seed, the same result).
    wrap : bool, default True
        Return R joints without limits in (−π, π].

    Returns
    -------
    IKSolution

    Raises
    ------
    MachineError
        T not a finite 4×4 homogeneous transform, q0 of the wrong length or not
        finite, an unknown task, a bad tolerance or count.
    """
    task = _check_task(task)
    fast = _check_one(T)
    Tt, single = (fast[None], True) if fast is not None else check_targets(T)
    if not single:
        raise MachineError(f"T must have shape (4, 4), got {np.shape(T)}; use "
                           f"ikine_batch for several targets")
    _options(machine, tol_position, tol_angle, max_iterations, restarts)
    _, lo, hi, *_ = _constants(machine)
    Q0 = _check_q0(machine, q0, 1, lo, hi)
    with np.errstate(over="ignore", invalid="ignore"):
        q, ok, it, pres, ares, attempts = _solve_one(machine, Tt[0], Q0[0].copy(), task,
                                                     tol_position, tol_angle,
                                                     max_iterations, restarts, seed)
    qs = _wrap(machine, q) if wrap else q
    success = bool(ok)
    if success:
        reason = "converged"
    else:
        reason = (f"not reached after {attempts} attempt(s): best position "
                  f"residual {pres:.3g} {machine.length_unit}".rstrip()
                  + f", angle {ares:.3g} rad (unreachable, or no attempt converged)")
    return IKSolution(qs, success, int(it), Residual(float(pres), float(ares)),
                      reason)


def ikine_batch(machine: Machine, Ts, q0=None, task: str = "pose",
                tol_position: float | None = None, tol_angle: float = 1e-6,
                max_iterations: int = DEFAULT_MAX_ITERATIONS,
                restarts: int = DEFAULT_RESTARTS, seed=0, backend: str = "numpy",
                wrap: bool = True) -> IKBatch:
    """:func:`ikine` for N targets at once, vectorised over N.

    Parameters
    ----------
    machine : Machine
    Ts : array_like, shape (N, 4, 4)
        Targets.
    q0 : array_like, shape (n,) or (N, n), optional
        Start values: one for all, or one per target.
    task, tol_position, tol_angle, max_iterations, restarts, seed, wrap
        As for :func:`ikine`.
    backend : {"numpy", "c", "reference"}
        Backend of :meth:`Machine.fkine_batch` and :meth:`Machine.jacobian_batch`.

    Returns
    -------
    IKBatch
    """
    task = _check_task(task)
    Tt, single = check_targets(Ts, "Ts")
    if single:
        raise MachineError(f"Ts must have shape (N, 4, 4), got {np.shape(Ts)}; use ikine "
                           f"for one target")
    _options(machine, tol_position, tol_angle, max_iterations, restarts)
    N = len(Tt)
    _, lo, hi, *_ = _constants(machine)
    Q0 = _check_q0(machine, q0, N, lo, hi)
    if N == 0:
        return IKBatch(np.zeros((0, machine.n)), np.zeros(0, bool), np.zeros(0, int),
                       np.zeros(0), np.zeros(0))
    fk = lambda Q: machine.fkine_batch(Q, backend=backend)
    jac = lambda Q: machine.jacobian_batch(Q, backend=backend)
    with np.errstate(over="ignore", invalid="ignore"):
        q, ok, it, pres, ares, _ = _solve(machine, Tt, np.array(Q0, dtype=float), task,
                                          fk, jac, tol_position, tol_angle,
                                          max_iterations, restarts, seed)
    return IKBatch(_wrap(machine, q) if wrap else q, ok, it, pres, ares)