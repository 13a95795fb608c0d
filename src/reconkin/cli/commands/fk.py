"""``reconkin fk``: forward kinematics, the tool pose ``base · ^0T_n · tool`` at q
(``^0T_n`` for a machine file without ``[base]`` and ``[tool]``)."""

from __future__ import annotations

import argparse

import numpy as np

from ... import io
from ..support import (add_machine_argument, format_matrix, joint_values, parse_q,
                       parse_values, print_json, q_units)
from ...support.display import one_line

NAME = "fk"
HELP = "forward kinematics: the pose ^0T_n at q (base · ^0T_n · tool with [base], [tool])"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--q", required=True, metavar="Q1,...,Qn",
                        help="joint values: rad (R joints) and length unit (T joints)")
    parser.add_argument("--degrees", action="store_true", help="read R joint values in degrees")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _values(v, digits: int = 10) -> str:
    """Comma-separated values to ``digits`` significant digits (no overflow)."""
    return ", ".join(f"{x + 0.0:.{digits}g}" for x in v)


def placements(m) -> dict:
    """The machine's ``base`` and ``tool`` placements as JSON values (``xyz`` in the
    length unit, ``rpy`` in the file's angle unit), only those the file has."""
    out = {}
    for key in ("base", "tool"):
        placement = getattr(m, key)
        if placement is not None:
            out[key] = {"xyz": [float(x) for x in placement.xyz],
                        "rpy": [float(x) for x in placement.rpy],
                        "rpy_unit": m.angle_unit}
    return out


def describe(m) -> list[str]:
    """Lines naming the machine's base and tool frames (none without them)."""
    lines = []
    for key, what in (("base", "base frame (world <- frame 0)"),
                      ("tool", f"tool frame (frame {m.n} -> tool)")):
        placement = getattr(m, key)
        if placement is not None:
            lines.append(f"{what}: xyz = [{_values(placement.xyz)}] "
                         f"{one_line(m.length_unit)}, rpy = [{_values(placement.rpy)}] "
                         f"{m.angle_unit}")
    return lines


def run(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    given = parse_values(args.q, m)
    q = parse_q(args.q, m, args.degrees)
    with np.errstate(over="ignore", invalid="ignore"):   # an overflow shows as inf/null
        T = m.fkine(q)
    units = q_units(m, args.degrees)
    if args.json:      # q as given, in q_units; inf/nan (overflow) as null
        print_json({"machine": m.name, "joints": list(m.joint_names), "q": given.tolist(),
                    "q_units": units,
                    "pose": T.tolist(), "position": T[:3, 3].tolist(),
                    "length_unit": m.length_unit, **placements(m)})
    else:
        unit = " (R joints in degrees)" if args.degrees and "R" in m.types else ""
        pose = (f"^0T_{m.n}" if m.base is None and m.tool is None else
                " · ".join((["base"] if m.base is not None else []) + [f"^0T_{m.n}"]
                           + (["tool"] if m.tool is not None else [])))
        print(f"{one_line(m.name)}: {pose} at {joint_values(m, given)}{unit}")
        for line in describe(m):
            print(line)
        print(format_matrix(T, ["", "", "", ""], ["x", "y", "z", "p"]))
        print(f"position: [{_values(T[:3, 3])}] {one_line(m.length_unit)}")
    return 0
