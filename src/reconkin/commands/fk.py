"""``reconkin fk``: forward kinematics, the pose ``^0T_n`` at q."""

from __future__ import annotations

import argparse

import numpy as np

from .. import io
from ..cli import (add_machine_argument, format_matrix, parse_q, parse_values, print_json,
                   printable, q_units)

NAME = "fk"
HELP = "forward kinematics: the pose ^0T_n at q"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--q", required=True, metavar="Q1,...,Qn",
                        help="joint values: rad (R joints) and length unit (T joints)")
    parser.add_argument("--degrees", action="store_true", help="read R joint values in degrees")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _values(v, digits: int = 10) -> str:
    """Comma-separated values to ``digits`` significant digits (no overflow)."""
    return ", ".join(f"{x + 0.0:.{digits}g}" for x in v)


def run(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    given = parse_values(args.q, m)
    q = parse_q(args.q, m, args.degrees)
    with np.errstate(over="ignore", invalid="ignore"):   # an overflow shows as inf/null
        T = m.fkine(q)
    units = q_units(m, args.degrees)
    if args.json:      # q as given, in q_units; inf/nan (overflow) as null
        print_json({"machine": m.name, "q": given.tolist(), "q_units": units,
                    "pose": T.tolist(), "position": T[:3, 3].tolist(),
                    "length_unit": m.length_unit})
    else:
        unit = " (R joints in degrees)" if args.degrees and "R" in m.types else ""
        print(f"{printable(m.name)}: ^0T_{m.n} at q = [{_values(given)}]{unit}")
        print(format_matrix(T, ["", "", "", ""], ["x", "y", "z", "p"]))
        print(f"position: [{_values(T[:3, 3])}] {printable(m.length_unit)}")
    return 0
