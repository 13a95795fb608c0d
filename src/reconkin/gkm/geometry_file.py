"""GKM geometry files: the fixed DH values of the CNC-R GKM's six rows, as TOML.

A :class:`~reconkin.gkm.Configuration` fixes the reconfigurable parameters of a
structure (the joint types ``R_i``/``T_i`` and the twists α_i, Filiposka, Djuric,
ElMaraghy 2014, Tables 1 and 2); a *geometry file* fixes the rest of Table 1: per
joint i the values ``theta`` (θ_DHi), ``d`` (d_DHi) and ``a`` (a_i), exactly as
:class:`~reconkin.gkm.Geometry` holds them, plus optional joint limits for either
type of joint and optional ``[base]`` and ``[tool]`` frames. Together they give every
one of the 3,072 structure codes a concrete :class:`~reconkin.Machine`
(:func:`concrete_machine`), which is what choosing a structure for a task needs.

The file format::

    name = "PA10-sized modules"          # optional
    source = "..."                       # optional
    length_unit = "mm"
    angle_unit = "deg"

    [base]                               # optional, as in machine files
    xyz = [0, 0, 0]
    rpy = [0, 0, 0]

    [tool]                               # optional
    xyz = [0, 0, 100]

    [[joints]]                           # exactly six, joint 1 first
    theta = 0
    d = 317
    a = 0
    qlim_R = [-177, 177]                 # optional: when the joint is rotational
    qlim_T = [-1500, 1500]               # optional: when it is translational (joints 1-3)

For a rotational joint θ_DHi is the offset added to the joint variable and d_DHi is
fixed; for a translational joint θ_DHi is fixed and d_DHi the offset added to the
variable. ``qlim_R`` is in ``angle_unit``, ``qlim_T`` in ``length_unit``; joints 4–6
are rotational in every structure (Table 1), so they take no ``qlim_T``.

Files are read as machine files are (:mod:`reconkin.io`): a regular UTF-8 file of at
most 1 MiB, nothing evaluated; every error is one line naming the file, the line and
the key.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import MachineError
from ..io import (parse_document, parse_placement, placement_lines, read_text,
                  shipped_file, shipped_names)
from ..support.toml_text import toml_list, toml_value
from ..machine import Machine
from ..model import (MAX_ANGLE, MAX_LENGTH, Placement, finite_number, check_qlim,
                     check_text, short_repr)
from .configurations import N_JOINTS, TYPE_CHOICES, Configuration, Geometry, specialise

__all__ = ["GKMGeometry", "load_geometry", "loads_geometry", "save_geometry",
           "dumps_geometry", "concrete_machine", "builtin_geometries",
           "builtin_geometry_path"]

_TOP_REQUIRED = ("length_unit", "angle_unit", "joints")
_TOP_KEYS = ("name", "source", "length_unit", "angle_unit", "base", "tool", "joints")
_JOINT_KEYS = ("theta", "d", "a")
_JOINT_OPTIONAL = ("qlim_R", "qlim_T")


def _limits(values, kind: str, angle_unit: str, length_unit: str, what: str):
    """Six ``(lo, hi)`` or None, checked by :func:`reconkin.model.check_qlim`."""
    if values is None:
        return (None,) * N_JOINTS
    values = tuple(values)
    if len(values) != N_JOINTS:
        raise MachineError(f"{what} needs {N_JOINTS} entries (a [lo, hi] or None per "
                           f"joint), got {len(values)}")
    out = []
    for i, v in enumerate(values, start=1):
        if v is None:
            out.append(None)
            continue
        if kind not in TYPE_CHOICES[i - 1]:
            raise MachineError(f"joint {i}: {what} given, but joint {i} is rotational in "
                               f"every structure (Table 1)")
        try:
            out.append(check_qlim(v, kind, angle_unit, length_unit))
        except MachineError as exc:
            raise MachineError(f"joint {i}: {what}: {exc}") from None
    return tuple(out)


@dataclass(frozen=True)
class GKMGeometry:
    """The contents of a GKM geometry file: a :class:`~reconkin.gkm.Geometry` (the
    θ_DHi, d_DHi, a_i of Table 1), joint limits per joint type, base and tool frames.

    Parameters
    ----------
    geometry : Geometry
        The six rows and the units; every value finite (|d|, |a| within
        :data:`~reconkin.model.MAX_LENGTH`, |θ| within :data:`~reconkin.model.MAX_ANGLE`).
    qlim_R : sequence of 6 ``(lo, hi)`` or None, optional
        Limits of joint i when it is rotational, in ``geometry.angle_unit``.
    qlim_T : sequence of 6 ``(lo, hi)`` or None, optional
        Limits of joint i when it is translational, in ``geometry.length_unit``;
        joints 4–6 must have None (they are rotational in every structure, Table 1).
    base, tool : Placement, optional
        As for a :class:`~reconkin.Machine`.
    name, source : str
        Labels; ``name`` becomes part of the name of each concrete machine.

    Raises
    ------
    MachineError
        A value is not finite or out of range, or a limit has lo > hi.

    Examples
    --------
    >>> g = GKMGeometry(Geometry((0,) * 6, (317, 0, 0, 480, 0, 70), (0, 450, 0, 0, 0, 0)),
    ...                 qlim_T=((0, 500), None, None, None, None, None))
    >>> g.qlim("T", 1), g.qlim("R", 1)
    ((0, 500), None)
    """

    geometry: Geometry
    qlim_R: tuple = (None,) * N_JOINTS
    qlim_T: tuple = (None,) * N_JOINTS
    base: "Placement | None" = None
    tool: "Placement | None" = None
    name: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        g = self.geometry
        if not isinstance(g, Geometry):
            raise MachineError(f"GKMGeometry: 'geometry' must be a gkm.Geometry, got "
                               f"{type(g).__name__}")
        check_text(g.length_unit, "'length_unit'")
        unit = f" {g.length_unit}" if g.length_unit.strip() else ""
        for i in range(N_JOINTS):
            finite_number(g.theta[i], f"joint {i + 1}: 'theta'", MAX_ANGLE,
                           f" {g.angle_unit}")
            finite_number(g.d[i], f"joint {i + 1}: 'd'", MAX_LENGTH, unit)
            finite_number(g.a[i], f"joint {i + 1}: 'a'", MAX_LENGTH, unit)
        for key, kind in (("qlim_R", "R"), ("qlim_T", "T")):
            object.__setattr__(self, key, _limits(getattr(self, key), kind, g.angle_unit,
                                                  g.length_unit, f"'{key}'"))
        for key in ("base", "tool"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, Placement):
                raise MachineError(f"GKMGeometry: {key!r} must be a Placement or None, "
                                   f"got {type(value).__name__}")
        check_text(self.name, "'name'")
        check_text(self.source, "'source'")

    def qlim(self, kind: str, joint: int) -> "tuple | None":
        """The limits of ``joint`` (1-based) when it is of type ``kind`` ("R"/"T")."""
        return (self.qlim_R if kind == "R" else self.qlim_T)[joint - 1]


def concrete_machine(config: "Configuration | str", geometry: "GKMGeometry | str | os.PathLike",
                     name: str | None = None) -> Machine:
    """The concrete machine of a structure code under a geometry file.

    The joint types and twists come from the code (Tables 1 and 2), θ_DHi, d_DHi, a_i
    from the geometry (:func:`reconkin.gkm.specialise`); each joint gets the limits
    of its type (``qlim_R`` for an R joint, ``qlim_T`` for a T joint), and the
    machine the geometry's ``[base]`` and ``[tool]`` frames.

    Parameters
    ----------
    config : Configuration or str
        A structure or its code, e.g. ``"R-90.R0.R90.R-90.R90.R0"``.
    geometry : GKMGeometry, or the path of a geometry file
    name : str, optional
        Default ``"GKM <code>"``, followed by `` (<geometry name>)`` when it has one.

    Examples
    --------
    >>> g = load_geometry(builtin_geometry_path("pa10-modules"))
    >>> m = concrete_machine("T90.T90.T0.R-90.R90.R0", g)
    >>> m.types, m.joints[0].qlim == g.qlim("T", 1), m.joints[3].qlim == g.qlim("R", 4)
    ('TTTRRR', True, True)
    """
    if not isinstance(geometry, GKMGeometry):
        geometry = load_geometry(geometry)
    if isinstance(config, str):
        config = Configuration.from_code(config)
    if name is None:
        name = f"GKM {config.code}" + (f" ({geometry.name})" if geometry.name.strip()
                                       else "")
    m = specialise(config, geometry.geometry, name=name)
    joints = tuple(replace(j, qlim=geometry.qlim(j.type, i))
                   for i, j in enumerate(m.joints, start=1))
    source = "CNC-R GKM" + (f"; geometry: {geometry.source}" if geometry.source.strip()
                            else "")
    return Machine(m.name, joints, source=source, length_unit=m.length_unit,
                   angle_unit=m.angle_unit, base=geometry.base, tool=geometry.tool)


# --- the file ------------------------------------------------------------------------

def builtin_geometries() -> list[str]:
    """Names of the geometry files shipped with reconkin, e.g. ``['pa10-modules']``."""
    return shipped_names("geometries")


def builtin_geometry_path(name: str) -> Path:
    """Path of the shipped geometry file ``name`` (without ``.toml``)."""
    return shipped_file("geometries", name, "geometry")


def load_geometry(path: "str | os.PathLike") -> GKMGeometry:
    """Read a GKM geometry file (the format of :mod:`reconkin.gkm.geometry_file`).

    A shipped name (:func:`builtin_geometries`) is accepted too.

    Raises
    ------
    MachineError
        Missing, special or oversized file, bad TOML, an unknown or missing key, a
        missing joint, a value that is not a finite number, limits with lo > hi: one
        line ``file:line: ...`` naming the key.

    Examples
    --------
    >>> g = load_geometry("pa10-modules")
    >>> g.geometry.d, g.geometry.a
    ((317, 0, 0, 480, 0, 70), (0, 450, 0, 0, 0, 0))
    """
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str):
        raise MachineError(f"a geometry file is a path (a str or a path), got "
                           f"{type(path).__name__}")
    if path in builtin_geometries():
        path = str(builtin_geometry_path(path))
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise MachineError(f"{path}: no such file") from None
    except OSError as exc:
        raise MachineError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except ValueError:
        raise MachineError(f"{short_repr(path)}: cannot read: a file name cannot hold "
                           f"a NUL character") from None
    return loads_geometry(read_text(Path(path), "geometry file"), origin=path)


def loads_geometry(text: str, origin: str = "<string>") -> GKMGeometry:
    """Parse geometry-file TOML ``text``; ``origin`` names it in error messages."""
    if not isinstance(text, str):
        raise MachineError(f"{origin}: geometry-file text must be a str, got "
                           f"{type(text).__name__}")
    data, fail = parse_document(text, origin, "geometry file", _TOP_KEYS, _TOP_REQUIRED)
    angle_unit, length_unit = data["angle_unit"], data["length_unit"]
    rows = data["joints"]
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise fail("'joints' must be an array of tables ([[joints]])", key="joints")
    if len(rows) < N_JOINTS:
        raise fail(f"joint {len(rows) + 1} is missing: the CNC-R GKM has {N_JOINTS} "
                   f"joints, the file has {len(rows)} [[joints]] tables",
                   joint=len(rows) or None, key="joints" if not rows else None)
    if len(rows) > N_JOINTS:
        raise fail(f"{len(rows)} [[joints]] tables: the CNC-R GKM has {N_JOINTS} joints",
                   joint=N_JOINTS + 1)
    lunit = f" {length_unit}" if length_unit.strip() else ""
    cols: dict[str, list] = {k: [] for k in _JOINT_KEYS + _JOINT_OPTIONAL}
    for i, row in enumerate(rows, start=1):
        for key in row:
            if key not in _JOINT_KEYS + _JOINT_OPTIONAL:
                raise fail(f"unknown key {short_repr(key)} (expected "
                           f"{', '.join(_JOINT_KEYS + _JOINT_OPTIONAL)})", i, key)
        for key in _JOINT_KEYS:
            if key not in row:
                raise fail(f"missing key {key!r}", i)
            bound, unit = ((MAX_ANGLE, f" {angle_unit}") if key == "theta"
                           else (MAX_LENGTH, lunit))
            try:
                finite_number(row[key], repr(key), bound, unit)
            except MachineError as exc:
                raise fail(str(exc), i, key) from None
            cols[key].append(row[key])
        for key, kind in (("qlim_R", "R"), ("qlim_T", "T")):
            value = row.get(key)
            if value is not None:
                if kind not in TYPE_CHOICES[i - 1]:
                    raise fail(f"{key!r}: joint {i} is rotational in every structure "
                               f"(Table 1); remove {key!r}", i, key)
                try:
                    value = check_qlim(value, kind, angle_unit, length_unit)
                except MachineError as exc:
                    raise fail(str(exc).replace("'qlim'", repr(key)), i, key) from None
            cols[key].append(value)
    placements = {which: parse_placement(data[which], which, fail, length_unit, angle_unit)
                  for which in ("base", "tool") if which in data}
    try:
        geometry = Geometry(tuple(cols["theta"]), tuple(cols["d"]), tuple(cols["a"]),
                            angle_unit=angle_unit, length_unit=length_unit)
        return GKMGeometry(geometry, tuple(cols["qlim_R"]), tuple(cols["qlim_T"]),
                           placements.get("base"), placements.get("tool"),
                           data.get("name", ""), data.get("source", ""))
    except MachineError as exc:                  # e.g. a lone surrogate in a label
        raise MachineError(f"{origin}: {exc}") from None


def dumps_geometry(geometry: GKMGeometry) -> str:
    """The geometry as geometry-file TOML; ``loads_geometry(dumps_geometry(g)) == g``.

    Examples
    --------
    >>> g = load_geometry("pa10-modules")
    >>> loads_geometry(dumps_geometry(g)) == g
    True
    """
    if not isinstance(geometry, GKMGeometry):
        raise MachineError(f"dumps_geometry: expected a GKMGeometry, got "
                           f"{type(geometry).__name__}")
    g = geometry.geometry
    lines = []
    for key, value in (("name", geometry.name), ("source", geometry.source)):
        if value:
            lines.append(f"{key} = {toml_value(value)}")
    lines += [f"length_unit = {toml_value(g.length_unit)}",
              f"angle_unit = {toml_value(g.angle_unit)}"]
    lines += placement_lines(geometry.base, geometry.tool)
    for i in range(N_JOINTS):
        lines += ["", "[[joints]]"]
        lines += [f"{key} = {toml_value(getattr(g, key)[i])}" for key in _JOINT_KEYS]
        for key in _JOINT_OPTIONAL:
            lim = getattr(geometry, key)[i]
            if lim is not None:
                lines.append(f"{key} = {toml_list(lim)}")
    return "\n".join(lines) + "\n"


def save_geometry(geometry: GKMGeometry, path: "str | os.PathLike") -> None:
    """Write ``geometry`` to ``path`` atomically; :func:`load_geometry` reads back the
    same value exactly."""
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str):
        raise MachineError(f"save_geometry: the path must be a str or a path, got "
                           f"{type(path).__name__}")
    text = dumps_geometry(geometry)
    from ..support.files import atomic_write_text
    atomic_write_text(path, text)
