"""Recursive Newton–Euler velocity propagation: the Jacobian in the end-effector frame.

The paper's equations 8–11, equation 11 read consistently (a translational joint adds
no angular velocity). With ``R = ^{i-1}R_i`` and ``P = ^{i-1}P_i`` read from the link
transform (eq. 12, 13) and ``z = (0, 0, 1)``, each link maps the velocities of frame
i−1 to frame i, in local coordinates::

    ω_i = Rᵀ (ω_{i−1} + R_i q̇_i z)
    v_i = Rᵀ (v_{i−1} + (ω_{i−1} + R_i q̇_i z) × P + T_i q̇_i z)

Both are linear in q̇, so the Jacobian's columns propagate directly: column j of
``(v_i, ω_i)`` is the velocity produced by a unit rate of joint j alone. After the
last link they are the Jacobian in the end-effector frame, rows ``(v, ω)``. The
propagation itself is :func:`reconkin.kinematics.newton_euler_columns`, written once
for every algebra; this is its SymPy entry point (the numeric one is
:func:`reconkin.jacobian.numeric_jacobian`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..algebra import sympy_algebra
from ..kinematics import Link, newton_euler_columns
from ..model import MachineModel as Machine
from ..transforms import joint_weights, symbolic_link_values

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["symbolic_newton_euler_jacobian"]


def symbolic_newton_euler_jacobian(machine: Machine, geometry: str = "numeric",
                                   links: list[Link] | None = None) -> "sp.Matrix":
    """End-effector-frame Jacobian by velocity propagation, a SymPy ``(6, n)`` Matrix.

    The columns are propagated directly (never a velocity differentiated by q̇).

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    links : list of Link, optional
        Precomputed :func:`reconkin.transforms.symbolic_link_values`.

    Returns
    -------
    sympy.Matrix, shape (6, n)
        Rows ``(v, ω)`` in end-effector coordinates, unsimplified.
    """
    import sympy as sp
    A = links if links is not None else symbolic_link_values(machine, geometry)
    return sp.Matrix(newton_euler_columns(A, joint_weights(machine), sympy_algebra())).T
