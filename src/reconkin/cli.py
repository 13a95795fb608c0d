"""The ``reconkin`` command: a thin layer that parses, calls the library, prints.

Each sub-command lives in its own module of :mod:`reconkin.commands`, which
defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``; this
module finds them, builds the parser and turns every :class:`MachineError` into one
line on stderr (``reconkin: error: ...``) and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import pkgutil
import sys
from typing import Sequence

import numpy as np

from .errors import MachineError
from .model import Machine

__all__ = ["main", "parse_q", "q_units", "print_json", "format_matrix", "add_machine_argument"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        raise MachineError(f"{self.prog}: {message}")


def parse_q(text: str, machine: Machine, degrees: bool = False, option: str = "--q"
            ) -> np.ndarray:
    """Joint values from ``"Q1,...,Qn"``: radians (or degrees with ``degrees``) for R
    joints, the machine's length unit for T joints; shape ``(n,)``. ``option`` names
    the command-line option in error messages.

    Examples
    --------
    >>> import reconkin
    >>> parse_q("0,90,0,0,0,0", reconkin.load("pa10-6c"), degrees=True).round(4)
    array([0.    , 1.5708, 0.    , 0.    , 0.    , 0.    ])
    """
    parts = [p.strip() for p in text.split(",")]
    values = []
    for k, part in enumerate(parts, start=1):
        try:
            value = float(part)
        except ValueError:
            raise MachineError(f"{option}: value {k} {part!r} is not a number") from None
        if not math.isfinite(value):
            raise MachineError(f"{option}: value {k} {part!r} is not finite")
        values.append(value)
    if len(values) != machine.n:
        raise MachineError(f"{option}: {machine.name} has {machine.n} joints, got "
                           f"{len(values)} values")
    q = np.array(values)
    if degrees:
        rot = np.array([j.is_rotational for j in machine.joints])
        q[rot] = np.radians(q[rot])
    return q


def q_units(machine: Machine) -> list[str]:
    """Unit of each joint variable: ``"rad"`` for R, the length unit for T."""
    return ["rad" if j.is_rotational else (machine.length_unit or "length")
            for j in machine.joints]


def print_json(obj: dict) -> None:
    """Print ``obj`` as indented JSON on stdout."""
    print(json.dumps(obj, indent=2))


def format_matrix(M: np.ndarray, row_labels: Sequence[str], col_labels: Sequence[str]) -> str:
    """A matrix as an aligned text table with row and column labels."""
    width = max(13, *(len(c) + 2 for c in col_labels))
    head = " " * 6 + "".join(f"{c:>{width}}" for c in col_labels)
    lines = [head]
    for label, row in zip(row_labels, M):
        lines.append(f"{label:<6}" + "".join(f" {v + 0.0:>{width - 1}.6g}" for v in row))
    return "\n".join(lines)


def add_machine_argument(parser: argparse.ArgumentParser) -> None:
    """The positional MACHINE argument shared by most sub-commands."""
    parser.add_argument("machine", metavar="MACHINE",
                        help="built-in name (see 'reconkin machines') or a .toml file")


def _command_modules() -> list:
    from . import commands
    names = sorted(m.name for m in pkgutil.iter_modules(commands.__path__)
                   if not m.name.startswith("_"))
    return [importlib.import_module(f"{commands.__name__}.{name}") for name in names]


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    p = _Parser(prog="reconkin", description="Kinematics of reconfigurable machines "
                "(standard DH): forward kinematics, Jacobians by the vector and "
                "Newton-Euler methods, the CNC-R Global Kinematic Model.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    runners = {}
    for module in _command_modules():
        s = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(s)
        runners[module.NAME] = module.run
    return p, runners


_VALUE_OPTIONS = ("--q", "--fix", "--xrange", "--yrange")


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--q -90,0`` through: argparse would take ``-90,0`` for an option.

    Applies to the options of :data:`_VALUE_OPTIONS`, whose values are comma lists
    that may start with a minus sign.
    """
    out: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg in _VALUE_OPTIONS:
            nxt = next(it, None)
            out.append(arg if nxt is None else f"{arg}={nxt}")
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, or 2 for bad input)."""
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        parser, runners = _parser()
        args = parser.parse_args(args_list)
        return runners[args.command](args)
    except MachineError as exc:
        print(f"reconkin: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reconkin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
