"""Jacobians of a machine by the paper's two methods, in either frame.

- :mod:`~reconkin.jacobian.vector`: vector cross products, base frame (eq. 14–17);
- :mod:`~reconkin.jacobian.newton_euler`: velocity propagation, end-effector frame
  (eq. 8–11);
- :mod:`~reconkin.jacobian.frames`: the change of frame between them (eq. 21).

Each formula is written once, in :mod:`reconkin.kinematics`, over any scalar algebra;
:func:`numeric_jacobian` and :func:`symbolic_jacobian` call it with floats and with
SymPy expressions. All Jacobians are geometric, rows ``(v, ω)`` of the last frame's
origin (not a velocity twist).

:func:`check_method` and :func:`check_frame` are :func:`reconkin.options.check_method`
and :func:`reconkin.options.check_frame`, re-exported.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..algebra import FLOAT, sympy_algebra
from ..kinematics import jacobian_columns
from ..model import MachineModel as Machine
from ..options import check_frame, check_geometry, check_method
from ..transforms import joint_weights, numeric_links, symbolic_link_values
from .newton_euler import symbolic_newton_euler_jacobian
from .vector import symbolic_vector_jacobian

if TYPE_CHECKING:
    import sympy as sp

__all__ = [
    "numeric_jacobian", "symbolic_jacobian", "check_method", "check_frame",
    "symbolic_vector_jacobian", "symbolic_newton_euler_jacobian",
]


def numeric_jacobian(machine: Machine, q: np.ndarray, method: str = "vector",
                     frame: "str | int" = "base") -> np.ndarray:
    """Geometric Jacobian at checked ``q``, shape ``(6, n)``, rows ``(v, ω)``.

    ``method`` picks the algorithm (eq. 14–17 or 8–11), ``frame`` the coordinates
    (eq. 21 converts; an integer k: DH frame k, computed there directly).
    """
    check_method(method)
    frame = check_frame(frame, machine.n)
    columns, _ = jacobian_columns(numeric_links(machine, q), joint_weights(machine), FLOAT,
                                  method, frame)
    return np.array(columns).T


def symbolic_jacobian(machine: Machine, method: str = "vector", frame: str = "base",
                      geometry: str = "numeric") -> "sp.Matrix":
    """Symbolic geometric Jacobian, a SymPy ``(6, n)`` Matrix in q1..qn, unsimplified.

    Parameters
    ----------
    machine : Machine
    method : {"vector", "newton-euler"}
    frame : {"base", "end-effector"} or int
        An integer k (0..n): the Jacobian in DH frame k (Khalil and Renaud), computed
        there directly (:func:`reconkin.kinematics.chain_from`).
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    """
    import sympy as sp
    check_method(method)
    frame = check_frame(frame, machine.n)
    check_geometry(geometry)
    columns, _ = jacobian_columns(symbolic_link_values(machine, geometry),
                                  joint_weights(machine), sympy_algebra(), method, frame)
    return sp.Matrix(columns).T
