"""``reconkin plot``: a picture of the machine in 3D at q, or a GIF of it following a
path (:mod:`reconkin.pictures.drawing`)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ... import io
from ..support import add_machine_argument, parse_q
from ...support.display import one_line
from ...pictures.drawing import (ANIMATION_SUFFIX, MAX_FRAMES, check_output,
                                 save_animation, save_picture)
from ...errors import MachineError
from ...support.files import set_inputs
from ...support.progress import progress_bar

NAME = "plot"
HELP = ("picture of the machine in 3D at q (PNG, SVG, ...), or a GIF of it following a "
        "path (--path)")

#: Paths at least this long, and animations of at least this many frames, show
#: progress (on a terminal).
PROGRESS_FROM = 30


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--q", metavar="Q1,...,Qn", default=None,
                        help="joint values: rad (R joints), length unit (T joints); with "
                             "--path, the start of the first pose's solution")
    parser.add_argument("--degrees", action="store_true", help="read --q R values in degrees")
    parser.add_argument("--path", metavar="FILE.csv", default=None,
                        help="tool path to draw (as for 'reconkin path --poses': header "
                             "x,y,z,roll,pitch,yaw, x,y,z or x,y,z,i,j,k); with -o F.gif "
                             "the machine follows it")
    parser.add_argument("--path-degrees", action="store_true",
                        help="roll, pitch, yaw of the --path CSV in degrees")
    parser.add_argument("--frames", type=int, default=MAX_FRAMES, metavar="N",
                        help=f"most frames of a GIF (default {MAX_FRAMES}; a longer path "
                             f"is shown at evenly spaced poses)")
    parser.add_argument("--fps", type=int, default=10, help="frames per second of a GIF")
    parser.add_argument("--view", default="chain", choices=("chain", "machine"),
                        help="chain: the DH chain (default); machine: a machine tool "
                             "(a shipped one or a machine-tool file) as it stands, with "
                             "its table, the part zero, the spindle and the tool, at --q")
    parser.add_argument("--dpi", type=int, default=None,
                        help="dots per inch (default 100 for a picture, 80 for a GIF)")
    parser.add_argument("-o", "--output", required=True, metavar="F.png",
                        help="picture to write: any format matplotlib writes (.png, .svg, "
                             ".pdf, ...), or .gif for an animation along --path")


def _solve(m, poses, task: str, q0):
    """The joint values along the path, warm-started pose to pose
    (:func:`reconkin.path.follow`), with progress for a long path."""
    from ...path import follow
    with progress_bar(len(poses), "plot: path", unit="poses",
                      enabled=None if len(poses) >= PROGRESS_FROM else False) as bar:
        r = follow(m, poses, task=task, q0=q0, progress=bar.advance)
    missed = int((~r.reached).sum())
    if missed:
        print(f"reconkin: warning: {missed} of {len(poses)} poses of the path not reached "
              f"(drawn at the best joint values found)", file=sys.stderr)
    return r.q


def _machine_view(args: argparse.Namespace, q, dpi: dict) -> int:
    """The machine tool MACHINE at ``q`` with its table and spindle."""
    from ...machining.machine_tool import load_machine_tool
    from ...machining.picture import save_machine_tool_picture
    try:
        mt = load_machine_tool(args.machine)
    except MachineError as exc:
        raise MachineError(f"--view machine: {args.machine} is not a machine tool "
                           f"({exc})") from None
    save_machine_tool_picture(mt, q, args.output, **dpi)
    print(one_line(f"{mt.name}: the machine at q = [{args.q}] -> {args.output}"))
    return 0


def run(args: argparse.Namespace) -> int:
    set_inputs(args.machine, args.path, getattr(args, "structure_geometry", None))
    animate = args.output.lower().endswith(ANIMATION_SUFFIX)
    if animate and args.path is None:
        raise MachineError(f"-o {args.output}: an animation follows a path: give --path "
                           f"FILE.csv (or write a still picture: .png, .svg)")
    if args.path_degrees and args.path is None:
        raise MachineError("--path-degrees goes with --path")
    if args.frames < 1 or args.fps < 1:
        raise MachineError(f"--frames and --fps must be at least 1, got {args.frames}, "
                           f"{args.fps}")
    if args.dpi is not None and not 10 <= args.dpi <= 1000:
        raise MachineError(f"--dpi must be from 10 to 1000, got {args.dpi}")
    dpi = {} if args.dpi is None else {"dpi": args.dpi}
    if args.view == "machine" and (args.path is not None or args.q is None):
        raise MachineError("--view machine draws the machine tool at one pose: give --q "
                           "Q1,...,Qn, without --path")
    check_output(args.output, animation=animate)           # before any work: fail fast
    m = io.load(args.machine)
    q = None if args.q is None else parse_q(args.q, m, args.degrees)
    if args.view == "machine":
        return _machine_view(args, q, dpi)
    if args.path is None:
        if q is None:
            raise MachineError("plot: give --q Q1,...,Qn (or --path FILE.csv)")
        save_picture(m, q, args.output, **dpi)
        print(one_line(f"{m.name}: picture at q = [{args.q}] -> {args.output}"))
        return 0
    from ...path import read_poses
    task, poses = read_poses(args.path, degrees=args.path_degrees)
    points = poses[:, :3, 3]
    if animate:
        Q = _solve(m, poses, task, q)
        with progress_bar(min(len(Q), args.frames), "plot: frames", unit="frames",
                          enabled=None if min(len(Q), args.frames) >= PROGRESS_FROM
                          else False) as bar:
            count = save_animation(m, Q, args.output, tool_path=points, fps=args.fps,
                                   max_frames=args.frames, progress=bar.advance, **dpi)
        print(one_line(f"{m.name}: {count} frames along {len(poses)} poses of {args.path} "
                       f"-> {args.output}"))
        return 0
    if q is None:
        q = _solve(m, poses[:1], task, None)[0]
    save_picture(m, q, args.output, tool_path=points, **dpi)
    shown = ", ".join(f"{v:.6g}" for v in np.asarray(q))
    print(one_line(f"{m.name}: picture at q = [{shown}] with the path of {args.path} -> "
                   f"{args.output}"))
    return 0
