"""``reconkin machines``: list the built-in machines and the shipped machine tools
(joint types, source)."""

from __future__ import annotations

import argparse

from ... import io
from ...machining.machine_tool import machine_tool_names
from ..support import print_json
from ...support.display import one_line

NAME = "machines"
HELP = ("list the built-in machines and machine tools: name, joint types, title and the "
        "source of the table")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    rows = []
    for name in io.builtin_names() + machine_tool_names():
        m = io.load(name)
        rows.append({"name": name, "title": m.name, "types": m.types, "joints": m.n,
                     "length_unit": m.length_unit, "convention": m.convention,
                     "source": m.source})
    if args.json:
        print_json({"machines": rows})
        return 0
    width = max(len(r["name"]) for r in rows)
    types = max(len(r["types"]) for r in rows)
    for r in rows:
        print(f"{r['name']:<{width}}  {r['types']:<{types}}  {one_line(r['title'])}  "
              f"({one_line(r['source'])})")
    return 0
