"""What the sub-commands of :mod:`reconkin.cli.commands` share: parsing joint values and
numbers from the command line, the MACHINE argument, and printing JSON and matrices.

Examples
--------
>>> parse_numbers("1, -2.5,3e2", "--pose")
[1.0, -2.5, 300.0]
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Sequence

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine

__all__ = ["parse_q", "parse_values", "parse_numbers", "q_units", "joint_values", "print_json",
           "json_safe", "format_matrix", "add_machine_argument", "add_plan_arguments",
           "plan_options"]


def parse_numbers(text: str, option: str) -> list[float]:
    """The finite numbers of ``"A,B,..."``, else MachineError naming ``option``, the
    value's position and its text.

    Examples
    --------
    >>> parse_numbers("1, -2.5,3e2", "--pose")
    [1.0, -2.5, 300.0]
    """
    values = []
    for k, part in enumerate((p.strip() for p in text.split(",")), start=1):
        try:
            value = float(part)
        except ValueError:
            raise MachineError(f"{option}: value {k} {part[:40]!r} is not a "
                               f"number") from None
        if not math.isfinite(value):
            raise MachineError(f"{option}: value {k} {part[:40]!r} is not finite")
        values.append(value)
    return values


def parse_values(text: str, machine: Machine, option: str = "--q") -> np.ndarray:
    """The numbers of ``"Q1,...,Qn"`` as written, shape ``(n,)``: one per joint of
    ``machine``, each finite, else MachineError naming ``option`` and the value."""
    values = parse_numbers(text, option)
    if len(values) != machine.n:
        raise MachineError(f"{option}: {machine.name} has {machine.n} joints, got "
                           f"{len(values)} values")
    return np.array(values)


def parse_q(text: str, machine: Machine, degrees: bool = False, option: str = "--q"
            ) -> np.ndarray:
    """Joint values from ``"Q1,...,Qn"``: radians (or degrees with ``degrees``) for R
    joints, the machine's length unit for T joints; shape ``(n,)``, in radians for R
    joints. ``option`` names the command-line option in error messages. Degrees are
    reduced modulo 360 exactly before the conversion (``1e20`` degrees is 280°).

    Examples
    --------
    >>> import reconkin
    >>> parse_q("0,90,0,0,0,0", reconkin.load("pa10-6c"), degrees=True).round(4)
    array([0.    , 1.5708, 0.    , 0.    , 0.    , 0.    ])
    """
    q = parse_values(text, machine, option)
    if degrees:
        rot = np.array([j.is_rotational for j in machine.joints])
        q[rot] = np.radians(np.fmod(q[rot], 360.0))
    return q


def q_units(machine: Machine, degrees: bool = False) -> list[str]:
    """Unit of each joint variable: ``"rad"`` (``"deg"`` with ``degrees``) for R, the
    length unit for T."""
    return [("deg" if degrees else "rad") if j.is_rotational
            else (machine.length_unit or "length") for j in machine.joints]


def joint_values(machine: Machine, values: Sequence[float], vector: str = "q = [{}]",
                 digits: int = 10) -> str:
    """Joint values as text: ``vector`` with ``v1, v2, ...`` in its ``{}`` for a machine
    whose joints have no names, ``C = v1, A = v2`` (its
    :attr:`~reconkin.model.MachineModel.joint_names`) when some have; each value to
    ``digits`` significant digits.

    Examples
    --------
    >>> from reconkin import Joint, Machine
    >>> joint_values(Machine("m", (Joint("R"), Joint("T"))), [0.5, 2])
    'q = [0.5, 2]'
    >>> joint_values(Machine("m", (Joint("R", name="C"), Joint("T"))), [0.5, 2])
    'C = 0.5, q2 = 2'
    """
    texts = [f"{float(x) + 0.0:.{digits}g}" for x in values]
    if not any(j.name for j in machine.joints):
        return vector.format(", ".join(texts))
    return ", ".join(f"{name} = {t}" for name, t in zip(machine.joint_names, texts))


def json_safe(obj):
    """``obj`` with every non-finite float (inf, nan) replaced by ``None``, NumPy
    scalars and arrays as Python numbers and lists: valid JSON (no ``Infinity``)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {key: json_safe(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(value) for value in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        return json_safe(obj.item())
    return obj


def print_json(obj: dict) -> None:
    """Print ``obj`` as indented JSON on stdout; inf and nan become ``null``."""
    print(json.dumps(json_safe(obj), indent=2, allow_nan=False))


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
                        help="built-in name (see 'reconkin machines'), a .toml file, or a "
                             "structure code with --geometry")


def add_plan_arguments(parser: argparse.ArgumentParser, labels_only: bool = False) -> None:
    """``--plan``, ``--q0`` and ``--branch``: the start and plan of
    :func:`reconkin.path.follow`, for ``path`` and ``select`` (``labels_only``: a
    branch by its label only, as an index differs from machine to machine)."""
    from ..path import PLANS
    parser.add_argument("--plan", default="global", choices=PLANS,
                        help="global (default): the best sequence over the whole path, "
                             "every branch of the first pose's solutions considered; "
                             "greedy: pose after pose from the previous solution")
    parser.add_argument("--q0", default=None, metavar="Q1,...,Qn",
                        help="start at the solution of the first pose nearest these "
                             "joint values (rad for R, length unit for T)")
    if labels_only:
        parser.add_argument("--branch", default=None, metavar="LABEL",
                            help="global plan: start each structure at the first pose's "
                                 "solution of this label (e.g. RUN) where it has one")
        parser.set_defaults(labels_only=True)
        return
    parser.add_argument("--branch", default=None, metavar="K|LABEL",
                        help="global plan: start at the first pose's K-th solution "
                             "(from 0; the JSON output lists them as 'starts') or at "
                             "the one of this label (e.g. RUN, A+; 'reconkin ik --all' "
                             "shows them)")


def plan_options(args: argparse.Namespace, n: int) -> dict:
    """The follow options of ``--plan``, ``--q0`` and ``--branch``, checked
    (MachineError in one line)."""
    out = {"plan": args.plan}
    if args.q0 is not None:
        if args.branch is not None:
            raise MachineError("--q0 and --branch: give one start, not both")
        q0 = parse_numbers(args.q0, "--q0")
        if len(q0) != n:
            raise MachineError(f"--q0: expected {n} values, got {len(q0)}")
        out["q0"] = np.array(q0, dtype=float)
    if args.branch is not None:
        if args.plan != "global":
            raise MachineError("--branch goes with --plan global")
        branch = args.branch.strip()
        if branch.lstrip("+-").isdigit() and getattr(args, "labels_only", False):
            raise MachineError(f"--branch {branch}: give a label (e.g. RUN): a solution's "
                               f"index differs from structure to structure")
        if branch.lstrip("+-").isdigit():
            branch = int(branch)
            if branch < 0:
                raise MachineError(f"--branch must be 0 or more, got {branch}")
        elif not branch:
            raise MachineError("--branch: give an index or a label, got nothing")
        out["branch"] = branch
    return out
