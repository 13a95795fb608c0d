"""A machine tool as it stands, from its axes (not the DH chain): the bed fixed, the
table (with the part zero) and the head (with the spindle and the tool) placed by the
axis values, each axis moving what its description says it moves.

:func:`machine_tool_scene` gives the geometry in machine coordinates (plain arrays);
:func:`reconkin.pictures.machine_tool.draw_machine_tool` draws it, and
:func:`save_machine_tool_picture` writes the picture atomically.

Each side is a product of exponentials: the axes of a side from the bed outwards,
each a rotation about its line (``pivot``, ``direction``) or a translation along
``direction`` as it is at home, ``T = M₁(q₁) · M₂(q₂) · …``. The tool tip relative to
the part, ``T_table⁻¹ · T_head · tip``, is what the DH machine of
:func:`~reconkin.machining.machine_tool.to_machine` gives at the same axis values.

Examples
--------
>>> import numpy as np
>>> from reconkin.machining.machine_tool import load_machine_tool, to_machine
>>> mt = load_machine_tool("table-head-bc")
>>> q = np.array([0.3, 10.0, -20.0, -100.0, 0.4])          # C, X, Y, Z, B
>>> s = machine_tool_scene(mt, q)
>>> tip_in_part = np.linalg.solve(s.part, np.append(s.tip, 1.0))[:3]
>>> bool(np.allclose(tip_in_part, to_machine(mt).fkine(q)[:3, 3]))
True
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..errors import MachineError
from .machine_tool import MachineTool, joint_axes

__all__ = ["MachineToolScene", "axis_motion", "machine_tool_scene",
           "save_machine_tool_picture"]


@dataclass(frozen=True)
class MachineToolScene:
    """A machine tool at some axis values, in machine coordinates.

    Attributes
    ----------
    name, unit : str
        The machine's name and length unit.
    part : ndarray (4, 4)
        The part zero's frame (axes parallel to the machine's at home).
    table : ndarray (4, 3)
        The corners of the table's face.
    table_links, head_links : ndarray (k, 3)
        The table's and the head's members as polylines: from the bed through the
        pivot of each rotary axis of that side to the table's centre or the gauge
        point.
    rotary : tuple of (str, ndarray (3,), ndarray (3,))
        Each rotary axis: its name, a point on it and its direction, as placed.
    gauge, spindle, tip : ndarray (3,)
        The gauge point, the spindle axis (tip towards spindle), the tool tip.
    size : float
        A length for the glyphs: the machine's extent at home.
    """

    name: str
    unit: str
    part: np.ndarray
    table: np.ndarray
    table_links: np.ndarray
    head_links: np.ndarray
    rotary: tuple
    gauge: np.ndarray
    spindle: np.ndarray
    tip: np.ndarray
    size: float


def axis_motion(axis, value: float) -> np.ndarray:
    """The 4×4 motion of ``axis`` by ``value`` (rad or the length unit), in machine
    coordinates at home: a rotation about its line, or a translation along it."""
    w = np.asarray(axis.direction, dtype=float)
    T = np.eye(4)
    if not axis.is_rotary:
        T[:3, 3] = value * w
        return T
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    R = np.eye(3) + np.sin(value) * K + (1 - np.cos(value)) * (K @ K)
    p = np.asarray(axis.pivot, dtype=float)
    T[:3, :3], T[:3, 3] = R, p - R @ p
    return T


def _side(axes, values) -> list:
    """The transforms of one side after each of its axes, bed outwards (first: none)."""
    Ts = [np.eye(4)]
    for axis, v in zip(axes, values):
        Ts.append(Ts[-1] @ axis_motion(axis, v))
    return Ts


def _apply(T: np.ndarray, p) -> np.ndarray:
    return T[:3, :3] @ np.asarray(p, dtype=float) + T[:3, 3]


def _plate(centre: np.ndarray, normal: np.ndarray, half: float) -> np.ndarray:
    """The corners of a square of side 2·half about ``centre``, normal ``normal``."""
    u = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    return np.array([centre + half * (a * u + b * v)
                     for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def machine_tool_scene(mt: MachineTool, q) -> MachineToolScene:
    """The geometry of ``mt`` at the axis values ``q`` (the DH machine's joint order,
    :func:`~reconkin.machining.machine_tool.joint_axes`: rad for rotary axes, the
    length unit for linear ones), in machine coordinates (module docstring).

    The table's face is a square about the pivot of the table's last rotary axis,
    perpendicular to it (about the part zero, perpendicular to the spindle, on a
    table without a rotary axis).

    Raises
    ------
    MachineError
        ``q`` not of one finite value per axis.
    """
    order = joint_axes(mt)
    q = np.asarray(q, dtype=float)
    if q.shape != (len(order),) or not np.isfinite(q).all():
        raise MachineError(f"{mt.name}: q must be {len(order)} finite axis values "
                           f"({', '.join(a.name for a in order)}), got shape {q.shape}")
    value = {a.name: float(v) for a, v in zip(order, q)}
    sides = {s: [a for a in mt.axes if a.moves == s] for s in ("table", "head")}
    Ts = {s: _side(axes, [value[a.name] for a in axes]) for s, axes in sides.items()}
    zero, gauge = np.asarray(mt.part_zero, float), np.asarray(mt.gauge_point, float)
    s_home = np.asarray(mt.spindle_direction, float)
    pivots = {s: [(T, a) for T, a in zip(Ts[s], sides[s]) if a.is_rotary] for s in Ts}
    home = [zero, gauge, *[np.asarray(a.pivot, float) for s in pivots for _, a in pivots[s]]]
    size = max(float(np.ptp(np.array(home), axis=0).max()), 1.0)
    if pivots["table"]:
        T, last = pivots["table"][-1]
        centre, normal = np.asarray(last.pivot, float), np.asarray(last.direction, float)
    else:
        centre, normal = zero, s_home
    table_T, head_T = Ts["table"][-1], Ts["head"][-1]
    part = np.eye(4)
    part[:3, 3] = zero
    rotary = tuple((a.name, _apply(T, a.pivot), T[:3, :3] @ np.asarray(a.direction, float))
                   for s in pivots for T, a in pivots[s])
    links = {s: np.array([_apply(T, a.pivot) for T, a in pivots[s]]).reshape(-1, 3)
             for s in pivots}
    return MachineToolScene(
        name=mt.name, unit=mt.units, part=table_T @ part,
        table=np.array([_apply(table_T, c) for c in _plate(centre, normal, 0.25 * size)]),
        table_links=np.vstack([links["table"], _apply(table_T, centre)]),
        head_links=np.vstack([links["head"], _apply(head_T, gauge)]),
        rotary=rotary, gauge=_apply(head_T, gauge), spindle=head_T[:3, :3] @ s_home,
        tip=_apply(head_T, gauge - mt.tool_length * s_home), size=size)


def save_machine_tool_picture(mt: MachineTool, q, path: str | os.PathLike, *,
                              option: str = "-o", dpi: int = 100) -> None:
    """Write the picture of ``mt`` at ``q`` (:func:`machine_tool_scene`,
    :func:`reconkin.pictures.machine_tool.draw_machine_tool`) to ``path`` atomically,
    in the format its ending names; a path that cannot be written is refused first
    (one :class:`~reconkin.MachineError` line naming ``option``)."""
    from ..pictures.figures import agg_figure, check_output, save_figure
    from ..pictures.machine_tool import draw_machine_tool
    check_output(path, option=option)
    scene = machine_tool_scene(mt, q)
    fig = agg_figure((7, 6.5), dpi)
    draw_machine_tool(scene, fig.add_subplot(projection="3d"))
    save_figure(fig, path, option)
