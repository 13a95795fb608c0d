"""Task spaces: which rows of the geometric Jacobian a task needs, and a pose's task error.

========== ==== ===============================================================
task       rows what
========== ==== ===============================================================
pose       6    ``(vx, vy, vz, ωx, ωy, ωz)`` of the tool point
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

import math

import numpy as np

from .frames import rotation_log, rotation_vector_between
from .errors import MachineError
from .options import check_frame, check_option

__all__ = ["TASKS", "check_task", "task_rows", "select_rows", "task_error",
           "task_error_batch", "error_rows"]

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
    frame = check_frame(frame)
    if task == "pose":
        return J
    if task == "position":
        return J[..., :3, :].copy()
    if frame == "end-effector":
        return J[..., :5, :].copy()
    if R_tool is None:
        raise MachineError("select_rows: the tool-axis rows in the base frame need R_tool, "
                           "the world rotation of the tool frame")
    out = np.empty(J.shape[:-2] + (5, J.shape[-1]))
    out[..., :3, :] = J[..., :3, :]
    x, y = R_tool[..., :, 0], R_tool[..., :, 1]          # world vectors (..., 3)
    w = J[..., 3:, :]                                    # (..., 3, n)
    out[..., 3, :] = np.einsum("...i,...in->...n", y, w)     # x_t · (ω × z_t) = ω · y_t
    out[..., 4, :] = -np.einsum("...i,...in->...n", x, w)    # y_t · (ω × z_t) = −ω · x_t
    return out


def error_rows(R: tuple, p: tuple, Rt: tuple, pt: tuple, task: str) -> tuple:
    """:func:`task_error` in the world frame, with plain floats: the core that the
    array versions and the inverse kinematics (:mod:`reconkin.ik`, per iteration)
    share.

    ``R``, ``Rt``: rotations of the pose and the target, 9 floats row-major; ``p``,
    ``pt``: positions, 3 floats. Returns a tuple of 3 (position), 6 (pose) or 5
    (tool-axis) floats, the rows of :func:`task_error` with ``frame="base"``.
    ``task`` is not checked here.
    """
    dp = (pt[0] - p[0], pt[1] - p[1], pt[2] - p[2])
    if task == "position":
        return dp
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    if task == "pose":
        t00, t01, t02, t10, t11, t12, t20, t21, t22 = Rt
        m01 = t00 * r10 + t01 * r11 + t02 * r12       # M = R* Rᵀ: M_ij = R*_i · R_j
        m02 = t00 * r20 + t01 * r21 + t02 * r22
        m10 = t10 * r00 + t11 * r01 + t12 * r02
        m12 = t10 * r20 + t11 * r21 + t12 * r22
        m20 = t20 * r00 + t21 * r01 + t22 * r02
        m21 = t20 * r10 + t21 * r11 + t22 * r12
        trace = (t00 * r00 + t01 * r01 + t02 * r02 + t10 * r10 + t11 * r11 + t12 * r12
                 + t20 * r20 + t21 * r21 + t22 * r22)
        vx, vy, vz = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)
        s = math.sqrt(vx * vx + vy * vy + vz * vz)
        c = 0.5 * (trace - 1.0)
        if s > 1e-6 or c > 0:
            f = math.atan2(s, c) / s if s > 0 else 0.0
            return dp + (vx * f, vy * f, vz * f)
        M = np.array(Rt, dtype=float).reshape(3, 3) @ np.array(R, dtype=float).reshape(3, 3).T
        return dp + tuple(rotation_log(M).tolist())          # near a half turn
    zx, zy, zz = r02, r12, r22                                # tool axis z, target z*
    tx, ty, tz = Rt[2], Rt[5], Rt[8]
    ux, uy, uz = zy * tz - zz * ty, zz * tx - zx * tz, zx * ty - zy * tx
    s = math.sqrt(ux * ux + uy * uy + uz * uz)
    if s > 1e-12:
        f = math.atan2(s, zx * tx + zy * ty + zz * tz) / s
        wx, wy, wz = ux * f, uy * f, uz * f
    else:
        wx, wy, wz = rotation_vector_between((zx, zy, zz), (tx, ty, tz)).tolist()
    return dp + (wx * r01 + wy * r11 + wz * r21, -(wx * r00 + wy * r10 + wz * r20))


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
    frame = check_frame(frame)
    T = np.asarray(T, dtype=float)
    T_target = np.asarray(T_target, dtype=float)
    R = T[:3, :3]
    rows = np.array(error_rows(tuple(R.ravel().tolist()), tuple(T[:3, 3].tolist()),
                               tuple(T_target[:3, :3].ravel().tolist()),
                               tuple(T_target[:3, 3].tolist()), task))
    if frame != "end-effector":
        return rows
    out = rows.copy()
    out[:3] = R.T @ rows[:3]
    if task == "pose":
        out[3:] = R.T @ rows[3:]
    elif task == "tool-axis":              # (w·x_t, w·y_t) from (w·y_t, −w·x_t)
        out[3], out[4] = -rows[4], rows[3]
    return out


def task_error_batch(T: np.ndarray, T_target: np.ndarray, task: str = "pose"
                     ) -> np.ndarray:
    """:func:`task_error` (``frame="base"``) of N poses at once: ``T`` and
    ``T_target`` of shape ``(N, 4, 4)``, result ``(N, rows)``, vectorised (the rows
    near a half turn, where the axis comes from the symmetric part, one by one).

    Examples
    --------
    >>> import numpy as np
    >>> T = np.stack([np.eye(4)] * 2); Tt = T.copy(); Tt[1, :3, 3] = [1, 2, 3]
    >>> task_error_batch(T, Tt, "position")
    array([[0., 0., 0.],
           [1., 2., 3.]])
    """
    task = check_task(task)
    T = np.asarray(T, dtype=float)
    T_target = np.asarray(T_target, dtype=float)
    dp = T_target[:, :3, 3] - T[:, :3, 3]
    if task == "position":
        return dp
    R, Rt = T[:, :3, :3], T_target[:, :3, :3]
    if task == "pose":
        M = Rt @ np.swapaxes(R, 1, 2)
        v = 0.5 * np.stack([M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0],
                            M[:, 1, 0] - M[:, 0, 1]], axis=1)
        c = 0.5 * (M[:, 0, 0] + M[:, 1, 1] + M[:, 2, 2] - 1.0)
        limit = 1e-6
    else:
        z, zt = R[:, :, 2], Rt[:, :, 2]
        v = np.cross(z, zt)
        c = (z * zt).sum(axis=1)
        limit = 1e-12
    s = np.sqrt((v * v).sum(axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        w = v * np.where(s > 0, np.arctan2(s, c) / s, 0.0)[:, None]
    if task == "pose":
        out = np.concatenate([dp, w], axis=1)
        odd = np.flatnonzero((s <= limit) & (c <= 0))
    else:
        out = np.empty((len(T), 5))
        out[:, :3] = dp
        out[:, 3] = (w * R[:, :, 1]).sum(axis=1)
        out[:, 4] = -(w * R[:, :, 0]).sum(axis=1)
        odd = np.flatnonzero(s <= limit)
    for k in odd:                              # the scalar core's special branches
        out[k] = error_rows(tuple(R[k].ravel().tolist()), tuple(T[k, :3, 3].tolist()),
                            tuple(Rt[k].ravel().tolist()), tuple(T_target[k, :3, 3].tolist()),
                            task)
    return out
