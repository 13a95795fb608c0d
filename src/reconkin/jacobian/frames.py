"""Change of frame of a Jacobian: base ↔ end-effector (paper eq. 21).

``J_base = diag(⁰R_n, ⁰R_n) · J_ee``, the same rotation applied to the linear rows
and to the angular rows (DESIGN.md: the paper's ``J_V = ⁰R_6 J_NE`` means this 6×6
block matrix). Rows are ``(v, ω)``; the reference point (the origin of the last
frame) does not change, only the coordinates.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

__all__ = ["ee_to_base", "base_to_ee", "symbolic_ee_to_base", "symbolic_base_to_ee"]


def ee_to_base(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``diag(R, R) · J`` for ``J`` of shape ``(6, n)`` and ``R = ⁰R_n`` of shape ``(3, 3)``."""
    return np.vstack((R @ J[:3], R @ J[3:]))


def base_to_ee(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``diag(Rᵀ, Rᵀ) · J``: base-frame ``(6, n)`` Jacobian to end-effector coordinates."""
    return np.vstack((R.T @ J[:3], R.T @ J[3:]))


def symbolic_ee_to_base(J: sp.Matrix, R: sp.Matrix) -> sp.Matrix:
    """Symbolic ``diag(R, R) · J`` (paper eq. 21)."""
    return (R * J[:3, :]).col_join(R * J[3:, :])


def symbolic_base_to_ee(J: sp.Matrix, R: sp.Matrix) -> sp.Matrix:
    """Symbolic ``diag(Rᵀ, Rᵀ) · J``."""
    return (R.T * J[:3, :]).col_join(R.T * J[3:, :])
