"""The vector cross-product method: the Jacobian in the base frame (paper eq. 14–17).

Column i of the geometric Jacobian, rows ``(v, ω)``, all vectors in base coordinates::

    R joint:  [ z_{i-1} × (p_n − p_{i-1}) ;  z_{i-1} ]
    T joint:  [ z_{i-1}                   ;  0       ]

``z_{i-1}`` is the third column of ``^0R_{i-1}`` (eq. 16) and ``p_j`` the origin of
frame j, read from the chain of link transforms (eq. 17). The formula itself is
:func:`reconkin.kinematics.vector_columns`, written once for every algebra; these are
its numeric and SymPy entry points.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..algebra import FLOAT, sympy_algebra
from ..kinematics import Frame, vector_columns
from ..model import MachineModel as Machine
from ..transforms import chain_frames, joint_weights, symbolic_chain

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["vector_jacobian", "symbolic_vector_jacobian"]


def vector_jacobian(machine: Machine, q, frames: list[Frame] | None = None) -> np.ndarray:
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
    return np.array(vector_columns(T, joint_weights(machine), FLOAT)).T


def symbolic_vector_jacobian(machine: Machine, geometry: str = "numeric",
                             frames: list[Frame] | None = None) -> "sp.Matrix":
    """Base-frame Jacobian by vector cross products, as a SymPy ``(6, n)`` Matrix.

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    frames : list of 12-tuples, optional
        Precomputed :func:`reconkin.transforms.symbolic_chain` (to share it).

    Returns
    -------
    sympy.Matrix, shape (6, n)
        Rows ``(v, ω)`` in base coordinates (paper eq. 14–17), unsimplified.
    """
    import sympy as sp
    T = frames if frames is not None else symbolic_chain(machine, geometry)
    return sp.Matrix(vector_columns(T, joint_weights(machine), sympy_algebra())).T
