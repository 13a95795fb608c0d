"""Machine files: load and save the TOML format described in the README.

A file names the machine, its source, its units, and one ``[[joints]]`` table per
joint with the keys ``type``, ``theta``, ``d``, ``a``, ``alpha`` and optionally
``qlim = [lo, hi]`` and ``name = "C"`` (the axis name every output uses; see
:attr:`reconkin.model.Joint.name`); optional ``[base]`` and ``[tool]`` tables hold ``xyz`` and
``rpy`` (see :class:`reconkin.model.Placement`). Every error names the file, the
line where it can be found, and the key or joint.

Files from strangers are safe to load: only a regular file of at most
:data:`MAX_FILE_BYTES` (1 MiB) in UTF-8 is read (a FIFO, a device, a socket or a
directory is refused without being opened for reading, so nothing blocks), TOML
nested too deeply is refused, and the values must lie within the limits of
:mod:`reconkin.model` (:data:`~reconkin.model.MAX_JOINTS` joints,
|d|, |a| ≤ :data:`~reconkin.model.MAX_LENGTH`, |θ|, |α| ≤
:data:`~reconkin.model.MAX_ANGLE`). Nothing from a file is ever evaluated.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Callable, Sequence


from .errors import MachineError
from .support.reading import (MAX_FILE_BYTES, parse_toml, read_text, shipped_file,
                              shipped_names)
from .joint_types import joint_type
from .machine import Machine
from .machining.machine_tool import (is_machine_tool_text, loads_machine_tool,
                                     machine_tool_names, to_machine)
from .support.toml_text import toml_list, toml_value
from .model import (ANGLE_UNITS, CONVENTIONS, MAX_ANGLE, MAX_JOINTS, MAX_LENGTH, Joint,
                    Placement, finite_number, joint_name_problem, number_list, check_qlim,
                    short_repr)

__all__ = ["load", "loads", "save", "dumps", "builtin_names", "builtin_path",
           "MAX_FILE_BYTES", "read_text", "StructureName", "is_structure_code"]

_TOP_REQUIRED = ("name", "length_unit", "angle_unit", "joints")
_TOP_KEYS = ("name", "source", "length_unit", "angle_unit", "convention", "base", "tool",
             "joints")
_JOINT_KEYS = ("type", "theta", "d", "a", "alpha")
_JOINT_OPTIONAL = ("qlim", "name")
_PLACEMENT_KEYS = ("xyz", "rpy")


def builtin_names() -> list[str]:
    """Names of the built-in machines, e.g. ``['cnc-fig1b', 'pa10-6c']``."""
    return shipped_names("machines")


def builtin_path(name: str) -> Path:
    """Path of the built-in machine file ``name`` (without ``.toml``)."""
    return shipped_file("machines", name, "machine")


def load(name_or_path: str | os.PathLike) -> Machine:
    """Load a machine: a built-in name (``"pa10-6c"``), a shipped machine tool
    (``"table-table-ac"``) or the path of a TOML file: a machine file, or a machine-tool
    file (its exact DH equivalent, :mod:`reconkin.machining.machine_tool`).

    Only a regular file is read, of at most :data:`MAX_FILE_BYTES` bytes (1 MiB), in
    UTF-8; anything else (a FIFO, a device, a socket, a directory) is refused before
    it is opened for reading, so that loading never blocks.

    Raises
    ------
    MachineError
        Unknown name, missing, unreadable, special or oversized file, bad TOML, bad
        keys or values; the message names the file, line and key.

    Examples
    --------
    >>> load("cnc-fig1b").types
    'TTTRRR'
    """
    if isinstance(name_or_path, os.PathLike):
        name_or_path = os.fspath(name_or_path)
    if not isinstance(name_or_path, str):
        raise MachineError(f"a machine is a built-in name or the path of a .toml file "
                           f"(a str or a path), got {type(name_or_path).__name__}")
    if isinstance(name_or_path, StructureName):
        return name_or_path.machine
    text = name_or_path
    if text in builtin_names():
        path = builtin_path(text)
    elif text in machine_tool_names():
        path = shipped_file("machine_tools", text, "machine tool")
    else:
        path = Path(text)
        try:
            os.stat(path)
        except (FileNotFoundError, NotADirectoryError):
            if _STRUCTURE_CODE.match(text):
                raise MachineError(
                    f"{text} is a structure code of the CNC-R GKM, which has no lengths: "
                    f"give a geometry file with --geometry G.toml (or a shipped geometry, "
                    f"e.g. pa10-modules; in Python reconkin.gkm.concrete_machine), or "
                    f"work with symbolic lengths: 'reconkin singularities {text} "
                    f"--geometry symbolic --keep Ks,Kc'") from None
            if path.suffix or os.sep in text or "/" in text:
                raise MachineError(f"{text}: no such file") from None
            raise MachineError(f"unknown machine {text!r}: built-ins are "
                               f"{', '.join(builtin_names())}; machine tools "
                               f"{', '.join(machine_tool_names())}; or give a path to a "
                               f".toml file") from None
        except OSError as exc:       # a name too long, a loop of links, no permission
            raise MachineError(f"{text}: cannot read: {exc.strerror or exc}") from None
        except ValueError:           # a NUL character
            raise MachineError(f"{short_repr(text)}: cannot read: a file name cannot hold "
                               f"a NUL character") from None
    return loads(read_text(path), origin=str(path))


#: What a structure code of the CNC-R GKM looks like (``R-90.R0.R90.R-90.R90.R0``); the
#: code itself is checked by :meth:`reconkin.gkm.Configuration.from_code`.
_STRUCTURE_CODE = re.compile(r"^[RT]-?[0-9]+(\.[RT]-?[0-9]+)+$")


class StructureName(str):
    """A structure code given where a machine is expected (the command line's MACHINE),
    with the machine it stands for: :func:`load` returns :attr:`machine`."""

    machine: Machine

    def __new__(cls, code: str, machine: Machine) -> "StructureName":
        self = super().__new__(cls, code)
        self.machine = machine
        return self


def is_structure_code(text: object) -> bool:
    """True when ``text`` looks like a structure code and names neither a built-in
    machine nor an existing file."""
    return (isinstance(text, str) and bool(_STRUCTURE_CODE.match(text))
            and text not in builtin_names() and not os.path.lexists(text))


def _line_of(text: str, joint: int | None, key: str | None,
             table: str | None = None) -> int | None:
    """1-based line of ``key`` (in the ``joint``-th ``[[joints]]`` table, 1-based,
    in the ``[table]`` table (``"base"``, ``"tool"``), or at top level when both are
    None); the table's header line if the key is absent there (for an inline table
    ``tool = {...}``, its line); None if not found."""
    count, header = 0, None
    in_target = joint is None and table is None
    for number, line in enumerate(text.split("\n"), start=1):    # TOML newlines only
        stripped = line.strip()
        if stripped.startswith("["):
            in_target = False
            if re.match(r"^\[\[\s*joints\s*\]\]", stripped):
                count += 1
                if joint == count:
                    in_target, header = True, number
            elif table is not None and re.match(rf"^\[\s*\"?{re.escape(table)}\"?\s*\]",
                                                stripped):
                in_target, header = True, number
            continue
        if in_target and key and re.match(rf"^\s*\"?{re.escape(key)}\"?\s*=", line):
            return number
    if header is None and table is not None:
        return _line_of(text, None, table)
    return header


def parse_document(text: str, origin: str, what: str, top_keys: Sequence[str],
                   required: Sequence[str]) -> tuple[dict, Callable[..., MachineError]]:
    """Read the TOML of a reconkin file (a machine file, a geometry file) and check what
    every such file shares: its top-level keys, the text fields, ``angle_unit``.

    Returns ``(data, fail)``: the parsed table, and ``fail(message, joint=None,
    key=None, table=None)``, which makes the one-line MachineError naming
    ``origin:line`` (of ``key`` in the ``joint``-th ``[[joints]]`` or in ``[table]``).
    Syntax errors, nesting thousands deep and integers of thousands of digits are
    one line too.
    """
    data = parse_toml(text, origin, what)

    def fail(message: str, joint: int | None = None, key: str | None = None,
             table: str | None = None) -> MachineError:
        line = _line_of(text, joint, key, table)
        where = f"{origin}:{line}" if line else origin
        prefix = (f"joint {joint}: " if joint is not None
                  else f"[{table}]: " if table is not None else "")
        return MachineError(f"{where}: {prefix}{message}")

    for key in data:
        if key not in top_keys:
            raise fail(f"unknown key {short_repr(key)} (expected {', '.join(top_keys)})",
                       key=key)
    for key in required:
        if key not in data:
            raise fail(f"missing key {key!r}")
    for key in ("name", "source", "length_unit", "angle_unit"):
        if key in data and not isinstance(data[key], str):
            raise fail(f"{key!r} must be a string, got {short_repr(data[key])}", key=key)
    if "angle_unit" in data and data["angle_unit"] not in ANGLE_UNITS:
        raise fail(f"'angle_unit' must be 'deg' or 'rad', got "
                   f"{short_repr(data['angle_unit'])}", key="angle_unit")
    return data, fail


def loads(text: str, origin: str = "<string>") -> Machine:
    """Parse machine-file TOML ``text`` (or machine-tool TOML, converted to its DH
    equivalent); ``origin`` names it in error messages."""
    if not isinstance(origin, str):
        origin = str(origin)
    if not isinstance(text, str):
        raise MachineError(f"{origin}: machine-file text must be a str, got "
                           f"{type(text).__name__}")
    if is_machine_tool_text(text):      # a machine tool described by its axes
        return to_machine(loads_machine_tool(text, origin))
    data, fail = parse_document(text, origin, "machine file", _TOP_KEYS, _TOP_REQUIRED)
    rows = data["joints"]
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise fail("'joints' must be an array of tables ([[joints]])", key="joints")
    if not rows:
        raise fail("no joints: add one [[joints]] table per joint")
    if len(rows) > MAX_JOINTS:
        raise fail(f"{len(rows)} joints; at most {MAX_JOINTS} are supported")
    if not data["name"].strip():
        raise fail("'name' must be a non-empty string", key="name")
    joints = [_joint(row, i, data["angle_unit"], fail, data["length_unit"])
              for i, row in enumerate(rows, 1)]
    problem = joint_name_problem([j.name for j in joints])
    if problem is not None:
        raise fail(problem[1], problem[0], "name")
    base, tool = (parse_placement(data[key], key, fail, data["length_unit"],
                             data["angle_unit"]) if key in data else None
                  for key in ("base", "tool"))
    convention = data.get("convention", "standard")
    if convention not in CONVENTIONS:
        raise fail(f"'convention' must be 'standard' or 'modified', got "
                   f"{short_repr(convention)}", key="convention")
    if convention == "modified":
        return Machine.from_modified(data["name"], joints, source=data.get("source", ""),
                                     length_unit=data["length_unit"],
                                     angle_unit=data["angle_unit"], base=base, tool=tool)
    return Machine(name=data["name"], joints=tuple(joints), source=data.get("source", ""),
                   length_unit=data["length_unit"], angle_unit=data["angle_unit"],
                   base=base, tool=tool)


def parse_placement(table: object, which: str, fail, length_unit: str,
                    angle_unit: str) -> Placement:
    """A ``[base]`` or ``[tool]`` table as a Placement; both keys optional (0, 0, 0)."""
    if not isinstance(table, dict):
        raise fail(f"{which!r} must be a table ([{which}]) with keys xyz and rpy, got "
                   f"{short_repr(table)}", key=which)
    for key in table:
        if key not in _PLACEMENT_KEYS:
            raise fail(f"unknown key {short_repr(key)} (expected "
                       f"{', '.join(_PLACEMENT_KEYS)})", key=key, table=which)
    values = {}
    for key, bound, unit in (("xyz", MAX_LENGTH, length_unit), ("rpy", MAX_ANGLE,
                                                                angle_unit)):
        if key in table:
            try:
                values[key] = number_list(table[key], repr(key), 3, bound,
                                           f" {unit}" if unit.strip() else "")
            except MachineError as exc:
                raise fail(str(exc), key=key, table=which) from None
    return Placement(**values)


def _joint(row: dict, i: int, angle_unit: str, fail, length_unit: str = "") -> Joint:
    """One ``[[joints]]`` table as a Joint; ``fail`` builds a located MachineError."""
    for key in row:
        if key not in _JOINT_KEYS + _JOINT_OPTIONAL:
            raise fail(f"unknown key {short_repr(key)} (expected "
                       f"{', '.join(_JOINT_KEYS + _JOINT_OPTIONAL)})", i, key)
    for key in _JOINT_KEYS:
        if key not in row:
            raise fail(f"missing key {key!r}", i)
    try:
        joint_type(row["type"], "'type'")
    except MachineError as exc:
        raise fail(str(exc), i, "type") from None
    for key in _JOINT_KEYS[1:]:
        bound, unit = ((MAX_ANGLE, f" {angle_unit}") if key in ("theta", "alpha")
                       else (MAX_LENGTH, f" {length_unit}" if length_unit.strip() else ""))
        try:
            finite_number(row[key], repr(key), bound, unit)
        except MachineError as exc:
            raise fail(str(exc), i, key) from None
    qlim = None
    if "qlim" in row:
        try:
            qlim = check_qlim(row["qlim"], row["type"], angle_unit, length_unit)
        except MachineError as exc:
            raise fail(str(exc), i, "qlim") from None
    if row.get("name") == "":
        raise fail(f"'name' is empty: leave it out for the default name q{i}", i, "name")
    return Joint(row["type"], row["theta"], row["d"], row["a"], row["alpha"], angle_unit,
                 qlim=qlim, name=row.get("name", ""))


def placement_lines(base: Placement | None, tool: Placement | None) -> list[str]:
    """The ``[base]`` and ``[tool]`` tables (those that are not None) as TOML lines."""
    lines: list[str] = []
    for key, placement in (("base", base), ("tool", tool)):
        if placement is not None:
            lines += ["", f"[{key}]"]
            lines += [f"{k} = {toml_list(getattr(placement, k))}" for k in _PLACEMENT_KEYS]
    return lines


def dumps(machine: Machine) -> str:
    """The machine as machine-file TOML; ``loads(dumps(m)) == m`` exactly.

    Examples
    --------
    >>> m = load("pa10-6c")
    >>> loads(dumps(m)) == m
    True
    """
    if not isinstance(machine, Machine):
        raise MachineError(f"dumps: expected a Machine, got {type(machine).__name__}")
    lines = [f"{key} = {toml_value(getattr(machine, key))}"
             for key in ("name", "source", "length_unit", "angle_unit")]
    rows, base = machine.joints, machine.base
    if machine.modified is not None:               # the table as written
        lines.append('convention = "modified"')
        rows, base = machine.modified.joints, machine.modified.base
    lines += placement_lines(base, machine.tool)
    for joint in rows:
        lines += ["", "[[joints]]"]
        lines += [f"{key} = {toml_value(getattr(joint, key))}" for key in _JOINT_KEYS]
        if joint.qlim is not None:
            lines.append(f"qlim = {toml_list(joint.qlim)}")
        if joint.name:
            lines.append(f"name = {toml_value(joint.name)}")
    return "\n".join(lines) + "\n"


def save(machine: Machine, path: str | os.PathLike) -> None:
    """Write ``machine`` to ``path`` as TOML, atomically (a temporary file, then a
    rename), so that a failure never leaves a half-written file; a symbolic link is
    kept and its target replaced (see :mod:`reconkin.support.files`).

    The file holds exactly what :func:`load` reads back: strings are written with
    TOML escapes (control characters, quotes, backslashes), numbers with ``repr``.
    """
    if not isinstance(machine, Machine):
        raise MachineError(f"save: expected a Machine, got {type(machine).__name__}")
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str):
        raise MachineError(f"save: the path must be a str or a path, got "
                           f"{type(path).__name__}")
    text = dumps(machine)
    from .support.files import atomic_write_text
    atomic_write_text(path, text)
