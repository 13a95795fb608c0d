"""The vector cross-product method: the Jacobian in the base frame (paper eq. 14–17).

Column i of the geometric Jacobian, rows ``(v, ω)``, all vectors in base coordinates::

    R joint:  [ z_{i-1} × (p_n − p_{i-1}) ;  z_{i-1} ]
    T joint:  [ z_{i-1}                   ;  0       ]

``z_{i-1}`` is the third column of ``^0R_{i-1}`` (eq. 16) and ``p_j`` the origin of
frame j, read from the chain of link transforms (eq. 17).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..model import Machine
from ..transforms import chain_frames, symbolic_frames

__all__ = ["vector_jacobian", "symbolic_vector_jacobian"]


def vector_jacobian(machine: Machine, q, frames: list[tuple[float, ...]] | None = None
                    ) -> np.ndarray:
    """Base-frame geometric Jacobian by vector cross products, shape ``(6, n)``.

    Parameters
    ----------
    machine : Machine
    q : ndarray, shape (n,)
        Checked joint variables.
    frames : list of 12-tuples, optional
        ``chain_frames(machine, q)`` if the caller has it already.

    Returns
    -------
    ndarray, shape (6, n)
        Rows ``(v, ω)`` in base coordinates (paper eq. 14–15).
    """
    T = frames if frames is not None else chain_frames(machine, q)  # n+1 frames
    px, py, pz = T[-1][3], T[-1][7], T[-1][11]
    columns = []
    for Ti, row in zip(T, machine.dh):
        zx, zy, zz = Ti[2], Ti[6], Ti[10]     # z_{i-1}
        if row.rot:
            rx, ry, rz = px - Ti[3], py - Ti[7], pz - Ti[11]
            columns.append((zy * rz - zz * ry, zz * rx - zx * rz, zx * ry - zy * rx,
                            zx, zy, zz))
        else:
            columns.append((zx, zy, zz, 0.0, 0.0, 0.0))
    return np.array(columns).T


def symbolic_vector_jacobian(machine: Machine, geometry: str = "numeric",
                             frames: list[sp.Matrix] | None = None) -> sp.Matrix:
    """Base-frame Jacobian by vector cross products, as a SymPy ``(6, n)`` Matrix.

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    frames : list of sympy.Matrix, optional
        Precomputed ``^0T_i``, i = 0..n (to share them with other work).

    Returns
    -------
    sympy.Matrix, shape (6, n)
        Rows ``(v, ω)`` in base coordinates (paper eq. 14–17), unsimplified.
    """
    T = frames if frames is not None else symbolic_frames(machine, geometry)
    p_n = T[-1][:3, 3]
    columns = []
    for i, joint in enumerate(machine.joints):
        z = T[i][:3, 2]
        if joint.is_rotational:
            columns.append(z.cross(p_n - T[i][:3, 3]).col_join(z))
        else:
            columns.append(z.col_join(sp.zeros(3, 1)))
    return sp.Matrix.hstack(*columns)
