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
for every algebra; these are its numeric and SymPy entry points.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..algebra import FLOAT, sympy_algebra
from ..kinematics import Link, newton_euler_columns
from ..model import MachineModel as Machine
from ..transforms import joint_weights, numeric_links, symbolic_link_values

if TYPE_CHECKING:
    import sympy as sp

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
        coordinates (paper eq. 10–11).
    """
    columns = newton_euler_columns(numeric_links(machine, q), joint_weights(machine), FLOAT)
    return np.array(columns).T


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
