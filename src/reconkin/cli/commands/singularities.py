"""``reconkin singularities``: the symbolic singular conditions of a machine, classified."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from ... import io
from ..support import add_machine_argument, print_json
from ...support.display import one_line
from ...errors import MachineError
from ...options import GEOMETRIES, SINGULARITY_METHODS, check_option
from ...tasks import TASKS
from ...transforms import format_expr

if TYPE_CHECKING:
    import sympy as sp

# SymPy and the singularity analysis are imported when the command runs, not when the
# command line is parsed (every other command would pay for them)

NAME = "singularities"
HELP = "singular conditions: det J factored, each factor classified (wrist, elbow, ...)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--geometry", default="numeric", metavar="numeric|symbolic|G.toml",
                        help="table values, or lengths/offsets/twists as symbols a_i, "
                             "d_i, ...; with a structure code as MACHINE also a CNC-R GKM "
                             "geometry file (or a shipped geometry's name)")
    parser.add_argument("--keep", metavar="KINDS", action="append", default=None,
                        help="with --geometry symbolic: keep the machine's own values of "
                             "these columns, e.g. 'theta,Ks,Kc' (twists and offsets "
                             "numeric, lengths symbolic); may be repeated")
    parser.add_argument("--subs", metavar="NAME=VALUE,...", action="append", default=None,
                        help="with --geometry symbolic: fix geometry symbols, e.g. "
                             "'a4=0,a5=0,d5=0' (theta in radians); may be repeated (the "
                             "lists are merged, a name given twice is refused)")
    parser.add_argument("--method", choices=SINGULARITY_METHODS, default="auto")
    parser.add_argument("--task", choices=TASKS, default="pose",
                        help="rows of the tool point's Jacobian analysed: pose (6), "
                             "position (3), tool-axis (5: the spin about the tool axis "
                             "is free); default pose")
    parser.add_argument("--max-terms", type=int, default=10000, metavar="N",
                        help="give up (and say so) past N terms in a polynomial")


def _parse_keep(texts: list[str]) -> list[str]:
    from ...singularity.polys import GEOMETRY_KINDS
    kinds: list[str] = []
    for text in texts:
        for item in text.split(","):
            kind = item.strip()
            try:
                check_option("column", kind, GEOMETRY_KINDS)
            except MachineError as exc:
                raise MachineError(f"--keep: {exc}") from None
            if kind not in kinds:
                kinds.append(kind)
    return kinds


def _exact_value(name: str, value: str) -> "sp.Rational":
    import sympy as sp
    """``value`` (a decimal or ``P/Q``) as an exact rational, its size checked before it
    is built (``1e300000000`` would otherwise take minutes), else MachineError."""
    import decimal
    parts = value.split("/")
    try:
        numbers = [decimal.Decimal(p.strip()) for p in parts] if len(parts) <= 2 else None
    except decimal.InvalidOperation:
        numbers = None
    if not numbers or any(d.is_nan() for d in numbers):
        raise MachineError(f"--subs: {name}: {value[:40]!r} is not a number")
    if any(not d.is_finite() or (d and abs(d.adjusted()) > 308) for d in numbers):
        raise MachineError(f"--subs: {name}: {value[:40]!r} is out of range (a finite "
                           f"number, 0 or of magnitude 1e-308 to 1.8e308)")
    try:
        number = sp.Rational(value)
    except (TypeError, ValueError, ZeroDivisionError, SyntaxError):
        raise MachineError(f"--subs: {name}: {value[:40]!r} is not a number") from None
    if not math.isfinite(float(number)):
        raise MachineError(f"--subs: {name}: {value[:40]!r} is out of range (more than "
                           f"1.8e308 in magnitude)")
    return number


def _parse_subs(texts: list[str] | str) -> "dict[str, sp.Rational]":
    """``NAME=VALUE`` items of every ``--subs`` option, merged; a name given twice (in
    one option or two) is refused. Values are exact (``0.1 -> 1/10``) and finite."""
    out: dict = {}
    for text in [texts] if isinstance(texts, str) else texts:
        for k, item in enumerate(text.split(","), start=1):
            name, eq, value = item.partition("=")
            name, value = name.strip(), value.strip()
            if not eq or not name:
                raise MachineError(f"--subs: item {k} {item!r} is not NAME=VALUE")
            if name in out:
                raise MachineError(f"--subs: {name} is given twice")
            out[name] = _exact_value(name, value)
    return out


_HINT = ("fix part of the geometry to make it smaller: --keep theta,Ks,Kc (the "
         "machine's own offsets and twists) and/or --subs NAME=VALUE,... (e.g. "
         "--subs a4=0,a5=0,d5=0 for a spherical wrist), or raise --max-terms")


def run(args: argparse.Namespace) -> int:
    from ...singularity import singular_conditions, table_values
    if args.geometry not in GEOMETRIES:             # a geometry file for a structure code
        if not io.is_structure_code(args.machine):
            raise MachineError(f"--geometry must be numeric or symbolic (or, with a "
                               f"structure code as MACHINE, a geometry file), got "
                               f"{args.geometry!r}")
        from ... import gkm
        args.machine = io.StructureName(args.machine,
                                        gkm.concrete_machine(args.machine, args.geometry))
        args.geometry = "numeric"
    m = io.load(args.machine)
    subs: dict = {}
    if args.keep is not None or args.subs is not None:
        if args.geometry != "symbolic":
            raise MachineError("singularities: --keep and --subs go with --geometry symbolic")
        if args.keep:
            subs.update(table_values(m, _parse_keep(args.keep)))
        if args.subs:
            subs.update(_parse_subs(args.subs))
    if args.max_terms < 1:
        raise MachineError(f"--max-terms must be positive, got {args.max_terms}")
    report = singular_conditions(m, args.geometry, substitutions=subs or None,
                                 method=args.method, task=args.task,
                                 max_terms=args.max_terms)
    notes = list(report.notes)
    if not report.complete and args.geometry == "symbolic":
        notes.append(_HINT)
    elif not report.complete:
        notes.append("raise --max-terms to let the polynomials grow larger")
    if args.json:
        data = report.to_json()
        data["notes"] = notes
        print_json(data)
        return 0
    print(one_line(f"{m.name}: {report.quantity} of the {report.task} Jacobian "
                   f"({report.rows}x{report.n}), {report.method} method, {args.geometry} "
                   f"geometry ({report.seconds:.2f} s)"))
    if report.singular_everywhere:
        print(f"  {report.quantity} = 0 identically: singular everywhere")
    elif report.complete:
        if report.determinant is not None:
            print(f"  {report.quantity} = {one_line(format_expr(report.determinant))}")
        for c in report.factors:
            joints = ",".join(f"q{j}" for j in c.joints) or "none"
            power = f" (power {c.power})" if c.power > 1 else ""
            print(f"  {c.cls:<13} {one_line(c)}{power}   joints: {joints}")
        for f in report.nonvanishing:
            joints = ",".join(f"q{j}" for j in f.joints)
            power = f" (power {f.power})" if f.power > 1 else ""
            print(f"  {'never zero':<13} {one_line(f)}{power}   joints: {joints}   "
                  f"(sign {f.sign:+d}, |f| >= {f.lower_bound:.3g}: not a condition)")
    for note in notes:
        print(f"  note: {one_line(note)}")
    return 0
