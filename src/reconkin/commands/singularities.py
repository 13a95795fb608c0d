"""``reconkin singularities``: the symbolic singular conditions of a machine, classified."""

from __future__ import annotations

import argparse

import sympy as sp

from .. import io
from ..cli import add_machine_argument, print_json
from ..errors import MachineError
from ..singularity.conditions import METHODS, conditions, table_values

NAME = "singularities"
HELP = "singular conditions: det J factored, each factor classified (wrist, elbow, ...)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--geometry", choices=("numeric", "symbolic"), default="numeric",
                        help="table values, or lengths/offsets/twists as symbols a_i, d_i, ...")
    parser.add_argument("--keep", metavar="KINDS", default=None,
                        help="with --geometry symbolic: keep the machine's own values of "
                             "these columns, e.g. 'theta,Ks,Kc' (twists and offsets "
                             "numeric, lengths symbolic)")
    parser.add_argument("--subs", metavar="NAME=VALUE,...", default=None,
                        help="with --geometry symbolic: fix geometry symbols, e.g. "
                             "'a4=0,a5=0,d5=0' (theta in radians)")
    parser.add_argument("--method", choices=METHODS, default="auto")
    parser.add_argument("--max-terms", type=int, default=10000, metavar="N",
                        help="give up (and say so) past N terms in a polynomial")


def _parse_subs(text: str) -> dict[str, float]:
    out = {}
    for k, item in enumerate(text.split(","), start=1):
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            raise MachineError(f"--subs: item {k} {item!r} is not NAME=VALUE")
        if name.strip() in out:
            raise MachineError(f"--subs: {name.strip()} is given twice")
        try:
            out[name.strip()] = sp.Rational(value.strip())
        except (TypeError, ValueError, SyntaxError):
            raise MachineError(f"--subs: {name.strip()}: {value.strip()!r} is not a "
                               f"number") from None
    return out


def run(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    subs: dict = {}
    if args.keep is not None or args.subs is not None:
        if args.geometry != "symbolic":
            raise MachineError("singularities: --keep and --subs go with --geometry symbolic")
        if args.keep:
            subs.update(table_values(m, [k.strip() for k in args.keep.split(",")]))
        if args.subs:
            subs.update(_parse_subs(args.subs))
    if args.max_terms < 1:
        raise MachineError(f"--max-terms must be positive, got {args.max_terms}")
    report = conditions(m, args.geometry, substitutions=subs or None, method=args.method,
                        max_terms=args.max_terms)
    if args.json:
        print_json(report.to_json())
        return 0
    print(f"{m.name}: {report.quantity}, {report.method} method, {args.geometry} geometry "
          f"({report.seconds:.2f} s)")
    if report.singular_everywhere:
        print(f"  {report.quantity} = 0 identically: singular everywhere")
    elif report.complete:
        if report.determinant is not None:
            print(f"  {report.quantity} = {sp.sstr(report.determinant)}")
        for c in report.factors:
            joints = ",".join(f"q{j}" for j in c.joints) or "none"
            power = f" (power {c.power})" if c.power > 1 else ""
            print(f"  {c.cls:<13} {str(c)}{power}   joints: {joints}")
        for f in report.nonvanishing:
            joints = ",".join(f"q{j}" for j in f.joints)
            power = f" (power {f.power})" if f.power > 1 else ""
            print(f"  {'never zero':<13} {str(f)}{power}   joints: {joints}   "
                  f"(sign {f.sign:+d}, |f| >= {f.lower_bound:.3g}: not a condition)")
    for note in report.notes:
        print(f"  note: {note}")
    return 0
