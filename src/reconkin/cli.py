"""The ``reconkin`` command: a thin layer that parses, calls the library, prints.

Every error in the input is one line on stderr (``reconkin: error: ...``) and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Callable, Sequence

import numpy as np

from . import io
from .errors import MachineError
from .model import FRAMES, METHODS, Machine

__all__ = ["main", "parse_q"]

_COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {}


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        raise MachineError(f"{self.prog}: {message}")


def command(name: str):
    """Register the function that runs sub-command ``name``."""
    def register(fn):
        _COMMANDS[name] = fn
        return fn
    return register


def parse_q(text: str, machine: Machine, degrees: bool = False) -> np.ndarray:
    """Joint values from ``"Q1,...,Qn"``: radians (or degrees with ``degrees``) for R
    joints, the machine's length unit for T joints; shape ``(n,)``.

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
            raise MachineError(f"--q: value {k} {part!r} is not a number") from None
        if not math.isfinite(value):
            raise MachineError(f"--q: value {k} {part!r} is not finite")
        values.append(value)
    if len(values) != machine.n:
        raise MachineError(f"--q: {machine.name} has {machine.n} joints, got {len(values)} "
                           f"values")
    q = np.array(values)
    if degrees:
        rot = np.array([j.is_rotational for j in machine.joints])
        q[rot] = np.radians(q[rot])
    return q


def _q_units(machine: Machine) -> list[str]:
    return ["rad" if j.is_rotational else (machine.length_unit or "length")
            for j in machine.joints]


def _print_json(obj: dict) -> None:
    print(json.dumps(obj, indent=2))


def _format_matrix(M: np.ndarray, row_labels: Sequence[str], col_labels: Sequence[str]) -> str:
    width = max(13, *(len(c) + 2 for c in col_labels))
    head = " " * 6 + "".join(f"{c:>{width}}" for c in col_labels)
    lines = [head]
    for label, row in zip(row_labels, M):
        lines.append(f"{label:<6}" + "".join(f" {v:>{width - 1}.6g}" for v in row))
    return "\n".join(lines)


@command("machines")
def _cmd_machines(args: argparse.Namespace) -> int:
    rows = []
    for name in io.builtin_names():
        m = io.load(name)
        rows.append({"name": name, "title": m.name, "types": m.types, "joints": m.n,
                     "length_unit": m.length_unit, "source": m.source})
    if args.json:
        _print_json({"machines": rows})
    else:
        for r in rows:
            print(f"{r['name']:<12} {r['types']:<8} {r['title']}  ({r['source']})")
    return 0


@command("fk")
def _cmd_fk(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    q = parse_q(args.q, m, args.degrees)
    T = m.fkine(q)
    if args.json:
        _print_json({"machine": m.name, "q": q.tolist(), "q_units": _q_units(m),
                     "pose": T.tolist(), "position": T[:3, 3].tolist(),
                     "length_unit": m.length_unit})
    else:
        print(f"{m.name}: ^0T_{m.n} at q = {np.round(q, 6).tolist()}")
        print(_format_matrix(T, ["", "", "", ""], ["x", "y", "z", "p"]))
        print(f"position: {np.round(T[:3, 3], 6).tolist()} {m.length_unit}")
    return 0


@command("jacobian")
def _cmd_jacobian(args: argparse.Namespace) -> int:
    m = io.load(args.machine)
    if args.symbolic:
        return _symbolic_jacobian(m, args)
    if args.q is None:
        raise MachineError("jacobian: give --q Q1,...,Qn, or --symbolic")
    q = parse_q(args.q, m, args.degrees)
    J = m.jacobian(q, method=args.method, frame=args.frame)
    if args.json:
        _print_json({"machine": m.name, "q": q.tolist(), "q_units": _q_units(m),
                     "method": args.method, "frame": args.frame, "rows": list(_ROWS),
                     "jacobian": J.tolist()})
    else:
        print(f"{m.name}: geometric Jacobian, {args.method} method, {args.frame} frame, "
              f"rows (v, ω)")
        print(_format_matrix(J, _ROWS, [f"q{i}" for i in range(1, m.n + 1)]))
    return 0


_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def _symbolic_jacobian(m: Machine, args: argparse.Namespace) -> int:
    import sympy as sp
    if args.q is not None:
        raise MachineError("jacobian: --symbolic takes no --q")
    J = m.symbolic_jacobian(method=args.method, frame=args.frame)
    temps, (reduced,) = sp.cse(J)
    show = sp.latex if args.latex else sp.sstr
    print(f"# {m.name}: geometric Jacobian, {args.method} method, {args.frame} frame, "
          f"rows (v, ω), in q1..q{m.n}")
    for sym, expr in temps:
        print(f"{show(sym)} = {show(expr)}")
    for i in range(J.rows):
        for j in range(J.cols):
            print(f"J[{_ROWS[i]}, q{j + 1}] = {show(reduced[i, j])}")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="reconkin", description="Kinematics of reconfigurable machines "
                "(standard DH): forward kinematics and Jacobians by the vector and "
                "Newton-Euler methods.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("machines", help="list the built-in machines")
    s.add_argument("--json", action="store_true", help="print JSON")

    def machine_arg(s):
        s.add_argument("machine", metavar="MACHINE",
                       help="built-in name (see 'reconkin machines') or a .toml file")

    s = sub.add_parser("fk", help="forward kinematics: the pose ^0T_n at q")
    machine_arg(s)
    s.add_argument("--q", required=True, metavar="Q1,...,Qn",
                   help="joint values: rad (R) and length unit (T)")
    s.add_argument("--degrees", action="store_true", help="read R joint values in degrees")
    s.add_argument("--json", action="store_true", help="print JSON")

    s = sub.add_parser("jacobian", help="the geometric Jacobian, numeric or symbolic")
    machine_arg(s)
    s.add_argument("--q", metavar="Q1,...,Qn", help="joint values: rad (R), length (T)")
    s.add_argument("--method", default="vector", choices=METHODS)
    s.add_argument("--frame", default="base", choices=FRAMES)
    s.add_argument("--degrees", action="store_true", help="read R joint values in degrees")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.add_argument("--symbolic", action="store_true", help="print the symbolic Jacobian")
    s.add_argument("--latex", action="store_true", help="with --symbolic: LaTeX")
    return p


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--q -90,0`` through: argparse would take ``-90,0`` for an option."""
    out: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg == "--q":
            nxt = next(it, None)
            out.append("--q" if nxt is None else f"--q={nxt}")
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, or 2 for bad input)."""
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        args = _parser().parse_args(args_list)
        return _COMMANDS[args.command](args)
    except MachineError as exc:
        print(f"reconkin: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reconkin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
