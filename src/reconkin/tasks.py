"""Task spaces: which rows of the geometric Jacobian a task needs, and a pose's task error.

========== ==== ===============================================================
task       rows what
========== ==== ===============================================================
pose       6    ``(vx, vy, vz, ωx, ωy, ωz)`` of the tool point, as today
position   3    ``(vx, vy, vz)`` of the tool point
tool-axis  5    5-axis machining: the tool point's velocity and the motion of the
                tool axis ``z_t``, without the spin about it (see below)
========== ==== ===============================================================

Rows and frames of ``tool-axis`` (the Jacobian is the geometric one, rows ``(v, ω)``):

* ``frame="end-effector"``: in the tool frame, ``(vx, vy, vz, ωx, ωy)``: the 6-row
  tool-frame Jacobian without its last row (ω about the tool's own z axis).
* ``frame="base"``: ``(vx, vy, vz)`` in the world frame, then the two components of
  the tool axis' rate ``ż_t = ω × z_t`` along the tool's x and y axes (world vectors
  perpendicular to ``z_t``): ``x_t · ż_t = ω · y_t`` and ``y_t · ż_t = −ω · x_t``. So
  ``dz_t = x_t (row 4 · dq) + y_t (row 5 · dq)`` to first order. These two rows are
  ``(ω_ty, −ω_tx)``, the tool frame's angular rows turned by −90° about z_t, so both
  frames have the same rank and singular values.

:func:`task_error` gives the matching error of a pose (for inverse kinematics by
``dq = pinv(J_task) · e``).

Examples
--------
>>> check_task("tool-axis")
'tool-axis'
>>> task_rows("position")
3
"""

from __future__ import annotations

import numpy as np

from .frames import rotation_log, rotation_vector_between
from .options import check_option

__all__ = ["TASKS", "check_task", "task_rows", "select_rows", "task_error"]

#: The task spaces of :meth:`reconkin.Machine.jacobian` (``task=``).
TASKS: tuple[str, ...] = ("pose", "position", "tool-axis")

_ROWS = {"pose": 6, "position": 3, "tool-axis": 5}


def check_task(task: object) -> str:
    """``task`` if it is one of :data:`TASKS`, else MachineError naming ``task``."""
    return check_option("task", task, TASKS)


def task_rows(task: str) -> int:
    """Number of rows of the task Jacobian of ``task``."""
    return _ROWS[check_task(task)]


def select_rows(J: np.ndarray, task: str, frame: str, R_tool: np.ndarray | None = None
                ) -> np.ndarray:
    """The task Jacobian from the 6-row geometric Jacobian of the tool point.

    Parameters
    ----------
    J : ndarray, shape (..., 6, n)
        Rows ``(v, ω)`` in the coordinates ``frame`` names (world or tool frame).
    task : {"pose", "position", "tool-axis"}
    frame : {"base", "end-effector"}
    R_tool : ndarray, shape (..., 3, 3)
        World rotation of the tool frame; needed for ``tool-axis`` with
        ``frame="base"`` only (the rows along x_t, y_t of the module docstring).

    Returns
    -------
    ndarray, shape (..., rows, n)
    """
    task = check_task(task)
    if task == "pose":
        return J
    if task == "position":
        return J[..., :3, :].copy()
    if frame == "end-effector":
        return J[..., :5, :].copy()
    out = np.empty(J.shape[:-2] + (5, J.shape[-1]))
    out[..., :3, :] = J[..., :3, :]
    x, y = R_tool[..., :, 0], R_tool[..., :, 1]          # world vectors (..., 3)
    w = J[..., 3:, :]                                    # (..., 3, n)
    out[..., 3, :] = np.einsum("...i,...in->...n", y, w)     # x_t · (ω × z_t) = ω · y_t
    out[..., 4, :] = -np.einsum("...i,...in->...n", x, w)    # y_t · (ω × z_t) = −ω · x_t
    return out


def task_error(T: np.ndarray, T_target: np.ndarray, task: str = "pose",
               frame: str = "base") -> np.ndarray:
    """The error from the tool pose ``T`` to ``T_target`` (4×4, world frame), in the
    rows of the task Jacobian (``J_task · dq ≈ error`` for a small step).

    * ``position``: ``p* − p``, 3 values (world frame; tool frame for
      ``frame="end-effector"``).
    * ``pose``: ``(p* − p, log(R* Rᵀ))``: position error and the rotation vector
      taking R to R*, in the world frame (both rotated by Rᵀ for ``end-effector``).
    * ``tool-axis``: position error, then the rotation vector ``w`` that turns the
      tool axis ``z`` into ``z*`` by the shortest way (perpendicular to z), as the
      rows of :func:`select_rows`: ``(x_t·(w × z), y_t·(w × z)) = (w·y_t, −w·x_t)``
      for ``base``, the tool frame's ``(w_x, w_y)`` for ``end-effector``. The spin
      about the tool axis is not an error.

    Examples
    --------
    >>> import numpy as np
    >>> T = np.eye(4); Tt = np.eye(4); Tt[:3, 3] = [1, 2, 3]
    >>> task_error(T, Tt, "position")
    array([1., 2., 3.])
    """
    task = check_task(task)
    T = np.asarray(T, dtype=float)
    T_target = np.asarray(T_target, dtype=float)
    R, Rt = T[:3, :3], T_target[:3, :3]
    dp = T_target[:3, 3] - T[:3, 3]
    ee = frame == "end-effector"
    if ee:
        dp = R.T @ dp
    if task == "position":
        return dp
    if task == "pose":
        w = rotation_log(Rt @ R.T)
        return np.concatenate([dp, R.T @ w if ee else w])
    w = rotation_vector_between(R[:, 2], Rt[:, 2])
    if ee:
        w_tool = R.T @ w
        return np.concatenate([dp, w_tool[:2]])
    return np.concatenate([dp, [w @ R[:, 1], -(w @ R[:, 0])]])
