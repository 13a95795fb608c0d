"""Results of the inverse kinematics: one solution, a batch, the residuals."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..support.display import Table, Tabular, number

__all__ = ["Residual", "IKSolution", "IKBatch", "IKSolutions", "IKSolutionsBatch"]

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
    joints : tuple of str
        The joints' names (the machine's, e.g. ``("X", "Y", "Z", "C", "A")``), for
        the table; empty: ``q1`` … ``qn``.
    """

    q: np.ndarray
    success: bool
    iterations: int
    residual: Residual
    reason: str
    joints: tuple = ()

    def _table(self) -> Table:
        """The joint values as a table (``str()``, notebooks), the outcome above."""
        title = (f"IK solution: {'success' if self.success else 'failed'} "
                 f"({self.reason}), {self.iterations} iterations, residual position "
                 f"{number(self.residual.position, 3)}, angle "
                 f"{number(self.residual.angle, 3)} rad")
        return Table(title, ("joint", "q"),
                     [(self.joints[k - 1] if k <= len(self.joints) else f"q{k}",
                       number(v, 10)) for k, v in enumerate(self.q, start=1)])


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




@dataclass(frozen=True)
class IKSolutions(Tabular):
    """The result of :func:`reconkin.ik.ikine_all`: every solution found of one target.

    Attributes
    ----------
    q : ndarray, shape (k, n)
        The solutions (rad for R joints, length unit for T joints), sorted.
    branch : tuple of str, length k
        A short distinct label per solution (:func:`reconkin.ik.labels.labels`).
    method : str
        ``"numeric"``: the solver from many starts (it may miss a solution).
    singular : str or None
        None, or one line when the target lies on a singular set (infinitely many
        solutions): the joints that are free together and a sample solution.
    """

    q: np.ndarray
    branch: tuple
    method: str
    singular: str | None

    def __len__(self) -> int:
        return len(self.branch)

    def _table(self) -> Table:
        """One row per solution (``str()``, notebooks)."""
        title = f"IK solutions: {len(self)} ({self.method})"
        if self.singular:
            title += f"; {self.singular}"
        return Table(title, ("branch", "q"),
                     [(b, ", ".join(number(v, 6) for v in q))
                      for b, q in zip(self.branch, self.q)])


@dataclass(frozen=True)
class IKSolutionsBatch(Tabular):
    """The result of :func:`reconkin.ik.ikine_all_batch`: every solution found of each
    of N targets.

    Attributes
    ----------
    q : ndarray, shape (N, K, n)
        Target i's solutions in ``q[i, :count[i]]``, NaN after them (K: the most
        solutions of a target).
    count : ndarray of int, shape (N,)
    branch : ndarray of str, shape (N, K)
        Labels as in :class:`IKSolutions`, ``""`` after the last solution.
    method : str
    singular : tuple of (str or None), length N
    """

    q: np.ndarray
    count: np.ndarray
    branch: np.ndarray
    method: str
    singular: tuple

    def __len__(self) -> int:
        return len(self.count)

    def _table(self) -> Table:
        """One row per target (``str()``, notebooks)."""
        rows = [(str(i), str(int(c)), " ".join(self.branch[i, :c]),
                 self.singular[i] or "") for i, c in enumerate(self.count)]
        return Table(f"IK solutions of {len(self)} targets ({self.method})",
                     ("target", "solutions", "branches", "singular"), rows)
