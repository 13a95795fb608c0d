"""Machining: five-axis machine tools described by their axes, cutter-location data,
and the programs that run them.

Submodules: :mod:`~reconkin.machining.cl` (cutter-location data: CSV and APT CL
files), :mod:`~reconkin.machining.machine_tool` (a machine tool described by its axes,
converted exactly to the DH model).
"""

from __future__ import annotations

from .cl import CLData, Tool, parse_cl, read_cl, write_cl_csv

__all__: list[str] = ["CLData", "Tool", "read_cl", "parse_cl", "write_cl_csv"]
