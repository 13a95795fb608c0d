"""Base and tool frames: roll-pitch-yaw rotations, placements, and the screw transform
of a geometric Jacobian from the last DH frame's origin to the tool point.

Conventions
-----------
* ``rpy = (roll, pitch, yaw)`` about **fixed** axes, the URDF convention:
  ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``.
* A placement ``(xyz, rpy)`` is the homogeneous transform ``[[R, xyz], [0, 1]]``.
* Forward kinematics of a machine with frames is ``base · ⁰Tₙ · tool``.
* A geometric Jacobian has rows ``(v, ω)``. Moving the reference point from the origin
  of frame n to the tool point ``p_n + r`` (``r = ⁰Rₙ · p_tool``) keeps ω and changes
  ``v`` to ``v + ω × r``: ``J_tool = [[I, −[r]×], [0, I]] · J_0``; expressing it in the
  world (base-table) frame multiplies both blocks by ``R_base``.

This module imports NumPy only (no SymPy, nothing of the package but the algebras and
the generic kinematics), so
the numeric path stays light. Every function accepts stacks: a Jacobian of shape
``(..., 6, n)`` with rotations ``(..., 3, 3)`` and vectors ``(..., 3)``.

Examples
--------
>>> import numpy as np
>>> R = rpy_to_rotation(0.1, -0.4, 2.0)
>>> np.allclose(rotation_to_rpy(R), (0.1, -0.4, 2.0))
True
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .algebra import FLOAT, Algebra
from .kinematics import cross

__all__ = ["rpy_to_rotation", "rotation_to_rpy", "pose_from_xyzrpy", "placement_matrix",
           "skew",
           "move_jacobian", "rotate_jacobian", "rotation_log", "rotation_vector_between",
           "rotation_log_of", "rotation_between_of"]


def rpy_to_rotation(roll, pitch, yaw) -> np.ndarray:
    """``Rz(yaw) · Ry(pitch) · Rx(roll)`` (radians, fixed axes, URDF), shape ``(3, 3)``,
    or ``(..., 3, 3)`` for array arguments.

    Sines and cosines below 1e-15 become exactly 0, so right angles give exact
    0 and ±1 entries.

    Examples
    --------
    >>> rpy_to_rotation(0, 0, math.pi / 2)
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    def trig(a):
        a = np.asarray(a, dtype=float)
        c, s = np.cos(a), np.sin(a)
        return np.where(np.abs(c) < 1e-15, 0.0, c), np.where(np.abs(s) < 1e-15, 0.0, s)
    (cr, sr), (cp, sp), (cy, sy) = trig(roll), trig(pitch), trig(yaw)
    return np.stack([np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
                     np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
                     np.stack([-sp, cp * sr, cp * cr], -1)], -2) + 0.0


def rotation_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` in radians with ``rpy_to_rotation(*rpy) == R``;
    pitch in [−π/2, π/2]. At gimbal lock (pitch = ±π/2) roll is set to 0."""
    R = np.asarray(R, dtype=float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return (math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0]))


def pose_from_xyzrpy(x, y, z, roll=0.0, pitch=0.0, yaw=0.0) -> np.ndarray:
    """A 4×4 pose from a position and roll, pitch, yaw in rad (:func:`rpy_to_rotation`);
    array arguments give ``(..., 4, 4)``.

    Examples
    --------
    >>> pose_from_xyzrpy(1.0, 2.0, 3.0, yaw=math.pi / 2)[:3, 3]
    array([1., 2., 3.])
    """
    R = rpy_to_rotation(roll, pitch, yaw)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z), R.shape[:-2])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., 0, 3], T[..., 1, 3], T[..., 2, 3] = x, y, z
    T[..., 3, 3] = 1.0
    return T


def placement_matrix(xyz: Sequence[float], rpy_rad: Sequence[float]) -> np.ndarray:
    """The 4×4 transform ``[[rpy_to_rotation(*rpy_rad), xyz], [0, 0, 0, 1]]``."""
    return pose_from_xyzrpy(*(float(v) for v in xyz), *(float(a) for a in rpy_rad))


def placement_arrays(machine) -> "tuple[np.ndarray | None, np.ndarray | None]":
    """``(base, tool)`` of a machine as read-only 4×4 arrays, None for an absent or
    identity placement (:func:`placement_matrix` of each, in the machine's angle
    unit)."""
    out = []
    for placement in (machine.base, machine.tool):
        if placement is None or placement.is_identity:
            out.append(None)
        else:
            T = placement_matrix(placement.xyz, placement.rpy_rad(machine.angle_unit))
            T.flags.writeable = False
            out.append(T)
    return out[0], out[1]


def skew(r: np.ndarray) -> np.ndarray:
    """``[r]×`` with ``[r]× · u = r × u``; ``r`` of shape ``(..., 3)`` gives ``(..., 3, 3)``."""
    r = np.asarray(r, dtype=float)
    S = np.zeros(r.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -r[..., 2], r[..., 1]
    S[..., 1, 0], S[..., 1, 2] = r[..., 2], -r[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -r[..., 1], r[..., 0]
    return S


def move_jacobian(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The geometric Jacobian of the point displaced by ``r`` (same coordinates as J):
    ``[[I, −[r]×], [0, I]] · J``, i.e. ``v ← v + ω × r``. ``J`` ``(..., 6, n)``,
    ``r`` ``(..., 3)``; a new array (the cross product written out: no stack of
    3×3 matrices is built)."""
    out = np.array(J, dtype=float, copy=True)
    r = np.asarray(r, dtype=float)[..., :, None]          # (..., 3, 1)
    wx, wy, wz = out[..., 3, :], out[..., 4, :], out[..., 5, :]
    out[..., 0, :] += wy * r[..., 2, :] - wz * r[..., 1, :]
    out[..., 1, :] += wz * r[..., 0, :] - wx * r[..., 2, :]
    out[..., 2, :] += wx * r[..., 1, :] - wy * r[..., 0, :]
    return out


def rotate_jacobian(J: np.ndarray, R: np.ndarray, transpose: bool = False) -> np.ndarray:
    """``diag(R, R) · J`` (or ``diag(Rᵀ, Rᵀ) · J``): the same Jacobian in other
    coordinates. ``J`` ``(..., 6, n)``, ``R`` ``(..., 3, 3)``."""
    R = np.asarray(R, dtype=float)
    if transpose:
        R = np.swapaxes(R, -1, -2)
    out = np.empty(np.broadcast_shapes(np.shape(J)[:-2], R.shape[:-2]) + np.shape(J)[-2:])
    out[..., :3, :] = R @ J[..., :3, :]
    out[..., 3:, :] = R @ J[..., 3:, :]
    return out


def rotation_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector ``θ·u`` (θ in [0, π]) of the rotation matrix ``R``:
    ``R = exp([θu]×)``. Robust near θ = 0 and θ = π (:func:`rotation_log_of`)."""
    R = np.asarray(R, dtype=float)
    return np.array(rotation_log_of(FLOAT, R.ravel().tolist()))


def rotation_vector_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The shortest rotation vector turning the unit vector ``a`` into ``b``:
    ``θ · (a × b)/|a × b|``, θ the angle between them (0 when they coincide; about an
    axis perpendicular to ``a`` when they are opposite; :func:`rotation_between_of`)."""
    a = np.asarray(a, dtype=float).tolist()
    b = np.asarray(b, dtype=float).tolist()
    return np.array(rotation_between_of(FLOAT, a, b))


# --- the one definition of each, for any numeric algebra ------------------------------
#
# Run over floats (above), NumPy arrays (a batch of task errors, reconkin.tasks) and C
# expressions (the compiled solver of reconkin.ik), as the kinematics are.

def rotation_log_of(alg: Algebra, M: Sequence) -> tuple:
    """:func:`rotation_log` of the rotation ``M`` (9 scalars, row-major) in the
    numeric algebra ``alg`` (:mod:`reconkin.algebra`): 3 scalars."""
    v = (0.5 * (M[7] - M[5]), 0.5 * (M[2] - M[6]), 0.5 * (M[3] - M[1]))
    s = alg.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    c = 0.5 * (M[0] + M[4] + M[8] - 1.0)
    c, = alg.where(c > 1.0, lambda: (1.0,),
                   lambda: alg.where(c < -1.0, lambda: (-1.0,), lambda: (c,)))
    angle = alg.atan2(s, c)

    def small() -> tuple:
        f, = alg.where(s > 0.0, lambda: (angle / s,), lambda: (0.0,))
        return v[0] * f, v[1] * f, v[2] * f

    def half_turn() -> tuple:        # the axis from the symmetric part, R + I = 2 u uᵀ at π
        d = 1.0 - c
        B = [[(0.5 * (M[3 * i + j] + M[3 * j + i]) - (c if i == j else 0.0)) / d
              for j in range(3)] for i in range(3)]
        one = B[1][1] > B[0][0]                    # the largest diagonal entry, the
        top, = alg.where(one, lambda: (B[1][1],), lambda: (B[0][0],))  # first of equals
        two = B[2][2] > top
        col = alg.where(two, lambda: (B[0][2], B[1][2], B[2][2]),
                        lambda: alg.where(one, lambda: (B[0][1], B[1][1], B[2][1]),
                                          lambda: (B[0][0], B[1][0], B[2][0])))
        top, = alg.where(two, lambda: (B[2][2],), lambda: (top,))
        top, = alg.where(top > 1e-300, lambda: (top,), lambda: (1e-300,))
        r = alg.sqrt(top)
        u = (col[0] / r, col[1] / r, col[2] / r)
        u = alg.where(u[0] * v[0] + u[1] * v[1] + u[2] * v[2] < 0.0,
                      lambda: (-u[0], -u[1], -u[2]), lambda: u)
        return u[0] * angle, u[1] * angle, u[2] * angle

    return alg.where((s > 1e-6) | (c > 0.0), small, half_turn)


def rotation_between_of(alg: Algebra, a: Sequence, b: Sequence) -> tuple:
    """:func:`rotation_vector_between` of the unit vectors ``a`` and ``b`` (3 scalars
    each) in the numeric algebra ``alg``: 3 scalars."""
    u = cross(a, b)
    s = alg.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    def general() -> tuple:
        f = alg.atan2(s, c) / s
        return u[0] * f, u[1] * f, u[2] * f

    def opposite() -> tuple:             # about an axis perpendicular to a
        angle = alg.atan2(s, c)
        m = (abs(a[0]), abs(a[1]), abs(a[2]))
        one = m[1] < m[0]                # the smallest component, the first of equals
        least, = alg.where(one, lambda: (m[1],), lambda: (m[0],))
        e = alg.where(m[2] < least, lambda: (0.0, 0.0, 1.0),
                      lambda: alg.where(one, lambda: (0.0, 1.0, 0.0),
                                        lambda: (1.0, 0.0, 0.0)))
        p = cross(a, e)
        r = alg.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        return p[0] / r * angle, p[1] / r * angle, p[2] / r * angle

    return alg.where(s > 1e-12, general,
                     lambda: alg.where(c > 0.0, lambda: (0.0, 0.0, 0.0), opposite))
