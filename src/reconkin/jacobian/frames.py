"""Change of frame of a Jacobian: base ↔ end-effector (paper eq. 21).

``J_base = diag(⁰R_n, ⁰R_n) · J_ee``, the same rotation applied to the linear rows
and to the angular rows (the paper's ``J_V = ⁰R_6 J_NE`` means this 6×6 block
matrix). Rows are ``(v, ω)``; the reference point (the origin of the last frame) does
not change, only the coordinates. The rotation itself is
:func:`reconkin.kinematics.rotate_columns`; these wrap it for SymPy matrices (a numeric Jacobian
changes frame through :func:`reconkin.jacobian.numeric_jacobian`'s ``frame``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..kinematics import rotate_columns

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["symbolic_ee_to_base", "symbolic_base_to_ee"]


def _matrix(J: "sp.Matrix", R: "sp.Matrix", transpose: bool) -> "sp.Matrix":
    import sympy as sp
    columns = [tuple(J[:, k]) for k in range(J.cols)]
    return sp.Matrix(rotate_columns(columns, tuple(R), transpose=transpose)).T


def symbolic_ee_to_base(J: "sp.Matrix", R: "sp.Matrix") -> "sp.Matrix":
    """Symbolic ``diag(R, R) · J`` (paper eq. 21)."""
    return _matrix(J, R, transpose=False)


def symbolic_base_to_ee(J: "sp.Matrix", R: "sp.Matrix") -> "sp.Matrix":
    """Symbolic ``diag(Rᵀ, Rᵀ) · J``."""
    return _matrix(J, R, transpose=True)
