"""``reconkin verify``: a G-code program checked against its CL data.

Exit status 0 when every block is within the tolerances and the limits, 1 when not,
2 for bad input.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ... import io
from ..support import add_machine_argument, print_json
from ...errors import MachineError
from ...support.display import one_line
from ...support.files import set_inputs

NAME = "verify"
HELP = "check a five-axis program against its CL data (tip distance, tool axis, limits)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("program", metavar="PROGRAM.ngc", help="the G-code program")
    parser.add_argument("--cl", required=True, metavar="FILE",
                        help="the CL data the program was made from")
    parser.add_argument("--tolerance", type=float, default=0.01, metavar="MM",
                        help="largest distance of the tip from the CL polyline "
                             "(default 0.01)")
    parser.add_argument("--angle-tolerance", type=float, default=0.5, metavar="DEG",
                        help="largest angle of the tool axis from the CL axis (default "
                             "0.5, the post's default pole cone)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    from ...machining.cl import read_cl
    from ...machining.gcode import read_program
    from ...machining.post import axis_words
    from ...machining.verify import verify
    set_inputs(args.machine, args.program, args.cl)
    for value, what in ((args.tolerance, "--tolerance"),
                        (args.angle_tolerance, "--angle-tolerance")):
        if not (math.isfinite(value) and value > 0):
            raise MachineError(f"{what} must be a positive number, got {value:g}")
    m = io.load(args.machine)
    names = axis_words(m)
    try:
        text = open(args.program, encoding="utf-8").read()
    except (OSError, UnicodeDecodeError) as exc:
        raise MachineError(f"{one_line(args.program)}: cannot read the program: "
                           f"{one_line(str(exc), 120)}") from None
    program = read_program(text, names, [r.rot for r in m.dh], source=args.program)
    cl = read_cl(args.cl)
    from ...machining.feeds import axis_limits
    v = verify(m, program, cl.points, cl.axes, tolerance=args.tolerance,
               angle_tolerance=math.radians(args.angle_tolerance), names=names,
               max_velocity=axis_limits(args.machine, m)[0])
    s = v.summary
    over = np.flatnonzero((v.distance > args.tolerance)
                          | (v.angle > math.radians(args.angle_tolerance)))
    if args.json:
        print_json({"machine": m.name, "axes": list(names), "summary": s, "block_base": 1,
                    "over": [int(k) + 1 for k in over],
                    "outside": [{"block": k + 1, "axes": o} for k, o in enumerate(v.outside)
                                if o],
                    "distance": v.distance.tolist(), "angle": v.angle.tolist(),
                    "max_speed": {n: float(np.nanmax(v.speed[:, j], initial=0.0))
                                  for j, n in enumerate(names)},
                    "speed_units": ["rad/min" if r.rot else "mm/min" for r in m.dh]})
    else:
        print(f"{one_line(m.name)}: {s['blocks']} blocks against {s['cl_points']} CL points: "
              f"{'ok' if s['ok'] else 'NOT ok'}")
        print(f"largest tip distance {s['max_distance_mm']:.3g} mm (at block ends "
              f"{s['max_end_distance_mm']:.3g} mm), tool axis "
              f"{math.degrees(s['max_angle_rad']):.3g} deg")
        print(f"blocks over the tolerances {s['blocks_over_tolerance']}, outside the "
              f"limits {s['blocks_outside_limits']}, over an axis's speed "
              f"{s['blocks_over_speed']} (block 1 = first)")
        for k in over[:10].tolist():
            print(f"  block {k + 1} (line {program.line[k]}): tip {v.distance[k]:.3g} mm, "
                  f"axis {math.degrees(v.angle[k]):.3g} deg")
        for k, o in [(k, o) for k, o in enumerate(v.outside) if o][:10]:
            print(f"  block {k + 1} (line {program.line[k]}): beyond the limits: "
                  f"{', '.join(o)}")
    return 0 if s["ok"] else 1
