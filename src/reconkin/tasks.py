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

Each task is a :class:`Task`: its rows, its error, its seed features for the inverse
kinematics, written once over the algebras of :mod:`reconkin.algebra`, so that the same
definition serves floats, NumPy batches, the polynomial rings of the singularity
analysis and the C of the compiled solver. The tasks are found by name in
:data:`REGISTRY`; every function that takes ``task=`` takes the name.

Examples
--------
>>> check_task("tool-axis")
'tool-axis'
>>> task_rows("position")
3
>>> task_of("pose").lengths, task_of("pose").size
(3, 6)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .algebra import ARRAY, FLOAT
from .errors import MachineError
from .frames import rotation_between_of, rotation_log_of
from .options import check_frame, check_option

__all__ = ["Task", "REGISTRY", "TASKS", "register", "task_of", "check_task", "task_rows",
           "select_rows", "task_error", "task_error_batch"]


@dataclass(frozen=True, eq=False)
class Task:
    """A task space: what of the tool pose the task controls.

    The rows of the Jacobian and of the error come first the lengths (scaled by the
    machine's characteristic length in the inverse kinematics), then the angles.
    ``R``: the tool's world rotation, 9 scalars row-major; ``p``: its position, 3
    scalars; ``v``, ``w``: the linear and angular rows of the geometric Jacobian
    (3 each: scalars, or arrays of the columns); ``Rt``, ``pt``: the target's.

    Attributes
    ----------
    name : str
        As given to ``task=``.
    size, lengths : int
        Rows of the task, of which the first ``lengths`` are lengths.
    jacobian : callable
        ``(R, v, w) -> rows``: the task's rows of the world-frame Jacobian (``+``,
        ``-`` and ``*`` only, so any algebra, a polynomial ring too).
    tool_jacobian : callable
        ``(v, w) -> rows``: the same rows from the tool-frame Jacobian
        (``frame="end-effector"``).
    error : callable
        ``(alg, R, p, Rt, pt) -> rows``: the error from the pose to the target in
        the rows of ``jacobian`` (``J_task · dq ≈ error``), in the numeric algebra
        ``alg`` (floats, NumPy arrays, C expressions).
    to_tool : callable
        ``(R, rows) -> rows``: the error rows in the tool frame's rows.
    seed_position : tuple of int
        The position coordinates the seed table compares.
    seed_orientation : callable
        ``R -> features`` and ``seed_weight``: the orientation term of the seed
        distance is ``const − seed_weight · f(R) · f(R*)`` (:mod:`reconkin.ik.seeds`).
    uses_rotation : bool
        Whether ``jacobian`` needs the tool's rotation ``R``.
    needs : int
        What of a target the task uses: its position (1), also its tool axis (2),
        its whole rotation (3); a path of targets that give less is refused.

    Tasks compare and hash by identity: each is one registered object.
    """

    name: str
    size: int
    lengths: int
    jacobian: Callable
    tool_jacobian: Callable
    error: Callable
    to_tool: Callable
    seed_position: tuple = (0, 1, 2)
    seed_orientation: Callable = lambda R: ()
    seed_weight: float = 1.0
    uses_rotation: bool = False
    needs: int = 3

    def __repr__(self) -> str:
        return f"Task({self.name!r})"


#: The tasks by name (:func:`register` adds one).
REGISTRY: dict[str, Task] = {}


def register(task: Task) -> Task:
    """Add ``task`` to :data:`REGISTRY` (MachineError if its name is taken); returns it."""
    if task.name in REGISTRY:
        raise MachineError(f"a task named {task.name!r} exists already")
    REGISTRY[task.name] = task
    return task


def task_of(task: object) -> Task:
    """The :class:`Task` named ``task``, else MachineError naming ``task`` (one line):
    where a task's name becomes its object."""
    return REGISTRY[check_option("task", task, tuple(REGISTRY))]


def check_task(task: object) -> str:
    """``task`` if it names a task of :data:`REGISTRY`, else MachineError naming ``task``."""
    return task_of(task).name


def task_rows(task: str) -> int:
    """Number of rows of the task Jacobian of ``task``."""
    return task_of(task).size


# --- the three built-in tasks --------------------------------------------------------

def _dp(p: Sequence, pt: Sequence) -> tuple:
    return pt[0] - p[0], pt[1] - p[1], pt[2] - p[2]


def _rt(R: Sequence, x: Sequence) -> tuple:
    """``Rᵀ x``."""
    return (R[0] * x[0] + R[3] * x[1] + R[6] * x[2], R[1] * x[0] + R[4] * x[1] + R[7] * x[2],
            R[2] * x[0] + R[5] * x[1] + R[8] * x[2])


def _pose_error(alg, R, p, Rt, pt) -> tuple:
    """``(p* − p, log(R* Rᵀ))``."""
    M = [Rt[3 * i] * R[3 * j] + Rt[3 * i + 1] * R[3 * j + 1] + Rt[3 * i + 2] * R[3 * j + 2]
         for i in range(3) for j in range(3)]
    return _dp(p, pt) + rotation_log_of(alg, M)


def _axis_error(alg, R, p, Rt, pt) -> tuple:
    """``p* − p``, then the shortest rotation ``w`` turning z into z*, as
    ``(w·y_t, −w·x_t)``."""
    w = rotation_between_of(alg, (R[2], R[5], R[8]), (Rt[2], Rt[5], Rt[8]))
    return _dp(p, pt) + (w[0] * R[1] + w[1] * R[4] + w[2] * R[7],
                         -(w[0] * R[0] + w[1] * R[3] + w[2] * R[6]))


def _axis_rows(R, v, w) -> tuple:
    """``v``, then ``(ω · y_t, −ω · x_t)``."""
    return (v[0], v[1], v[2], w[0] * R[1] + w[1] * R[4] + w[2] * R[7],
            -(w[0] * R[0] + w[1] * R[3] + w[2] * R[6]))


POSE = register(Task(
    "pose", 6, 3, jacobian=lambda R, v, w: (*v, *w), tool_jacobian=lambda v, w: (*v, *w),
    error=_pose_error, to_tool=lambda R, e: _rt(R, e[:3]) + _rt(R, e[3:]),
    seed_orientation=lambda R: tuple(R), seed_weight=1.0))

POSITION = register(Task(
    "position", 3, 3, jacobian=lambda R, v, w: tuple(v), tool_jacobian=lambda v, w: tuple(v),
    error=lambda alg, R, p, Rt, pt: _dp(p, pt), to_tool=lambda R, e: _rt(R, e), needs=1))

TOOL_AXIS = register(Task(
    "tool-axis", 5, 3, jacobian=_axis_rows, tool_jacobian=lambda v, w: (*v, w[0], w[1]),
    error=_axis_error, to_tool=lambda R, e: _rt(R, e[:3]) + (-e[4], e[3]),
    seed_orientation=lambda R: (R[2], R[5], R[8]), seed_weight=2.0, uses_rotation=True,
    needs=2))

#: The names of the built-in tasks (``task=`` of :meth:`reconkin.Machine.jacobian`).
TASKS: tuple[str, ...] = tuple(REGISTRY)


# --- the task's rows and errors of arrays --------------------------------------------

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
    t = task_of(task)
    frame = check_frame(frame)
    cols = [J[..., k, :] for k in range(6)]
    if frame == "end-effector":
        rows = t.tool_jacobian(cols[:3], cols[3:])
    else:
        if t.uses_rotation and R_tool is None:
            raise MachineError(f"select_rows: the {t.name} rows in the base frame need "
                               f"R_tool, the world rotation of the tool frame")
        R = None if R_tool is None else [R_tool[..., i, j][..., None] for i in range(3)
                                         for j in range(3)]
        rows = t.jacobian(R, cols[:3], cols[3:])
    if all(r is c for r, c in zip(rows, cols)):          # the first rows of J as they are
        return J if len(rows) == 6 else J[..., :len(rows), :].copy()
    return np.stack(rows, axis=-2)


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
    t = task_of(task)
    frame = check_frame(frame)
    T = np.asarray(T, dtype=float)
    T_target = np.asarray(T_target, dtype=float)
    R = T[:3, :3].ravel().tolist()
    rows = t.error(FLOAT, R, T[:3, 3].tolist(), T_target[:3, :3].ravel().tolist(),
                   T_target[:3, 3].tolist())
    if frame == "end-effector":
        rows = t.to_tool(R, rows)
    return np.array(rows, dtype=float)


def task_error_batch(T: np.ndarray, T_target: np.ndarray, task: str = "pose"
                     ) -> np.ndarray:
    """:func:`task_error` (``frame="base"``) of N poses at once: ``T`` and
    ``T_target`` of shape ``(N, 4, 4)``, result ``(N, rows)``, vectorised.

    Examples
    --------
    >>> import numpy as np
    >>> T = np.stack([np.eye(4)] * 2); Tt = T.copy(); Tt[1, :3, 3] = [1, 2, 3]
    >>> task_error_batch(T, Tt, "position")
    array([[0., 0., 0.],
           [1., 2., 3.]])
    """
    t = task_of(task)
    T = np.asarray(T, dtype=float)
    T_target = np.asarray(T_target, dtype=float)

    def entries(X, col):
        return [X[:, i, j] for i in range(3) for j in col]
    return np.stack(t.error(ARRAY, entries(T, range(3)), entries(T, (3,)),
                            entries(T_target, range(3)), entries(T_target, (3,))), axis=1)
