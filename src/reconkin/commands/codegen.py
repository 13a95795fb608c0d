"""``reconkin codegen``: a self-contained Python or C function for a machine's Jacobian or pose."""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
from pathlib import Path

from .. import io
from ..cli import add_machine_argument, print_json
from ..codegen import KINDS, LANGS, cse_form, default_function_name, python_source, c_source
from ..errors import MachineError
from ..model import FRAMES, METHODS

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


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a
    rename, so that ``path`` is never half written."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MachineError(f"{path}: folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise MachineError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        raise MachineError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def run(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    if args.kind == "fkine" and (args.method, args.frame) != (METHODS[0], FRAMES[0]):
        raise MachineError("codegen: --method and --frame go with --kind jacobian")
    name = args.name or default_function_name(m.name, args.kind)
    form = cse_form(m, kind=args.kind, method=args.method, frame=args.frame)
    text = python_source(form, name) if args.lang == "python" else c_source(form, name)
    if args.output:
        write_atomically(Path(args.output), text)
    summary = {"machine": m.name, "lang": args.lang, "kind": args.kind,
               "method": form.method, "frame": form.frame, "function": name,
               "shape": list(form.shape), "operations": form.operation_count(),
               "sha256": hashlib.sha256(text.encode()).hexdigest(),
               "path": str(args.output) if args.output else None}
    if args.json:
        print_json(summary if args.output else {**summary, "source": text})
    elif args.output:
        print(f"wrote {args.output}: {name}, {form.operation_count()} operations",
              file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
