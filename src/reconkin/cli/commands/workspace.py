"""``reconkin workspace``: the tool points reachable within the joint limits, in 3D
and in three sections, coloured by a measure of the scaled Jacobian
(:func:`reconkin.pictures.drawing.save_workspace`)."""

from __future__ import annotations

import argparse
import math

from ... import io
from ..support import add_machine_argument
from ...support.display import one_line
from ...pictures.drawing import (MAX_SAMPLES, WORKSPACE_MEASURES, check_output,
                                 save_workspace)
from ...errors import MachineError
from ...tasks import TASKS
from ...support.files import set_inputs

NAME = "workspace"
HELP = ("picture of the workspace: random tool points within the joint limits, in 3D and "
        "sections xy, xz, yz, coloured by a measure")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--samples", type=int, default=5000, metavar="N",
                        help=f"random poses (default 5000, at most {MAX_SAMPLES})")
    parser.add_argument("--measure", choices=tuple(WORKSPACE_MEASURES),
                        default="manipulability",
                        help="colour: a measure of the scaled Jacobian (default "
                             "manipulability)")
    parser.add_argument("--task", default=None, choices=TASKS,
                        help="the measure of the task Jacobian of the tool point, e.g. "
                             "tool-axis (five rows: the turn about the tool axis left "
                             "free; default: the pose Jacobian)")
    parser.add_argument("--length", type=float, default=None, metavar="L",
                        help="characteristic length of the scaling (default: the sum of "
                             "the arm's link lengths)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random poses")
    parser.add_argument("--dpi", type=int, default=90, help="dots per inch (default 90)")
    parser.add_argument("-o", "--output", required=True, metavar="F.png",
                        help="picture to write (any format matplotlib writes)")


def run(args: argparse.Namespace) -> int:
    set_inputs(args.machine, getattr(args, "structure_geometry", None))
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise MachineError(f"--samples must be from 1 to {MAX_SAMPLES}, got {args.samples}")
    if args.length is not None and not (math.isfinite(args.length) and args.length > 0):
        raise MachineError(f"--length must be a positive length, got {args.length}")
    if not 10 <= args.dpi <= 1000:
        raise MachineError(f"--dpi must be from 10 to 1000, got {args.dpi}")
    check_output(args.output)                       # before any work: fail fast
    m = io.load(args.machine)
    count = save_workspace(m, args.output, args.samples, seed=args.seed,
                           measure=args.measure, length=args.length, task=args.task,
                           dpi=args.dpi)
    of = "" if args.task is None else f" of the {args.task} task"
    print(f"{one_line(m.name)}: workspace, {count} tool points coloured by {args.measure}"
          f"{of} -> {one_line(args.output)}")
    return 0
