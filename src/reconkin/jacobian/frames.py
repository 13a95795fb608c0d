"""Change of frame of a Jacobian: base ↔ end-effector (paper eq. 21).

``J_base = diag(⁰R_n, ⁰R_n) · J_ee``, the same rotation applied to the linear rows
and to the angular rows (the paper's ``J_V = ⁰R_6 J_NE`` means this 6×6 block
matrix). Rows are ``(v, ω)``; the reference point (the origin of the last frame) does
not change, only the coordinates. The rotation itself is
:func:`reconkin.kinematics.rotate_columns`; these wrap it for arrays and matrices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..kinematics import rotate_columns

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["ee_to_base", "base_to_ee", "symbolic_ee_to_base", "symbolic_base_to_ee"]


def _array(J: np.ndarray, R: np.ndarray, transpose: bool) -> np.ndarray:
    J, R = np.asarray(J, dtype=float), np.asarray(R, dtype=float)
    return np.array(rotate_columns(list(J.T), tuple(R.ravel()), transpose=transpose)
                    ).reshape(J.shape[1], 6).T


def ee_to_base(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``diag(R, R) · J`` for ``J`` of shape ``(6, n)`` and ``R = ⁰R_n`` of shape ``(3, 3)``."""
    return _array(J, R, transpose=False)


def base_to_ee(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``diag(Rᵀ, Rᵀ) · J``: base-frame ``(6, n)`` Jacobian to end-effector coordinates."""
    return _array(J, R, transpose=True)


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
