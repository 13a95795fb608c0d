"""Results of the inverse kinematics: one solution, a batch, the residuals."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..support.display import Table, Tabular, number

__all__ = ["Residual", "IKSolution", "IKBatch"]

# --- results ---------------------------------------------------------------------

class Residual(NamedTuple):
    """What is left of the error: ``position`` in the length unit, ``angle`` in rad."""

    position: float
    angle: float


@dataclass(frozen=True)
class IKSolution(Tabular):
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
        ``"converged"``, or why not: the attempts made, the best residuals, and
        which failure it is (beyond the machine's reach, blocked by the joint limit
        of a joint, not converged near a singularity, or not converged; see
        :mod:`reconkin.ik.reasons`).
    """

    q: np.ndarray
    success: bool
    iterations: int
    residual: Residual
    reason: str

    def _table(self) -> Table:
        """The joint values as a table (``str()``, notebooks), the outcome above."""
        title = (f"IK solution: {'success' if self.success else 'failed'} "
                 f"({self.reason}), {self.iterations} iterations, residual position "
                 f"{number(self.residual.position, 3)}, angle "
                 f"{number(self.residual.angle, 3)} rad")
        return Table(title, ("joint", "q"),
                     [(f"q{k}", number(v, 10)) for k, v in enumerate(self.q, start=1)])


@dataclass(frozen=True)
class IKBatch(Tabular):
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

    def _table(self) -> Table:
        """One row per target (``str()``, notebooks; a long batch shows its first
        and last rows)."""
        rows = [(str(k), "yes" if self.success[k] else "no", str(int(self.iterations[k])),
                 number(self.residual_position[k], 3), number(self.residual_angle[k], 3),
                 ", ".join(number(v, 4) for v in self.q[k])) for k in range(len(self))]
        title = (f"IK batch: {int(np.sum(self.success))} of {len(self)} targets solved")
        return Table(title, ("target", "success", "iterations", "residual position",
                             "residual angle [rad]", "q"), rows)


