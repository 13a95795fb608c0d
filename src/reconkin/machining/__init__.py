"""Machining: five-axis machine tools described by their axes, cutter-location data,
and the programs that run them.

Submodules: :mod:`~reconkin.machining.cl` (cutter-location data: CSV and APT CL
files), :mod:`~reconkin.machining.machine_tool` (a machine tool described by its axes,
converted exactly to the DH model).
"""

from __future__ import annotations

__all__: list[str] = []
