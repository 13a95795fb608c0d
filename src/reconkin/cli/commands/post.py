"""``reconkin post``: cutter-location data in, a five-axis program out.

Exit status 0 when every CL point is reached and every block is within the
tolerances, 1 when not (the program is still written, with the events saying
where), 2 for bad input (nothing written).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ... import io
from ..support import add_machine_argument, parse_q, print_json
from ...errors import MachineError
from ...support.display import one_line
from ...support.files import check_writable, set_inputs, write_all
from ...support.progress import progress_bar

NAME = "post"
HELP = "five-axis post-processor: CL data (CSV or APT) to G-code, verified as it is made"

#: Programs at least this long show a progress bar (on a terminal).
PROGRESS_FROM = 2000
#: Events listed in the text output (``--json`` has them all).
SHOWN = 20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--cl", required=True, metavar="FILE",
                        help="CL data: CSV x,y,z,i,j,k[,feed] or APT (GOTO/, FEDRAT/, RAPID)")
    parser.add_argument("-o", "--output", required=True, metavar="PROGRAM.ngc",
                        help="the G-code program")
    parser.add_argument("--cone", type=float, default=0.5, metavar="DEG",
                        help="half-angle about the pole within which the free rotary "
                             "axis is held (default 0.5)")
    parser.add_argument("--tolerance", type=float, default=0.01, metavar="MM",
                        help="largest distance of the tip from the programmed line "
                             "between blocks (default 0.01)")
    parser.add_argument("--angle-tolerance", type=float, default=0.05, metavar="DEG",
                        help="largest angle of the tool axis from its programmed turn "
                             "(default 0.05)")
    parser.add_argument("--feed", type=float, default=1000.0, metavar="MM/MIN",
                        help="feed where the CL data gives none (default 1000)")
    parser.add_argument("--retract", type=float, default=None, metavar="MM",
                        help="do a forced rewind as a retract along the tool axis by this "
                             "clearance, the turn and the plunge (default: in one block, "
                             "reported)")
    parser.add_argument("--q0", default=None, metavar="Q1,...,Qn",
                        help="start at the solution of the first point nearest these "
                             "axis values (rad or --degrees for rotary axes)")
    parser.add_argument("--branch", "--prefer", dest="branch", default=None,
                        metavar="LABEL", help="start in this branch, e.g. A+ or A- (the "
                                              "sign of the tilt axis)")
    parser.add_argument("--degrees", action="store_true", help="--q0's rotary values in "
                                                                "degrees")
    parser.add_argument("--dialect", default="generic", choices=("generic", "linuxcnc"))
    parser.add_argument("--csv", default=None, metavar="FILE", help="the blocks as CSV")
    parser.add_argument("--plot", default=None, metavar="F.png",
                        help="plot of the axes, the tip feed and the events against the "
                             "block number (any format matplotlib writes)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    from ...machining.cl import read_cl
    from ...machining.feeds import axis_limits
    from ...machining.post import post
    set_inputs(args.machine, args.cl)
    check_writable(args.output, option="-o")
    if args.csv is not None:
        check_writable(args.csv, option="--csv")
    if args.plot is not None:                             # before any work: fail fast
        from ...singularity.plots import check_outputs
        check_outputs(args.plot, args.output, options=("--plot", "-o"))
    for value, what in ((args.cone, "--cone"), (args.tolerance, "--tolerance"),
                        (args.angle_tolerance, "--angle-tolerance"), (args.feed, "--feed"),
                        (args.retract, "--retract")):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise MachineError(f"{what} must be a positive number, got {value:g}")
    m = io.load(args.machine)
    cl = read_cl(args.cl)
    q0 = parse_q(args.q0, m, args.degrees, option="--q0") if args.q0 is not None else None
    if q0 is not None and args.branch is not None:
        raise MachineError("--q0 and --branch: give one start, not both")
    limits = axis_limits(args.machine, m)
    with progress_bar(len(cl.points), "post", unit="points",
                      enabled=None if len(cl.points) >= PROGRESS_FROM else False) as bar:
        r = post(m, cl.points, cl.axes, cl.feed, cl.rapid, cone=math.radians(args.cone),
                 tolerance=args.tolerance, angle_tolerance=math.radians(args.angle_tolerance),
                 default_feed=args.feed, q0=q0, branch=args.branch, retract=args.retract,
                 max_velocity=limits[0], max_acceleration=limits[1], progress=bar.advance)
    text = r.program(args.dialect, title=f"reconkin post: {one_line(m.name, 80)}, "
                                         f"{Path(args.cl).name}", tolerance=args.tolerance)
    items = [(args.output, lambda name: Path(name).write_text(text, encoding="utf-8"))]
    if args.csv:
        table = r.csv()
        items.append((args.csv, lambda name: Path(name).write_text(table, encoding="utf-8")))
    if args.plot:
        from ...pictures.program_plot import write_program_figure
        items.append((args.plot, lambda name: write_program_figure(m, r, name)))
    write_all(items, option=["-o"] + [o for o, p in (("--csv", args.csv),
                                                     ("--plot", args.plot)) if p])
    s = r.summary
    bad = any(e.kind in ("not-reached", "over-tolerance") for e in r.events)
    if args.json:
        print_json({"machine": m.name, "axes": list(r.names), "summary": s,
                    "block_base": 1, "events": [e.as_dict(base=1) for e in r.events]})
    else:
        print(f"{one_line(m.name)}: {s['points_in']} CL points, {s['blocks_out']} blocks "
              f"({s['inserted']} inserted), {s['time_min']:.4g} min")
        print(f"largest deviation between blocks: {s['max_deviation_mm']:.3g} mm, tool axis "
              f"{math.degrees(s['max_axis_deviation_rad']):.3g} deg")
        print(f"pole stretches {s['pole_stretches']}, rewinds {s['rewinds']}, feed-limited "
              f"blocks {s['feed_limited_blocks']}; {len(r.events)} event(s) (block 1 = first)"
              + (":" if r.events else ""))
        for e in r.events[:SHOWN]:
            where = f"block {e.first + 1}" + (f"-{e.last + 1}" if e.last != e.first else "")
            print(f"  {where}: {e.kind}: {one_line(e.detail)}")
        if len(r.events) > SHOWN:
            print(f"  ... and {len(r.events) - SHOWN} more (--json lists them all)")
    return 1 if bad else 0
