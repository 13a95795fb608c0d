"""``reconkin machines``: list the built-in machines."""

from __future__ import annotations

import argparse

from .. import io
from ..cli import print_json, printable

NAME = "machines"
HELP = "list the built-in machines"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    rows = []
    for name in io.builtin_names():
        m = io.load(name)
        rows.append({"name": name, "title": m.name, "types": m.types, "joints": m.n,
                     "length_unit": m.length_unit, "source": m.source})
    if args.json:
        print_json({"machines": rows})
    else:
        for r in rows:
            print(f"{r['name']:<12} {r['types']:<8} {printable(r['title'])}  "
                  f"({printable(r['source'])})")
    return 0
