"""Recursive Newton–Euler velocity propagation: the Jacobian in the end-effector frame.

The paper's equations 8–11, corrected as in DESIGN.md. With ``R = ^{i-1}R_i`` and
``P = ^{i-1}P_i`` read from the link transform (eq. 12, 13) and ``z = (0, 0, 1)``,
each link maps the velocities of frame i−1 to frame i, in local coordinates::

    ω_i = Rᵀ (ω_{i−1} + R_i q̇_i z)
    v_i = Rᵀ (v_{i−1} + (ω_{i−1} + R_i q̇_i z) × P + T_i q̇_i z)

Both are linear in q̇, so the Jacobian's columns propagate directly: column j of
``(v_i, ω_i)`` is the velocity produced by a unit rate of joint j alone. After the
last link they are the Jacobian in the end-effector frame, rows ``(v, ω)``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..model import Machine
from ..transforms import link_frames, symbolic_links

__all__ = ["newton_euler_jacobian", "symbolic_newton_euler_jacobian"]


def newton_euler_jacobian(machine: Machine, q) -> np.ndarray:
    """End-effector-frame geometric Jacobian by velocity propagation, shape ``(6, n)``.

    Parameters
    ----------
    machine : Machine
    q : ndarray, shape (n,)
        Checked joint variables.

    Returns
    -------
    ndarray, shape (6, n)
        Rows ``(v, ω)`` of the last frame's origin, in the last frame's
        coordinates (paper eq. 10–11 as corrected in DESIGN.md).
    """
    columns: list[list[float]] = []         # per joint: [vx, vy, vz, wx, wy, wz]
    for A, row in zip(link_frames(machine, q), machine.dh):
        r00, r01, r02, Px, r10, r11, r12, Py, r20, r21, r22, Pz = A
        columns.append([0.0, 0.0, 0.0, 0.0, 0.0, 1.0] if row.rot
                       else [0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        for c in columns:
            vx, vy, vz, wx, wy, wz = c
            vx, vy, vz = vx + wy * Pz - wz * Py, vy + wz * Px - wx * Pz, vz + wx * Py - wy * Px
            c[0] = r00 * vx + r10 * vy + r20 * vz   # Rᵀ v
            c[1] = r01 * vx + r11 * vy + r21 * vz
            c[2] = r02 * vx + r12 * vy + r22 * vz
            c[3] = r00 * wx + r10 * wy + r20 * wz   # Rᵀ ω
            c[4] = r01 * wx + r11 * wy + r21 * wz
            c[5] = r02 * wx + r12 * wy + r22 * wz
    return np.array(columns).T


def symbolic_newton_euler_jacobian(machine: Machine, geometry: str = "numeric",
                                   links: list[sp.Matrix] | None = None) -> sp.Matrix:
    """End-effector-frame Jacobian by velocity propagation, a SymPy ``(6, n)`` Matrix.

    The columns are propagated directly (never a velocity differentiated by q̇).

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    links : list of sympy.Matrix, optional
        Precomputed ``^{i-1}A_i``, i = 1..n.

    Returns
    -------
    sympy.Matrix, shape (6, n)
        Rows ``(v, ω)`` in end-effector coordinates, unsimplified.
    """
    A = links if links is not None else symbolic_links(machine, geometry)
    z = sp.Matrix([0, 0, 1])
    zero = sp.zeros(3, 1)
    W: list[sp.Matrix] = []
    V: list[sp.Matrix] = []
    for joint, Ai in zip(machine.joints, A):
        Rt, P = Ai[:3, :3].T, Ai[:3, 3]
        W.append(z if joint.is_rotational else zero)
        V.append(zero if joint.is_rotational else z)
        for j in range(len(W)):
            V[j] = Rt * (V[j] + W[j].cross(P))
            W[j] = Rt * W[j]
    return sp.Matrix.hstack(*[v.col_join(w) for v, w in zip(V, W)])
