"""``reconkin compare``: the complexity of the two Jacobian methods (the paper's Table 3)."""

from __future__ import annotations

import argparse

from ..support import print_json
from ...support.display import one_line
from ...support.files import set_inputs
from ...options import ENGINES

NAME = "compare"
HELP = "measure the vector and Newton-Euler methods: time, memory, size (Table 3)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("machine", metavar="TARGET",
                        help="'gkm' (the unified CNC-R GKM) or a machine (built-in, .toml, "
                             "or a structure code with --geometry)")
    parser.add_argument("--engine", action="append", choices=ENGINES,
                        help="symbolic engine; repeat to compare engines (default sympy)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions (default 3)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--report", metavar="FILE.md|FILE.html",
                        help="write a report with a bar chart")


def run(args: argparse.Namespace) -> int:
    from ...symbolic import complexity, complexity_report
    set_inputs(args.machine, getattr(args, "structure_geometry", None))
    if args.report is not None:                     # before the (long) measurement
        complexity_report.check_report(args.report)
    engines = tuple(dict.fromkeys(args.engine or ["sympy"]))
    result = complexity.measure(args.machine, engines, repeat=args.repeat)
    if args.report:
        written = complexity_report.write_report(result, args.report)
        result["report"] = [str(p) for p in written]
    if args.json:
        print_json(result)
    else:
        print(complexity_report.table3_markdown(result))
        if args.report:
            print(f"\nreport: {', '.join(one_line(r) for r in result['report'])}")
    return 0
