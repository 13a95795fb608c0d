"""Standard and modified DH tables: the exact conversion between the two conventions.

A modified (Craig, Khalil–Kleinfinger) table gives, in row i, the twist α_{i−1} and
length a_{i−1} of the link before joint i, then θ_i and d_i:
``^{i−1}T_i = Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(θ_i) · Tz(d_i)``. A standard table
(the paper's equation 1) gives ``A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``.
Since ``Tx`` and ``Rx`` commute, the product of a modified chain regroups exactly
into a standard one::

    Π_i Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)
      = [Rx(α_0) Tx(a_0)] · Π_i Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i) · [Tx(a_n) Rx(α_n)]⁻¹

with ``a_n = α_n = 0``: the standard row i takes θ_i, d_i, the type and the limits of
modified row i and a_i, α_i of modified row i + 1 (0 for the last row), and the
first row's α_0, a_0 move into the base frame. The other way, the last standard
row's a_n, α_n move into the tool frame. Joint variables, types and limits stay
with their joints, so the tool pose and every Jacobian are the same functions of q.

A machine described in the modified convention keeps its table as written
(:class:`~reconkin.model.ModifiedTable`, to describe and save itself; made by
:meth:`reconkin.Machine.from_modified`) and holds
the standard equivalent as its ``joints``, ``base`` and ``tool``: every algorithm of
reconkin then works for both conventions. The intermediate frames it reports
(``fkine_all``, pictures) are those of the standard equivalent.

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.convention import to_convention
>>> m = reconkin.load("puma560")
>>> mdh = to_convention(m, "modified")
>>> mdh.convention, bool(np.allclose(mdh.fkine([0.1] * 6), m.fkine([0.1] * 6)))
('modified', True)
>>> to_convention(mdh, "standard").convention
'standard'
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

from .errors import MachineError
from .frames import placement_matrix, rotation_to_rpy
from .model import CONVENTIONS, Joint, MachineModel as Machine, ModifiedTable, Placement

__all__ = ["CONVENTIONS", "standard_equivalent", "to_convention", "check_convention"]


def check_convention(convention: object) -> str:
    """``convention`` if it is one of :data:`~reconkin.model.CONVENTIONS`, else
    MachineError naming the two."""
    if not isinstance(convention, str) or convention not in CONVENTIONS:
        raise MachineError(f"convention must be 'standard' or 'modified', got "
                           f"{convention!r}")
    return convention


def _link(a: float, alpha: float, angle_unit: str) -> "Placement | None":
    """``Tx(a) · Rx(α)`` (= ``Rx(α) · Tx(a)``) as a placement, None when both are 0:
    xyz ``(a, 0, 0)``, rpy ``(α, 0, 0)`` in ``angle_unit``, exactly as written."""
    if not a and not alpha:
        return None
    return Placement(xyz=(a, 0, 0), rpy=(alpha, 0, 0))


def _compose(first: "Placement | None", second: "Placement | None",
             angle_unit: str) -> "Placement | None":
    """``first · second`` as a placement: exact when one of them is None (or the
    identity), else the product in floats (rpy from the rotation, to rounding)."""
    if first is None or first.is_identity:
        return second
    if second is None or second.is_identity:
        return first
    T = (placement_matrix(first.xyz, first.rpy_rad(angle_unit))
         @ placement_matrix(second.xyz, second.rpy_rad(angle_unit)))
    rpy = rotation_to_rpy(T[:3, :3])
    if angle_unit == "deg":
        rpy = tuple(math.degrees(x) for x in rpy)
    return Placement(xyz=tuple(float(x) for x in T[:3, 3]), rpy=tuple(float(x) for x in rpy))


def standard_equivalent(rows: Sequence[Joint], base: "Placement | None" = None,
                        angle_unit: str = "rad"
                        ) -> "tuple[tuple[Joint, ...], Placement | None]":
    """``(joints, base)``: the exact standard equivalent of a modified DH table (rows
    as written: see :class:`~reconkin.model.ModifiedTable`) placed at ``base``; the
    tool is unchanged. Row i of the standard table takes a_i, α_i of modified row
    i + 1 (0 for the last), and the base takes the first row's a_0, α_0.

    Raises
    ------
    MachineError
        No rows.
    """
    rows = tuple(rows)
    if not rows:
        raise MachineError("a modified table needs at least one row")
    joints = []
    for i, row in enumerate(rows):
        nxt = rows[i + 1] if i + 1 < len(rows) else None
        joints.append(Joint(row.type, theta=row.theta, d=row.d,
                            a=nxt.a if nxt is not None else 0,
                            alpha=nxt.alpha if nxt is not None else 0,
                            angle_unit=row.angle_unit, qlim=row.qlim, name=row.name))
    first = rows[0]
    return tuple(joints), _compose(base, _link(first.a, first.alpha, angle_unit),
                                   angle_unit)


def to_convention(machine: Machine, convention: str) -> Machine:
    """The same machine described in ``convention``: the same tool pose and
    Jacobians at every q (exact; to rounding where a base or tool frame and a moved
    link combine).

    ``"standard"`` gives the standard equivalent (for a modified machine: its own
    ``joints``, ``base``, ``tool``). ``"modified"`` gives a modified table whose row
    i holds α_{i−1}, a_{i−1} of the standard table (0 for the first row), the last
    row's a_n, α_n moved into the tool frame.

    Examples
    --------
    >>> import reconkin
    >>> m = to_convention(reconkin.load("pa10-6c"), "modified")
    >>> [j.alpha for j in m.modified.joints]
    [0, -90, 0, 90, -90, 90]
    """
    if not isinstance(machine, Machine):
        raise MachineError(f"to_convention: expected a Machine, got "
                           f"{type(machine).__name__}")
    convention = check_convention(convention)
    if convention == machine.convention:
        return machine
    if convention == "standard":
        return replace(machine, modified=None)
    std = machine.joints
    rows = tuple(Joint(j.type, theta=j.theta, d=j.d,
                       a=std[i - 1].a if i else 0, alpha=std[i - 1].alpha if i else 0,
                       angle_unit=j.angle_unit, qlim=j.qlim, name=j.name)
                 for i, j in enumerate(std))
    last = std[-1]
    tool = _compose(_link(last.a, last.alpha, machine.angle_unit), machine.tool,
                    machine.angle_unit)
    joints, base = standard_equivalent(rows, machine.base, machine.angle_unit)
    return type(machine)(machine.name, joints, source=machine.source,
                         length_unit=machine.length_unit, angle_unit=machine.angle_unit,
                         base=base, tool=tool, modified=ModifiedTable(rows, machine.base))
