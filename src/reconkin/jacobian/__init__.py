"""Jacobians of a machine by the paper's two methods, in either frame.

- :mod:`~reconkin.jacobian.vector`: vector cross products, base frame (eq. 14–17);
- :mod:`~reconkin.jacobian.newton_euler`: velocity propagation, end-effector frame
  (eq. 8–11);
- :mod:`~reconkin.jacobian.frames`: the change of frame between them (eq. 21).

All Jacobians are geometric, rows ``(v, ω)`` of the last frame's origin.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..errors import MachineError
from ..model import FRAMES, METHODS, Machine
from ..transforms import GEOMETRIES, chain_frames, symbolic_frames, symbolic_links
from .frames import base_to_ee, ee_to_base, symbolic_base_to_ee, symbolic_ee_to_base
from .newton_euler import newton_euler_jacobian, symbolic_newton_euler_jacobian
from .vector import symbolic_vector_jacobian, vector_jacobian

__all__ = [
    "numeric_jacobian", "symbolic_jacobian", "check_method", "check_frame",
    "vector_jacobian", "newton_euler_jacobian", "symbolic_vector_jacobian",
    "symbolic_newton_euler_jacobian", "ee_to_base", "base_to_ee",
]


def check_method(method: str) -> str:
    """Return ``method`` or raise MachineError listing the valid ones."""
    if method not in METHODS:
        raise MachineError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    return method


def check_frame(frame: str) -> str:
    """Return ``frame`` or raise MachineError listing the valid ones."""
    if frame not in FRAMES:
        raise MachineError(f"unknown frame {frame!r}: expected one of {', '.join(FRAMES)}")
    return frame


def numeric_jacobian(machine: Machine, q: np.ndarray, method: str = "vector",
                     frame: str = "base") -> np.ndarray:
    """Geometric Jacobian at checked ``q``, shape ``(6, n)``, rows ``(v, ω)``.

    ``method`` picks the algorithm, ``frame`` the coordinates (eq. 21 converts).
    """
    check_method(method)
    check_frame(frame)
    if method == "vector":
        frames = chain_frames(machine, q)
        J = vector_jacobian(machine, q, frames=frames)
        return J if frame == "base" else base_to_ee(J, _rotation(frames[-1]))
    J = newton_euler_jacobian(machine, q)
    if frame == "end-effector":
        return J
    return ee_to_base(J, _rotation(chain_frames(machine, q)[-1]))


def _rotation(frame: tuple[float, ...]) -> np.ndarray:
    """The rotation, shape ``(3, 3)``, of a 12-tuple frame from ``chain_frames``."""
    return np.array(frame).reshape(3, 4)[:, :3]


def symbolic_jacobian(machine: Machine, method: str = "vector", frame: str = "base",
                      geometry: str = "numeric") -> sp.Matrix:
    """Symbolic geometric Jacobian, a SymPy ``(6, n)`` Matrix in q1..qn, unsimplified.

    Parameters
    ----------
    machine : Machine
    method : {"vector", "newton-euler"}
    frame : {"base", "end-effector"}
    geometry : {"numeric", "symbolic"}
        See :func:`reconkin.transforms.symbolic_frames`.
    """
    check_method(method)
    check_frame(frame)
    if geometry not in GEOMETRIES:
        raise MachineError(f"unknown geometry {geometry!r}: expected 'numeric' or 'symbolic'")
    links = symbolic_links(machine, geometry)
    frames = symbolic_frames(machine, geometry, links=links)
    R = frames[-1][:3, :3]
    if method == "vector":
        J = symbolic_vector_jacobian(machine, geometry, frames=frames)
        return J if frame == "base" else symbolic_base_to_ee(J, R)
    J = symbolic_newton_euler_jacobian(machine, geometry, links=links)
    return J if frame == "end-effector" else symbolic_ee_to_base(J, R)
