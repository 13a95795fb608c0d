"""``reconkin codegen``: a self-contained Python or C function for a machine's Jacobian or pose."""

from __future__ import annotations

import argparse
import hashlib
import sys

from ... import io
from ..support import add_machine_argument, print_json
from ...support.display import one_line
from ...errors import MachineError
from ...support.files import atomic_write_text, check_writable, set_inputs
from ...options import FRAMES, KINDS, LANGS, METHODS

NAME = "codegen"
HELP = "write a self-contained Python or C function (CSE'd) for the Jacobian or the pose"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--lang", required=True, choices=LANGS, help="language of the source")
    parser.add_argument("--kind", default="jacobian", choices=KINDS,
                        help="the geometric Jacobian (6 x n) or the pose ^0T_n (4 x 4)")
    parser.add_argument("--method", default="vector", choices=METHODS,
                        help="Jacobian method (with --kind jacobian)")
    parser.add_argument("--frame", default="base", choices=FRAMES,
                        help="Jacobian frame (with --kind jacobian)")
    parser.add_argument("--name", help="function name (default: from the machine's name)")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write to FILE (atomically) instead of standard output")
    parser.add_argument("--json", action="store_true",
                        help="print a JSON summary (with the source if there is no -o)")


def run(args: argparse.Namespace) -> int:
    set_inputs(args.machine, getattr(args, "structure_geometry", None))
    from ...codegen import (c_source, check_exportable, cse_form,
                            default_function_name, python_source)          # SymPy: imported when this runs
    m = check_exportable(io.load(args.machine))
    if args.output:
        check_writable(args.output, option="-o")
    if args.kind == "fkine" and (args.method, args.frame) != (METHODS[0], FRAMES[0]):
        raise MachineError("codegen: --method and --frame go with --kind jacobian")
    name = args.name or default_function_name(m.name, args.kind)
    form = cse_form(m, kind=args.kind, method=args.method, frame=args.frame)
    text = python_source(form, name) if args.lang == "python" else c_source(form, name)
    if args.output:
        atomic_write_text(args.output, text, option="-o")
    summary = {"machine": m.name, "lang": args.lang, "kind": args.kind,
               "method": form.method, "frame": form.frame, "function": name,
               "shape": list(form.shape), "operations": form.operations().as_dict(),
               "sha256": hashlib.sha256(text.encode()).hexdigest(),
               "path": str(args.output) if args.output else None}
    if args.json:
        print_json(summary if args.output else {**summary, "source": text})
    elif args.output:
        print(one_line(f"wrote {args.output}: {name}, {form.operations()}"), file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
