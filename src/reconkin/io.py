"""Machine files: load and save the TOML format of DESIGN.md.

A file names the machine, its source, its units, and one ``[[joints]]`` table per
joint with exactly the keys ``type``, ``theta``, ``d``, ``a``, ``alpha``. Every
error names the file, the line where it can be found, and the key or joint.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from importlib import resources
from pathlib import Path

from .errors import MachineError
from .model import ANGLE_UNITS, JOINT_TYPES, Joint, Machine

__all__ = ["load", "loads", "save", "dumps", "builtin_names", "builtin_path"]

_TOP_REQUIRED = ("name", "length_unit", "angle_unit", "joints")
_TOP_KEYS = ("name", "source", "length_unit", "angle_unit", "joints")
_JOINT_KEYS = ("type", "theta", "d", "a", "alpha")


def builtin_names() -> list[str]:
    """Names of the built-in machines, e.g. ``['cnc-fig1b', 'pa10-6c']``."""
    folder = resources.files("reconkin") / "machines"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str) -> Path:
    """Path of the built-in machine file ``name`` (without ``.toml``)."""
    if name not in builtin_names():
        raise MachineError(f"unknown built-in machine {name!r}: "
                           f"built-ins are {', '.join(builtin_names())}")
    return Path(str(resources.files("reconkin") / "machines" / f"{name}.toml"))


def load(name_or_path: str | os.PathLike) -> Machine:
    """Load a machine: a built-in name (``"pa10-6c"``) or the path of a TOML file.

    Raises
    ------
    MachineError
        Unknown name, missing or unreadable file, bad TOML, bad keys or values;
        the message names the file, line and key.

    Examples
    --------
    >>> load("cnc-fig1b").types
    'TTTRRR'
    """
    text = str(name_or_path)
    if text in builtin_names():
        path = builtin_path(text)
    else:
        path = Path(text)
        if not path.exists():
            if path.suffix or os.sep in text or "/" in text:
                raise MachineError(f"{text}: no such file")
            raise MachineError(f"unknown machine {text!r}: built-ins are "
                               f"{', '.join(builtin_names())}, or give a path to a .toml file")
    try:
        content = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise MachineError(f"{path}: cannot read: {reason}") from None
    return loads(content, origin=str(path))


def _line_of(text: str, joint: int | None, key: str | None) -> int | None:
    """1-based line of ``key`` (in the ``joint``-th ``[[joints]]`` table, 1-based,
    or at top level when ``joint`` is None); the table's header line if the key is
    absent there; None if not found."""
    count, header = 0, None
    in_target = joint is None
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("["):
            in_target = False
            if re.match(r"^\[\[\s*joints\s*\]\]", stripped):
                count += 1
                if joint == count:
                    in_target, header = True, number
            continue
        if in_target and key and re.match(rf"^\s*\"?{re.escape(key)}\"?\s*=", line):
            return number
    return header


def loads(text: str, origin: str = "<string>") -> Machine:
    """Parse machine-file TOML ``text``; ``origin`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MachineError(f"{origin}: TOML syntax error: {exc}") from None

    def fail(message: str, joint: int | None = None, key: str | None = None) -> MachineError:
        line = _line_of(text, joint, key)
        where = f"{origin}:{line}" if line else origin
        prefix = f"joint {joint}: " if joint is not None else ""
        return MachineError(f"{where}: {prefix}{message}")

    for key in data:
        if key not in _TOP_KEYS:
            raise fail(f"unknown key {key!r} (expected {', '.join(_TOP_KEYS)})", key=key)
    for key in _TOP_REQUIRED:
        if key not in data:
            raise fail(f"missing key {key!r}")
    for key in ("name", "source", "length_unit", "angle_unit"):
        if key in data and not isinstance(data[key], str):
            raise fail(f"{key!r} must be a string, got {data[key]!r}", key=key)
    if data["angle_unit"] not in ANGLE_UNITS:
        raise fail(f"'angle_unit' must be 'deg' or 'rad', got {data['angle_unit']!r}",
                   key="angle_unit")
    rows = data["joints"]
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise fail("'joints' must be an array of tables ([[joints]])", key="joints")
    if not rows:
        raise fail("no joints: add one [[joints]] table per joint")
    if not data["name"].strip():
        raise fail("'name' must be a non-empty string", key="name")
    joints = [_joint(row, i, data["angle_unit"], fail) for i, row in enumerate(rows, 1)]
    return Machine(name=data["name"], joints=tuple(joints), source=data.get("source", ""),
                   length_unit=data["length_unit"], angle_unit=data["angle_unit"])


def _joint(row: dict, i: int, angle_unit: str, fail) -> Joint:
    """One ``[[joints]]`` table as a Joint; ``fail`` builds a located MachineError."""
    for key in row:
        if key not in _JOINT_KEYS:
            raise fail(f"unknown key {key!r} (expected {', '.join(_JOINT_KEYS)})", i, key)
    for key in _JOINT_KEYS:
        if key not in row:
            raise fail(f"missing key {key!r}", i)
    if row["type"] not in JOINT_TYPES:
        raise fail(f"'type' must be 'R' or 'T', got {row['type']!r}", i, "type")
    for key in _JOINT_KEYS[1:]:
        value = row[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail(f"{key!r} must be a number, got {value!r}", i, key)
        if not math.isfinite(value):
            raise fail(f"{key!r} must be finite, got {value!r}", i, key)
    return Joint(row["type"], row["theta"], row["d"], row["a"], row["alpha"], angle_unit)


def _toml_value(value) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, bool):  # pragma: no cover - refused by Joint
        raise MachineError(f"cannot write {value!r}")
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def dumps(machine: Machine) -> str:
    """The machine as machine-file TOML; ``loads(dumps(m)) == m`` exactly.

    Examples
    --------
    >>> m = load("pa10-6c")
    >>> loads(dumps(m)) == m
    True
    """
    lines = [f"{key} = {_toml_value(getattr(machine, key))}"
             for key in ("name", "source", "length_unit", "angle_unit")]
    for joint in machine.joints:
        lines += ["", "[[joints]]"]
        lines += [f"{key} = {_toml_value(getattr(joint, key))}" for key in _JOINT_KEYS]
    return "\n".join(lines) + "\n"


def save(machine: Machine, path: str | os.PathLike) -> None:
    """Write ``machine`` to ``path`` as TOML, atomically (a temporary file, then a
    rename), so that a failure never leaves a half-written file; a symbolic link is
    kept and its target replaced (see :mod:`reconkin.files`)."""
    from .files import atomic_write_text
    atomic_write_text(path, dumps(machine))
