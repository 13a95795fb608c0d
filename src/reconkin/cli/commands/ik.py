"""``reconkin ik``: inverse kinematics, joint values that reach a pose.

Exit status 0 when the target is reached (within the tolerances and the joint
limits), 1 when it is not (the best joint values found are printed), 2 for bad
input. With ``--all``, every solution (:func:`reconkin.ik.ikine_all`, its
configuration label first); exit status 1 when there is none. ``--branch LABEL``:
the solution of that label.
"""

from __future__ import annotations

import argparse

import numpy as np

from ... import io
from ..support import (add_machine_argument, joint_values, parse_numbers, parse_q,
                       print_json, q_units)
from ...support.display import one_line
from ...errors import MachineError
from ...frames import pose_from_xyzrpy
from ...ik import TASKS, ikine, ikine_all

NAME = "ik"
HELP = "inverse kinematics: joint values that reach a pose (exit 1 when not reached)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--pose", required=True, metavar="X,Y,Z,ROLL,PITCH,YAW",
                        help="target: position (length unit) and roll, pitch, yaw "
                             "(rad, or degrees with --degrees; Rz(yaw)Ry(pitch)Rx(roll)); "
                             "X,Y,Z alone for --task position")
    parser.add_argument("--task", default="pose", choices=TASKS,
                        help="pose (default), position, or tool-axis (position and the "
                             "tool's z axis; the rotation about it is free)")
    parser.add_argument("--q0", default=None, metavar="Q1,...,Qn",
                        help="start values (rad or degrees for R, length unit for T)")
    parser.add_argument("--degrees", action="store_true",
                        help="angles of --pose and R values of --q0 and of the output in "
                             "degrees")
    parser.add_argument("--branch", default=None, metavar="LABEL",
                        help="the solution of this configuration label (e.g. RUN, A+; "
                             "--all lists them); exit 1 when the pose has none")
    parser.add_argument("--all", action="store_true",
                        help="every solution, each with its configuration label (exact "
                             "where there is a closed form; numeric: it may miss one)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def parse_pose(text: str, task: str, degrees: bool) -> np.ndarray:
    """The 4×4 target of ``--pose X,Y,Z[,ROLL,PITCH,YAW]``."""
    values = parse_numbers(text, "--pose")
    if len(values) == 3 and task == "position":
        values += [0.0, 0.0, 0.0]
    if len(values) != 6:
        alternative = " (or X,Y,Z with --task position)" if task != "position" else ""
        raise MachineError(f"--pose: expected 6 values X,Y,Z,ROLL,PITCH,YAW{alternative}, "
                           f"got {len(values)}")
    angles = np.radians(values[3:]) if degrees else np.array(values[3:])
    return pose_from_xyzrpy(*values[:3], *angles)


def run(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    T = parse_pose(args.pose, args.task, args.degrees)
    if args.all:
        if args.q0 is not None or args.branch is not None:
            raise MachineError("--all lists every solution: it takes no --q0 or --branch")
        return _run_all(m, T, args)
    if args.branch is not None:
        if args.q0 is not None:
            raise MachineError("--q0 and --branch: give one start, not both")
        sols = ikine_all(m, T, task=args.task)
        if args.branch not in sols.branch:
            known = ", ".join(sols.branch) or "none"
            print(f"{one_line(m.name)}: NOT reached: no solution of branch "
                  f"{one_line(args.branch, 40)!r} ({args.task}; the pose has: {known})")
            return 1
        q0 = sols.q[sols.branch.index(args.branch)]
    else:
        q0 = parse_q(args.q0, m, args.degrees, option="--q0") if args.q0 is not None else None
    sol = ikine(m, T, q0=q0, task=args.task)
    rot = np.array([j.is_rotational for j in m.joints])
    shown = np.where(rot & args.degrees, np.degrees(sol.q), sol.q)
    units = q_units(m, args.degrees)
    if args.json:
        print_json({"machine": m.name, "task": args.task, "joints": list(m.joint_names),
                    "q": shown.tolist(),
                    "q_units": units, "success": sol.success,
                    "residual": {"position": sol.residual.position,
                                 "angle": sol.residual.angle},
                    "iterations": sol.iterations, "reason": sol.reason,
                    "length_unit": m.length_unit})
    else:
        how = ("closed form" if sol.reason == "closed form"
               else f"{sol.iterations} iterations")
        print(f"{one_line(m.name)}: {'reached' if sol.success else 'NOT reached'} "
              f"({args.task}, {how})" + (f", branch {args.branch}" if args.branch else ""))
        print(joint_values(m, shown) + (" (R joints in degrees)" if args.degrees else ""))
        print(f"residual: position {sol.residual.position:.3g} "
              f"{one_line(m.length_unit)}, angle {sol.residual.angle:.3g} rad")
        if not sol.success:
            print(one_line(sol.reason))
    return 0 if sol.success else 1


def _run_all(m, T: np.ndarray, args: argparse.Namespace) -> int:
    """``--all``: every solution of the target, a line (or a JSON object) each."""
    sols = ikine_all(m, T, task=args.task)
    rot = np.array([j.is_rotational for j in m.joints])
    shown = np.where(rot & args.degrees, np.degrees(sols.q), sols.q) if len(sols) else sols.q
    if args.json:
        print_json({"machine": m.name, "task": args.task, "method": sols.method,
                    "singular": sols.singular, "joints": list(m.joint_names),
                    "q_units": q_units(m, args.degrees),
                    "length_unit": m.length_unit,
                    "solutions": [{"branch": b, "q": q.tolist()}
                                  for b, q in zip(sols.branch, shown)]})
    else:
        print(f"{one_line(m.name)}: {len(sols)} solution{'s' * (len(sols) != 1)} "
              f"({args.task}, {sols.method})" + (" (R joints in degrees)" if args.degrees
                                                 else ""))
        if sols.singular:
            print(one_line(sols.singular))
        for b, q in zip(sols.branch, shown):
            print(f"{b}: {joint_values(m, q, vector='[{}]')}")
    return 0 if len(sols) else 1
