"""``reconkin export``: a machine as URDF (SI units) or as a machine file (TOML)."""

from __future__ import annotations

import argparse
import sys

from ... import io
from ..support import add_machine_argument
from ...support.display import one_line
from ...support.files import atomic_write_text, check_writable, set_inputs

NAME = "export"
HELP = "write a machine as URDF (SI units: m, rad) or as a machine file (TOML)"
FORMATS = ("urdf", "toml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--format", required=True, choices=FORMATS,
                        help="urdf: a URDF robot (lengths in metres, the tool link "
                             "named 'tool'); toml: reconkin's machine file")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write to FILE (atomically) instead of standard output")


def run(args: argparse.Namespace) -> int:
    set_inputs(args.machine, getattr(args, "structure_geometry", None))
    if args.output:
        check_writable(args.output, option="-o")
    m = io.load(args.machine)
    if args.format == "urdf":
        from ...interop.urdf import to_urdf
        text = to_urdf(m)
    else:
        text = io.dumps(m)
    if args.output:
        atomic_write_text(args.output, text, option="-o")
        print(one_line(f"wrote {args.output}: {args.format} of {m.name!r}"), file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
