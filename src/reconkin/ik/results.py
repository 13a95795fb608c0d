"""Results of the inverse kinematics: one solution, a batch, the residuals."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


__all__ = ["Residual", "IKSolution", "IKBatch"]

# --- results ---------------------------------------------------------------------

class Residual(NamedTuple):
    """What is left of the error: ``position`` in the length unit, ``angle`` in rad."""

    position: float
    angle: float


@dataclass(frozen=True)
class IKSolution:
    """The result of :func:`ikine`.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint values (rad for R joints, length unit for T joints): the solution, or
        the best found when ``success`` is False.
    success : bool
        The residual is within the tolerances and q within the limits.
    iterations : int
        Iterations over all attempts.
    residual : Residual
        ``(position, angle)``: position error in the length unit, angle error in rad
        (0 for the position task).
    reason : str
        ``"converged"``, or why not.
    """

    q: np.ndarray
    success: bool
    iterations: int
    residual: Residual
    reason: str


@dataclass(frozen=True)
class IKBatch:
    """The result of :func:`ikine_batch`: arrays over the N targets.

    Attributes
    ----------
    q : ndarray, shape (N, n)
    success : ndarray of bool, shape (N,)
    iterations : ndarray of int, shape (N,)
    residual_position : ndarray, shape (N,)
        Length unit.
    residual_angle : ndarray, shape (N,)
        rad (0 for the position task).
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    residual_position: np.ndarray
    residual_angle: np.ndarray

    def __len__(self) -> int:
        return len(self.success)


