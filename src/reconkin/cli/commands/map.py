"""``reconkin map``: a heat map of a singularity measure over two joints, with the
symbolic singular curves drawn over it."""

from __future__ import annotations

import argparse
import sys

from ... import io
from ..support import add_machine_argument, parse_q
from ...support.display import one_line
from ...errors import MachineError
from ...support.files import set_inputs
from ...singularity.measures import MEASURES
from ...tasks import TASKS

NAME = "map"
HELP = "heat map of a singularity measure over two joints, singular curves drawn over it"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--joints", required=True, metavar="I,J",
                        help="the two joints (1-based) of the x and y axes")
    parser.add_argument("--grid", type=int, default=200, metavar="N",
                        help="points per axis (default 200)")
    parser.add_argument("--fix", metavar="Q1,...,Qn", default=None,
                        help="values of the other joints (rad for R, or degrees with "
                             "--degrees; length unit for T); default zeros, moved "
                             "off the singular conditions of the fixed joints")
    parser.add_argument("--degrees", action="store_true", help="read --fix R values in degrees")
    parser.add_argument("--measure", choices=tuple(MEASURES), default="manipulability")
    parser.add_argument("--task", choices=TASKS, default=None,
                        help="measure this task's Jacobian of the tool point (pose, "
                             "position, tool-axis) and draw its singular curves; default "
                             "the 6-row Jacobian of the last DH frame, pose curves")
    parser.add_argument("--length", type=float, default=None, metavar="L",
                        help="characteristic length: scales T columns for the condition "
                             "number and the default range of a T axis (+-L); default the "
                             "sum of the arm's lengths, else of the T joints' offsets, else "
                             "one metre in the machine's length unit")
    parser.add_argument("--xrange", metavar="LO,HI", default=None,
                        help="x axis range (deg for R, length unit for T)")
    parser.add_argument("--yrange", metavar="LO,HI", default=None, help="y axis range")
    parser.add_argument("--no-curves", action="store_true",
                        help="do not compute and draw the symbolic singular curves")
    parser.add_argument("-o", "--output", required=True, metavar="MAP.png",
                        help="image file to write (any format matplotlib writes: .png, .pdf, "
                             ".svg, ...)")
    parser.add_argument("--csv", metavar="FILE", default=None, help="also write the numbers")


def _pair(text: str, what: str, kind=float):
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise MachineError(f"{what}: expected two values A,B, got {text!r}")
    try:
        values = [kind(p) for p in parts]
    except ValueError:
        raise MachineError(f"{what}: expected two {'integers' if kind is int else 'numbers'}"
                           f", got {text!r}") from None
    return values


def _ranges(args: argparse.Namespace, m, joints) -> "list | None":
    """``--xrange`` and ``--yrange`` (:func:`reconkin.singularity.maps.check_range`),
    an R axis without one over (-180, 180); None when neither is given."""
    from ...singularity.maps import check_range
    if not (args.xrange or args.yrange):
        return None
    out = []
    for text, option, j in ((args.xrange, "--xrange", joints[0]),
                            (args.yrange, "--yrange", joints[1])):
        rotational = not 1 <= j <= m.n or m.joints[j - 1].is_rotational
        if text:
            out.append(check_range(_pair(text, option), option, rotational, args.grid))
        elif rotational:
            out.append((-180.0, 180.0))
        else:
            raise MachineError("--xrange/--yrange: give both for a translational axis")
    return out


def run(args: argparse.Namespace) -> int:
    from ...singularity.maps import (MAX_BYTES, check_grid, default_fixed,
                                     singularity_map)
    from ...singularity.measures import check_length
    from ...singularity.plots import check_outputs, save_map      # SymPy: when this runs
    set_inputs(args.machine, getattr(args, "structure_geometry", None))
    check_outputs(args.output, args.csv)            # before any work: fail fast
    m = io.load(args.machine)
    check_grid(args.grid, MAX_BYTES, csv=args.csv is not None)
    check_length(m, args.length)                    # before the symbolic work
    joints = _pair(args.joints, "--joints", int)
    fixed = (parse_q(args.fix, m, args.degrees, option="--fix") if args.fix is not None
             else None)
    ranges = _ranges(args, m, joints)
    report = None
    if not args.no_curves or fixed is None:
        from ...singularity.conditions import singular_conditions
        report = singular_conditions(m, task=args.task or "pose")
    if fixed is None:
        fixed = default_fixed(m, joints, report)
    smap = singularity_map(m, joints, grid=args.grid, fixed=fixed, measure_name=args.measure,
                           ranges=ranges, length=args.length, max_bytes=MAX_BYTES,
                           task=args.task)
    if args.no_curves:
        report = None
    elif not report.complete:
        print(one_line(f"reconkin: note: no singular curves: {'; '.join(report.notes)}"),
              file=sys.stderr)
        report = None
    save_map(smap, args.output, args.csv, report)   # both written, or neither
    print(one_line(f"{m.name}: {args.measure}" + (f" ({args.task} task)" if args.task else "")
                   + f" over q{joints[0]}, q{joints[1]} ({args.grid}x{args.grid}) -> "
                   f"{args.output}" + (f", {args.csv}" if args.csv else "")))
    return 0
