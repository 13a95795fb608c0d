"""The vector cross-product method: the Jacobian in the base frame (paper eq. 14–17).

Column i of the geometric Jacobian, rows ``(v, ω)``, all vectors in base coordinates::

    R joint:  [ z_{i-1} × (p_n − p_{i-1}) ;  z_{i-1} ]
    T joint:  [ z_{i-1}                   ;  0       ]

``z_{i-1}`` is the third column of ``^0R_{i-1}`` (eq. 16) and ``p_j`` the origin of
frame j, read from the chain of link transforms (eq. 17). The formula itself is
:func:`reconkin.kinematics.vector_columns`, written once for every algebra; these are
this is its SymPy entry point (the numeric one is
:func:`reconkin.jacobian.numeric_jacobian`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..algebra import sympy_algebra
from ..kinematics import Frame, vector_columns
from ..model import MachineModel as Machine
from ..transforms import joint_weights, symbolic_chain

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["symbolic_vector_jacobian"]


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
