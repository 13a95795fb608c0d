"""Inputs of the inverse kinematics: targets, initial joint values, limits, options.

Every check gives one :class:`~reconkin.errors.MachineError` line naming what is wrong.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MachineError
from ..compiled_state import compiled
from ..model import MachineModel as Machine, real_numbers
from ..options import short_repr
from ..tasks import TASKS as _TASKS

__all__ = ["TASKS", "ORTHONORMAL_TOL", "check_targets", "limits_of"]

#: The task names (:data:`reconkin.tasks.TASKS`).
TASKS = _TASKS

#: A target's rotation must satisfy ``max |RᵀR − I| ≤ ORTHONORMAL_TOL`` and det R > 0,
#: and its last row must be ``[0, 0, 0, 1]`` within the same tolerance.
ORTHONORMAL_TOL = 1e-6


# --- inputs -----------------------------------------------------------------------

def limits_of(machine: Machine) -> np.ndarray:
    """The joint limits of ``machine``, shape ``(n, 2)``: :attr:`Machine.limits`
    (rad for R joints, the length unit for T joints, ±inf where there is none)."""
    return np.asarray(machine.limits, dtype=float)


def _length(machine: Machine) -> float:
    return solver_constants(machine)[0]


def solver_constants(machine: Machine) -> tuple:
    """``(L, lo, hi, rot, col_scale, free)`` of ``machine``, kept in its compiled
    state: its characteristic length, limits, which joints are R, the column scale
    of the task Jacobian (L for T joints), and the R joints without limits."""
    return compiled(machine).part("constants", lambda: _make_constants(machine))


def _make_constants(machine: Machine) -> tuple:
    from ..singularity.measures import characteristic_length
    L = characteristic_length(machine)
    lim = limits_of(machine)
    lo, hi = lim[:, 0].copy(), lim[:, 1].copy()
    rot = np.array([row.rot for row in machine.dh])
    free = rot & ~np.isfinite(lo) & ~np.isfinite(hi)
    value = (L, lo, hi, rot, np.where(rot, 1.0, L), free)
    for arr in value[1:]:
        arr.flags.writeable = False
    return value


def _check_one(T) -> np.ndarray | None:
    """The fast path of :func:`check_targets` for one valid float (4, 4) array, else
    None (the full check then names what is wrong). Plain Python floats: a few
    microseconds, where NumPy's small-array calls cost tens."""
    if type(T) is not np.ndarray or T.shape != (4, 4) or T.dtype != np.float64:
        return None
    (a, b, c, x), (d, e, f, y), (g, h, i, z), bottom = T.tolist()
    tol = ORTHONORMAL_TOL
    if not math.isfinite(a + b + c + x + d + e + f + y + g + h + i + z + sum(bottom)):
        return None          # a NaN or inf (or an overflow: the full check decides)
    if (abs(bottom[0]) > tol or abs(bottom[1]) > tol or abs(bottom[2]) > tol
            or abs(bottom[3] - 1.0) > tol):
        return None
    cols = ((a, d, g), (b, e, h), (c, f, i))
    for j in range(3):
        u = cols[j]
        for k in range(j, 3):
            v = cols[k]
            if abs(u[0] * v[0] + u[1] * v[1] + u[2] * v[2] - (j == k)) > tol:
                return None
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return T if det > 0 else None


_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])
_EYE3 = np.eye(3)


def check_targets(T, what: str = "T") -> tuple[np.ndarray, bool]:
    """``(Ts of shape (N, 4, 4), single)`` from one pose ``(4, 4)`` or a batch, or
    MachineError (one line) naming the first bad target.

    A target is a homogeneous transform: finite, last row ``[0, 0, 0, 1]``, rotation
    orthonormal within :data:`ORTHONORMAL_TOL` with determinant +1.
    """
    arr = real_numbers(T, what, "pose entries").astype(float, copy=False)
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
    if N == 1 and type(q0) is np.ndarray and q0.shape == (machine.n,) \
            and q0.dtype == np.float64:                       # the fast path
        values = q0.tolist()
        if all(map(math.isfinite, values)):
            return np.array([[min(max(x, a), b) for x, a, b
                              in zip(values, lo.tolist(), hi.tolist())]])
    if q0 is None:
        Q0 = np.zeros((N, machine.n))
    else:
        arr = real_numbers(q0, f"{machine.name}: q0").astype(float, copy=False)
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


def _random_q(rng: np.random.Generator, count: int, lo: np.ndarray, hi: np.ndarray,
              rot: np.ndarray, length: float) -> np.ndarray:
    """Random joint values within the limits (±π or ±L where there is none)."""
    free = np.where(rot, np.pi, length)
    a = np.where(np.isfinite(lo), lo, np.maximum(-free, np.minimum(hi - 2 * free, -free)))
    b = np.where(np.isfinite(hi), hi, np.minimum(free, np.maximum(lo + 2 * free, free)))
    a = np.where(np.isfinite(lo) | np.isfinite(hi), np.minimum(a, b), a)
    return rng.uniform(a, b, (count, len(lo)))
