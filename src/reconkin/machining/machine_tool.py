"""A machine tool described by its axes, as machine builders describe it, and its exact
standard-DH equivalent.

A machine-tool file (TOML, described in ``docs/machine_tools.md``) names each axis
(``X``, ``C``, ...), says whether it is linear or rotary, whether it moves the table
(the part) or the head (the spindle), its direction in machine coordinates at the home
position (all axes at 0), a point on it (``pivot``, rotary axes), its limits (mm or
degrees), its maximum velocity (per minute) and acceleration (per second squared);
then the spindle's gauge point and axis, the tool length and the part zero. The axes
of each side are listed in the order of the machine's stack: from the bed to the part
for the table side, from the bed to the spindle for the head side.

:func:`to_machine` makes the serial chain from the part to the tool tip that the rest
of reconkin works on: its world frame is the part zero (axes parallel to the
machine's at home, carried by the part), its joints the table axes from the part back
to the bed (each reversed: a table turning by +q turns the tool by −q relative to the
part), then the head axes from the bed to the spindle; the tool frame is the tool tip,
its z axis the tool axis pointing from the tip towards the spindle (as in CL data).
Each joint variable is the machine axis value, 0 at home (mm, or rad in the library as
for every R joint). Nothing from a file is ever evaluated.

Examples
--------
>>> mt = load_machine_tool("table-table-ac")
>>> axis_names(mt)
('C', 'A', 'X', 'Y', 'Z')
>>> m = to_machine(mt)
>>> m.types
'RRTTT'
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..axis_lines import degrees, frame_matrix, length, next_frame, placement, unit
from ..errors import MachineError
from ..machine import Machine
from ..model import MAX_JOINTS, Joint, Placement
from ..options import short_repr
from ..support.reading import parse_toml, read_text, shipped_file, shipped_names
from ..values import MAX_ANGLE, MAX_LENGTH, check_text, finite_number, number_list

__all__ = ["Axis", "MachineTool", "load_machine_tool", "loads_machine_tool",
           "machine_tool_names", "to_machine", "axis_names", "joint_axes",
           "is_machine_tool_text", "AXIS_TYPES", "MOVES", "UNITS", "UNIT_TOL"]

AXIS_TYPES = ("linear", "rotary")
MOVES = ("table", "head")
UNITS = ("mm", "inch")
#: Largest difference from 1 of the length of a direction as written (it is then
#: normalised): covers components written to 7 digits (0.7071068).
UNIT_TOL = 1e-6
#: Axes within this angle (rad) of parallel or perpendicular are made so: rounding only.
_ROUNDING_ANGLE = 1e-12
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,15}")
_FOLDER = "machine_tools"
_HEADER = re.compile(r'^\s*\[\[?\s*"?(machine_tool|axes)"?\s*\]', re.MULTILINE)


def _choice(value: object, key: str, choices: tuple) -> str:
    if not isinstance(value, str) or value not in choices:
        raise MachineError(f"{key!r} must be {' or '.join(map(repr, choices))}, got "
                           f"{short_repr(value)}")
    return value


def _point(value: object, key: str) -> tuple:
    return tuple(float(v) for v in number_list(value, repr(key), 3, MAX_LENGTH))


def _direction(value: object, key: str, tol: float = UNIT_TOL) -> tuple:
    """A unit vector (within ``tol`` of length 1), normalised."""
    v = np.array(_point(value, key))
    norm = float(np.linalg.norm(v))
    if norm == 0:
        raise MachineError(f"{key!r} is the zero vector; it must be a unit vector")
    if abs(norm - 1) > tol:
        raise MachineError(f"{key!r} must be a unit vector, got {short_repr(list(value))} "
                           f"(length {norm:.9g})")
    return tuple(float(c) for c in v / norm)


def _positive(value: object, key: str) -> float:
    number = float(finite_number(value, repr(key), MAX_LENGTH))
    if not number > 0:
        raise MachineError(f"{key!r} must be positive, got {short_repr(value)}")
    return number


def _limits(value: object, key: str = "limits") -> tuple:
    lo, hi = (float(v) for v in number_list(value, repr(key), 2, MAX_ANGLE))
    if not lo < hi:
        raise MachineError(f"{key!r} must be [lo, hi] with lo < hi, got "
                           f"{short_repr(list(value))}")
    return (lo, hi)


def _name(value: object, key: str = "name") -> str:
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise MachineError(f"{key!r} must be a letter followed by at most 15 letters, "
                           f"digits or '_' (X, C, W2), got {short_repr(value)}")
    return value


#: The checks of each key of an axis: value -> the value kept, or MachineError.
_AXIS_CHECKS = {
    "name": _name,
    "type": lambda v: _choice(v, "type", AXIS_TYPES),
    "moves": lambda v: _choice(v, "moves", MOVES),
    "direction": lambda v: _direction(v, "direction"),
    "pivot": lambda v: _point(v, "pivot"),
    "limits": _limits,
    "max_velocity": lambda v: _positive(v, "max_velocity"),
    "max_acceleration": lambda v: _positive(v, "max_acceleration"),
}
_AXIS_REQUIRED = ("name", "type", "moves", "direction")


@dataclass(frozen=True)
class Axis:
    """One axis of a machine tool, as its builder describes it.

    Parameters
    ----------
    name : str
        The axis name, a letter then letters, digits or ``_`` (``"X"``, ``"C"``).
    type : {"linear", "rotary"}
    moves : {"table", "head"}
        What the axis moves: the table (the part) or the head (the spindle).
    direction : (x, y, z)
        Unit vector in machine coordinates at home: the way the moving member goes
        (linear) or turns, right-handed (rotary), when the axis value grows.
    pivot : (x, y, z), optional
        A point on a rotary axis, machine coordinates at home; required for a rotary
        axis, refused for a linear one.
    limits : (lo, hi), optional
        Travel, mm (linear) or degrees (rotary); None: unlimited.
    max_velocity : float, optional
        Length unit (or degrees) per minute.
    max_acceleration : float, optional
        Length unit (or degrees) per second squared.
    """

    name: str
    type: str
    moves: str
    direction: tuple
    pivot: "tuple | None" = None
    limits: "tuple | None" = None
    max_velocity: "float | None" = None
    max_acceleration: "float | None" = None

    def __post_init__(self) -> None:
        for key, check in _AXIS_CHECKS.items():
            value = getattr(self, key)
            if value is not None or key in _AXIS_REQUIRED:
                try:
                    object.__setattr__(self, key, check(value))
                except MachineError as exc:
                    raise MachineError(f"axis {self.name!r}: {exc}") from None
        problem = _pivot_problem(self.type, self.pivot is not None)
        if problem:
            raise MachineError(f"axis {self.name!r}: {problem}")

    @property
    def is_rotary(self) -> bool:
        """True for a rotary axis."""
        return self.type == "rotary"


def _pivot_problem(kind: str, has_pivot: bool) -> str:
    if kind == "rotary" and not has_pivot:
        return "a rotary axis needs 'pivot', a point on the axis"
    if kind == "linear" and has_pivot:
        return "a linear axis has no 'pivot' (only a direction)"
    return ""


@dataclass(frozen=True)
class MachineTool:
    """A machine tool described by its axes (plain data; see the module docstring).

    Parameters
    ----------
    name : str
    axes : sequence of Axis
        In the order of the file: each side's axes from the bed outwards.
    gauge_point : (x, y, z)
        Where the tool holder's gauge line meets the spindle axis, machine coordinates
        at home.
    spindle_direction : (x, y, z)
        Unit vector along the spindle axis, from the tool tip towards the spindle.
    tool_length : float
        From the gauge point to the tool tip (>= 0).
    part_zero : (x, y, z)
        The part zero, machine coordinates at home.
    units : {"mm", "inch"}
        The length unit of every length.
    source : str
        Where the description comes from.
    """

    name: str
    axes: tuple
    gauge_point: tuple
    spindle_direction: tuple
    tool_length: float = 0.0
    part_zero: tuple = (0.0, 0.0, 0.0)
    units: str = "mm"
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise MachineError("machine tool 'name' must be a non-empty string")
        check_text(self.name, "machine tool 'name'")
        check_text(self.source, "machine tool 'source'")
        _choice(self.units, "units", UNITS)
        axes = tuple(self.axes) if isinstance(self.axes, (list, tuple)) else None
        if not axes or not all(isinstance(a, Axis) for a in axes):
            raise MachineError("machine tool 'axes' must be a non-empty sequence of Axis")
        object.__setattr__(self, "axes", axes)
        problem = _axes_problem(axes)
        if problem:
            raise MachineError(problem)
        object.__setattr__(self, "gauge_point", _point(self.gauge_point, "gauge_point"))
        object.__setattr__(self, "spindle_direction",
                           _direction(self.spindle_direction, "direction"))
        object.__setattr__(self, "tool_length", _tool_length(self.tool_length))
        object.__setattr__(self, "part_zero", _point(self.part_zero, "zero"))


def _tool_length(value: object) -> float:
    number = float(finite_number(value, "'length'", MAX_LENGTH))
    if number < 0:
        raise MachineError(f"'length' must be 0 or more, got {short_repr(value)}")
    return number


def _axes_problem(axes: tuple) -> str:
    if len(axes) > MAX_JOINTS:
        return f"{len(axes)} axes; at most {MAX_JOINTS} are supported"
    seen: dict[str, str] = {}
    for axis in axes:
        key = axis.name.upper()
        if key in seen:
            return (f"axis {axis.name!r}: duplicate name (axis {seen[key]!r} has it; names "
                    f"must differ in more than case)")
        seen[key] = axis.name
    return ""


# --- the file ------------------------------------------------------------------------

_TABLES = {"machine_tool": ("name", "units", "source"),
           "spindle": ("gauge_point", "direction"),
           "tool": ("length",), "part": ("zero",)}
_TOP = ("machine_tool", "axes", "spindle", "tool", "part")


def _line_of(text: str, table: str, index: "int | None", key: "str | None") -> "int | None":
    """1-based line of ``key`` in ``[table]`` (or in the ``index``-th ``[[table]]``,
    1-based); the table's header line if the key is not there; None if neither."""
    count, header, inside = 0, None, False
    head = re.compile(rf'^\[\[?\s*"?{re.escape(table)}"?\s*\]')
    for number, line in enumerate(text.split("\n"), start=1):
        stripped = line.strip()
        if stripped.startswith("["):
            inside = bool(head.match(stripped))
            if inside:
                count += 1
                inside = index is None or count == index
                header = number if inside else header
            continue
        if inside and key and re.match(rf'^\s*"?{re.escape(key)}"?\s*=', line):
            return number
    return header


class _Locator:
    """Makes the located one-line errors of one file."""

    def __init__(self, text: str, origin: str) -> None:
        self.text, self.origin = text, origin

    def fail(self, message: str, table: "str | None" = None, index: "int | None" = None,
             key: "str | None" = None, label: "str | None" = None) -> MachineError:
        line = _line_of(self.text, table, index, key) if table else None
        where = f"{self.origin}:{line}" if line else self.origin
        if label is None:
            label = f"[{table}]" if table and table != "axes" else ""
        return MachineError(f"{where}: {label + ': ' if label else ''}{message}")


def _table(data: dict, key: str, where: _Locator) -> dict:
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise where.fail(f"{key!r} must be a table ([{key}])", key, key=None)
    for name in table:
        if name not in _TABLES[key]:
            raise where.fail(f"unknown key {short_repr(name)} (expected "
                             f"{', '.join(_TABLES[key])})", key, key=name)
    for name in _TABLES[key]:
        if name not in table and key in data and name != "source":
            raise where.fail(f"missing key {name!r}", key)
    return table


def _axis(row: object, index: int, where: _Locator) -> Axis:
    if not isinstance(row, dict):
        raise where.fail("'axes' must be an array of tables ([[axes]])", "axes", index)
    name = row.get("name")
    label = f"axis {name!r}" if isinstance(name, str) and _NAME.fullmatch(name) \
        else f"axis {index}"
    for key in row:
        if key not in _AXIS_CHECKS:
            raise where.fail(f"unknown key {short_repr(key)} (expected "
                             f"{', '.join(_AXIS_CHECKS)})", "axes", index, key, label)
    for key in _AXIS_REQUIRED:
        if key not in row:
            raise where.fail(f"missing key {key!r}", "axes", index, None, label)
    for key, value in row.items():
        try:
            _AXIS_CHECKS[key](value)
        except MachineError as exc:
            raise where.fail(str(exc), "axes", index, key, label) from None
    problem = _pivot_problem(row["type"], "pivot" in row)
    if problem:
        raise where.fail(problem, "axes", index, "pivot" if "pivot" in row else "type",
                         label)
    return Axis(**row)


def loads_machine_tool(text: str, origin: str = "<string>") -> MachineTool:
    """Parse machine-tool TOML ``text``; ``origin`` names it in the error messages
    (one line naming the file, the line, the axis or table and the key)."""
    origin = str(origin)
    if not isinstance(text, str):
        raise MachineError(f"{origin}: machine-tool text must be a str, got "
                           f"{type(text).__name__}")
    data = parse_toml(text, origin, "machine-tool file")
    where = _Locator(text, origin)
    for key in data:
        if key not in _TOP:
            raise where.fail(f"unknown table {short_repr(key)} (expected "
                             f"{', '.join(_TOP)})")
    for key in ("machine_tool", "axes", "spindle"):
        if key not in data:
            raise where.fail(f"missing [{'[axes]' if key == 'axes' else key}]")
    head, spindle, tool, part = (_table(data, key, where) for key in _TABLES)
    rows = data["axes"]
    if not isinstance(rows, list) or not rows:
        raise where.fail("'axes' must be a non-empty array of tables ([[axes]])", "axes")
    axes = tuple(_axis(row, i, where) for i, row in enumerate(rows, start=1))
    problem = _axes_problem(axes)
    if problem:
        names = [a.name.upper() for a in axes]
        index = next((i for i in range(len(names)) if names[i] in names[:i]), None)
        raise where.fail(problem, "axes", None if index is None else index + 1, "name")
    given = {"machine_tool": head, "spindle": spindle, "tool": tool, "part": part}
    values = {}
    for table, keys in _TABLES.items():
        for key in (k for k in keys if k in given[table]):
            try:
                values[key] = _FIELD_CHECKS[key](given[table][key])
            except MachineError as exc:
                raise where.fail(str(exc), table, None, key) from None
    return MachineTool(name=values["name"], axes=axes, gauge_point=values["gauge_point"],
                       spindle_direction=values["direction"],
                       tool_length=values.get("length", 0.0),
                       part_zero=values.get("zero", (0.0, 0.0, 0.0)),
                       units=values["units"], source=values.get("source", ""))


def _text(value: object, key: str) -> str:
    if not isinstance(value, str):
        raise MachineError(f"{key!r} must be a string, got {short_repr(value)}")
    check_text(value, repr(key))
    if key == "name" and not value.strip():
        raise MachineError("'name' must be a non-empty string")
    return value


_FIELD_CHECKS = {
    "name": lambda v: _text(v, "name"), "source": lambda v: _text(v, "source"),
    "units": lambda v: _choice(v, "units", UNITS),
    "gauge_point": lambda v: _point(v, "gauge_point"),
    "direction": lambda v: _direction(v, "direction"),
    "length": _tool_length, "zero": lambda v: _point(v, "zero"),
}


def machine_tool_names() -> list[str]:
    """Names of the shipped machine tools, e.g. ``'table-table-ac'``."""
    return shipped_names(_FOLDER)


def load_machine_tool(name_or_path: "str | os.PathLike") -> MachineTool:
    """A shipped machine tool by name (:func:`machine_tool_names`) or a machine-tool
    file by path (a regular UTF-8 file of at most 1 MiB)."""
    if isinstance(name_or_path, os.PathLike):
        name_or_path = os.fspath(name_or_path)
    if not isinstance(name_or_path, str):
        raise MachineError(f"a machine tool is a shipped name or the path of a .toml "
                           f"file, got {type(name_or_path).__name__}")
    text = name_or_path
    if text in machine_tool_names() or not (os.path.lexists(text) or "." in text
                                            or "/" in text or os.sep in text):
        path = shipped_file(_FOLDER, text, "machine tool")
    else:
        path = Path(text)
    return loads_machine_tool(read_text(path, "machine-tool file"), str(path))


def is_machine_tool_text(text: str) -> bool:
    """True when TOML ``text`` has a ``[machine_tool]`` or ``[[axes]]`` table (a
    machine-tool file, not a DH machine file)."""
    return bool(_HEADER.search(text))


# --- the DH machine ------------------------------------------------------------------


def joint_axes(mt: MachineTool) -> tuple:
    """The axes in the order of the DH machine's joints: the table axes from the part
    to the bed, then the head axes from the bed to the spindle."""
    table = [a for a in mt.axes if a.moves == "table"]
    return tuple(reversed(table)) + tuple(a for a in mt.axes if a.moves == "head")


def axis_names(mt: MachineTool) -> tuple:
    """The axis names in the order of the DH machine's joints (:func:`joint_axes`)."""
    return tuple(a.name for a in joint_axes(mt))


def _lines(mt: MachineTool) -> list:
    """``(point, direction)`` of each joint axis in the part frame at home (a table
    axis reversed), then the tool axis through the gauge point; a linear axis on a
    parallel through the point of the next line that is not linear."""
    zero = np.array(mt.part_zero)
    tool = (np.array(mt.gauge_point) - zero, np.array(mt.spindle_direction))
    lines: list = []
    for axis in reversed(joint_axes(mt)):
        w = np.array(axis.direction) * (-1.0 if axis.moves == "table" else 1.0)
        following = lines[0][0] if lines else tool[0]
        lines.insert(0, (np.array(axis.pivot) - zero if axis.is_rotary else following, w))
    return lines + [tool]


def to_machine(mt: MachineTool) -> Machine:
    """The exact standard-DH :class:`~reconkin.Machine` of ``mt`` (module docstring):
    angles in degrees, the world frame the part zero, the tool frame the tool tip with
    z along the tool axis (tip towards spindle); ``joint_axes(mt)[i]`` is joint i + 1
    and its ``qlim`` the axis's limits."""
    if not isinstance(mt, MachineTool):
        raise MachineError(f"to_machine: expected a MachineTool, got {type(mt).__name__}")
    lines = _lines(mt)
    zero = np.array(mt.part_zero)
    tip = np.array(mt.gauge_point) - zero - mt.tool_length * np.array(mt.spindle_direction)
    size = 1.0 + mt.tool_length + max(float(np.abs(p).sum()) for p, _ in lines)
    p, z = lines[0]
    o = p - float(p @ z) * z                      # on the first axis, nearest the part zero
    x = np.array([1.0, 0, 0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0, 1.0, 0]) - z[1] * z
    x = unit(x)
    base = frame_matrix(o, x, z)
    rows = []
    for p, w in lines[1:]:
        o, x, z, row = next_frame(o, x, z, p, w, size, _ROUNDING_ANGLE)
        rows.append(row)
    s = np.array(mt.spindle_direction)
    tool = np.linalg.solve(frame_matrix(o, x, z),
                           frame_matrix(tip, unit(x - float(x @ s) * s), s))
    joints = tuple(Joint("R" if axis.is_rotary else "T", theta=_short(degrees(theta)),
                         d=_short(length(d, 1.0, size)), a=_short(length(a, 1.0, size)),
                         alpha=_short(degrees(alpha)), angle_unit="deg",
                         qlim=axis.limits and tuple(map(_short, axis.limits)),
                         name=axis.name)
                   for axis, (theta, d, a, alpha) in zip(joint_axes(mt), rows))
    base, tool = (placement(T, 1.0, size, "deg") for T in (base, tool))
    return Machine(name=mt.name, joints=joints, source=mt.source, length_unit=mt.units,
                   angle_unit="deg", base=base and _short_placement(base),
                   tool=tool and _short_placement(tool))


def _short(value: float) -> "int | float":
    """An integral float as an int (the file written reads ``170``, not ``170.0``)."""
    return int(value) if float(value).is_integer() and abs(value) < 1e15 else value


def _short_placement(p: Placement) -> Placement:
    return Placement(xyz=tuple(map(_short, p.xyz)), rpy=tuple(map(_short, p.rpy)))
