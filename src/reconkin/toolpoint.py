"""The tool point: a machine's base and tool placements applied to its kernels' results.

The kernels (:mod:`reconkin.kernels`) give ``^0T_n`` and the Jacobian of frame n's
origin in frame 0. The pose of the tool in the world is ``base · ^0T_n · tool``, and
its geometric Jacobian ``J_world = diag(R_b, R_b) · [[I, −[r]×], [0, I]] · J_0`` with
``r = ⁰Rₙ · p_tool`` (:mod:`reconkin.frames`); a task (:mod:`reconkin.tasks`) then
takes its rows. The placements as arrays are the machine's compiled state
(:attr:`reconkin.compiled_state.Compiled.frames`).

Examples
--------
>>> import numpy as np, reconkin
>>> m = reconkin.load("five-axis-head-head")
>>> T0n = reconkin.transforms.fkine_all(m, np.zeros(5))[-1]
>>> bool(np.allclose(place(m, T0n), m.fkine(np.zeros(5))))
True
"""

from __future__ import annotations

import numpy as np

from . import frames, kernels, tasks, transforms
from .compiled_state import compiled
from .errors import MachineError
from .model import MachineModel
from .options import check_frame

__all__ = ["place", "tool_point", "task_jacobian", "tool_pose_jacobian"]


def place(machine: MachineModel, T: np.ndarray) -> np.ndarray:
    """``base · T · tool`` for ``T`` of shape ``(..., 4, 4)`` (``^0T_n``)."""
    base, tool = compiled(machine).frames
    if base is not None:
        T = base @ T
    if tool is not None:
        T = T @ tool
    return T


def tool_point(machine: MachineModel, J0: np.ndarray, T0n: np.ndarray, frame: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """The 6-row geometric Jacobian of the tool point from ``J0`` (of frame n's
    origin, frame 0 coordinates) and ``T0n`` (``^0T_n``), stacks allowed; returns
    ``(J, R_wt)``: J in the world frame (``frame="base"``) or the tool frame
    (``"end-effector"``), and the world rotation of the tool frame.

    ``J_world = diag(R_b, R_b) · [[I, −[r]×], [0, I]] · J0`` with ``r = ⁰Rₙ · p_tool``;
    ``J_tool = diag(R_wtᵀ, R_wtᵀ) · J_world``.
    """
    base, tool = compiled(machine).frames
    R = T0n[..., :3, :3]
    if tool is not None:
        J0 = frames.move_jacobian(J0, R @ tool[:3, 3])
        R = R @ tool[:3, :3]                           # ⁰R_tool
    R_wt = R if base is None else base[:3, :3] @ R
    if frame == "base":
        J = J0 if base is None else frames.rotate_jacobian(J0, base[:3, :3])
    else:
        J = frames.rotate_jacobian(J0, R, transpose=True)
    return J, R_wt


def task_jacobian(machine: MachineModel, q, method: str, frame: str, backend: str,
                  task: str, batch: bool) -> np.ndarray:
    """The task Jacobian of one pose (``batch=False``) or of a batch: the kernel's
    Jacobian of frame n's origin, then the placements (:func:`tool_point`), then the
    rows (:func:`reconkin.tasks.select_rows`)."""
    task = tasks.check_task(task)
    rotation = tasks.task_of(task).uses_rotation
    if check_frame(frame, machine.n) not in ("base", "end-effector"):
        raise MachineError(f"frame={frame}: the Jacobian in a DH frame k is that of "
                           f"frame {machine.n}'s origin, rows (v, ω): it takes no task "
                           f"and no [base] or [tool] frame (use 'base' or "
                           f"'end-effector')")
    if not machine.has_frames and (not rotation or frame == "end-effector"):
        if batch:
            J = kernels.jacobian_batch(machine, q, method=method, frame=frame,
                                       backend=backend)
        else:
            J = kernels.jacobian(machine, q, method=method, frame=frame, backend=backend)
        return tasks.select_rows(J, task, frame)
    if batch:
        J0 = kernels.jacobian_batch(machine, q, method=method, frame="base",
                                    backend=backend)
        T0n = kernels.fkine_batch(machine, q, backend=backend)
    else:
        J0 = kernels.jacobian(machine, q, method=method, frame="base", backend=backend)
        T0n = transforms.fkine_all(machine, machine.check_q(q))[-1]
    J, R_wt = tool_point(machine, J0, T0n, frame)
    return tasks.select_rows(J, task, frame, R_wt)


def tool_pose_jacobian(machine: MachineModel, Q: np.ndarray, task: str, backend: str
                       ) -> tuple[np.ndarray, np.ndarray]:
    """``(T, J)`` at N poses for inverse kinematics: the tool poses in the world
    (``base · ^0T_n · tool``, ``(N, 4, 4)``) and the task Jacobians of the tool point
    (world frame, ``(N, rows, n)``), from one fkine and one Jacobian batch kernel
    call (``^0T_n`` serves both)."""
    T0n = kernels.fkine_batch(machine, Q, backend=backend)
    J0 = kernels.jacobian_batch(machine, Q, backend=backend)
    T = place(machine, T0n) if machine.has_frames else T0n
    if task == "pose" and not machine.has_frames:
        return T, J0
    J, R_wt = tool_point(machine, J0, T0n, "base")
    return T, tasks.select_rows(J, task, "base", R_wt)
