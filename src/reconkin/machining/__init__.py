"""Machining: five-axis machine tools described by their axes, cutter-location data,
and the programs that run them.

Submodules: :mod:`~reconkin.machining.cl` (cutter-location data: CSV and APT CL
files), :mod:`~reconkin.machining.machine_tool` (a machine tool described by its axes,
converted exactly to the DH model: :class:`MachineTool`, :func:`load_machine_tool`,
:func:`to_machine`, :func:`axis_names`), :mod:`~reconkin.machining.post` (CL data to
a program), :mod:`~reconkin.machining.verify` (a program checked against its CL data),
:mod:`~reconkin.machining.picture` (a machine tool as it stands, with its table and
spindle).
"""

from __future__ import annotations

from .cl import CLData, Tool, parse_cl, read_cl, write_cl_csv
from .machine_tool import (Axis, MachineTool, axis_names, joint_axes, load_machine_tool,
                           loads_machine_tool, machine_tool_names, to_machine)

__all__: list[str] = ["CLData", "Tool", "read_cl", "parse_cl", "write_cl_csv",
                      "Axis", "MachineTool", "load_machine_tool", "loads_machine_tool",
                      "machine_tool_names", "to_machine", "axis_names", "joint_axes"]
