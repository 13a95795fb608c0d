"""A machine tool drawn as it stands (:func:`draw_machine_tool`): the table's face with
the part zero's triad, the members of the table and of the head through the pivots of
their rotary axes, each rotary axis dashed with a blue cylinder and its name, the
spindle as a grey cylinder along its axis above the gauge point and the tool from the
gauge point to the tip, in machine coordinates with equal scales.

It draws a scene of plain arrays (:class:`reconkin.machining.picture.MachineToolScene`,
made by :func:`reconkin.machining.picture.machine_tool_scene` from the machine tool's
axes), so that this module reads no machine-tool description itself.
"""

from __future__ import annotations

import numpy as np

from ..axis_lines import frame_matrix, unit
from ..support.display import figure_text
from .drawing import _R_COLOUR, _cylinder, _new_axes, _triad
from .figures import equal_limits

__all__ = ["draw_machine_tool", "SPINDLE_COLOUR", "TOOL_COLOUR", "TABLE_COLOUR"]

SPINDLE_COLOUR = "0.55"
TOOL_COLOUR = "#d95f02"
TABLE_COLOUR = "#8c9fb5"
_MEMBER_COLOUR = "0.3"


def _along(origin: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A frame at ``origin`` whose z axis is ``z``."""
    z = unit(np.asarray(z, dtype=float))
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    return frame_matrix(np.asarray(origin, dtype=float), unit(x), z)


def draw_machine_tool(scene, ax=None, *, title: str | None = None):
    """Draw ``scene`` (:func:`reconkin.machining.picture.machine_tool_scene`) on a 3D
    axes (a new pyplot figure's by default) and return the axes. The table's face is
    a patch with gid ``"table"``, the spindle a surface with gid ``"spindle"``, the tool
    a line with gid ``"tool"``, each rotary axis a dashed line with gid
    ``"axis:NAME"``."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    if ax is None:
        ax = _new_axes()
    s = float(scene.size)
    ax.add_collection3d(Poly3DCollection([scene.table], facecolor=TABLE_COLOUR,
                                         edgecolor="0.2", alpha=0.6, gid="table"))
    for links in (scene.table_links, scene.head_links):
        if len(links) > 1:
            ax.plot(*links.T, color=_MEMBER_COLOUR, lw=4, solid_capstyle="round")
    ends = []
    for name, p, w in scene.rotary:
        a0, a1 = p - 0.3 * s * w, p + 0.3 * s * w
        ax.plot(*np.transpose([a0, a1]), color="0.15", lw=1.0, ls="--", gid=f"axis:{name}")
        _cylinder(ax, _along(p, w), 0.035 * s, 0.08 * s, _R_COLOUR)
        ax.text(*(p + 0.06 * s * unit(np.cross(w, [0.3, 0.5, 0.8]))),
                figure_text(name, 16), fontsize=9, color="0.1")
        ends += [a0, a1]
    body = 0.3 * s
    spindle = _along(scene.gauge + 0.5 * body * scene.spindle, scene.spindle)
    _cylinder(ax, spindle, 0.06 * s, body, SPINDLE_COLOUR)
    ax.collections[-1].set_gid("spindle")
    ax.plot(*np.transpose([scene.gauge, scene.tip]), color=TOOL_COLOUR, lw=3, gid="tool")
    _triad(ax, scene.part, 0.15 * s, "part")
    top = scene.gauge + body * scene.spindle
    points = [scene.table, scene.table_links, scene.head_links, np.array([top, scene.tip]),
              scene.part[:3, 3] + 0.15 * s * scene.part[:3, :3].T]
    if ends:
        points.append(np.array(ends))
    equal_limits(ax, np.vstack(points))
    unit_text = f" [{figure_text(scene.unit, 20)}]" if scene.unit.strip() else ""
    for name in "xyz":
        getattr(ax, f"set_{name}label")(f"{name}{unit_text}")
    ax.set_title(figure_text(scene.name if title is None else title), fontsize=10)
    return ax
