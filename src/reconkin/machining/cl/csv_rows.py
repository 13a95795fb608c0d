"""CSV cutter-location files: ``x,y,z,i,j,k[,feed]`` rows, an optional header."""

from __future__ import annotations

import math
from typing import Iterator

from ...errors import MachineError
from ...options import short_repr
from .data import LABELS, CLData, Points
from .text import NUMBER, numbers, plain_numbers

__all__ = ["read_csv"]

_IN_ORDER = list(range(7))


def _header(cells: list[str], where: str) -> tuple[str, ...] | None:
    """The column names of a header row (x, y, z, i, j, k, and optionally feed and
    rapid, in any order); None when ``cells`` are numbers (no header)."""
    names = tuple(c.strip().strip('"').strip().lower() for c in cells)
    if all(NUMBER(n) for n in names):
        return None
    known = LABELS + ("rapid",)
    for k, n in enumerate(names, start=1):
        if n not in known or names.index(n) != k - 1:
            reason = "a second" if n in known else "not a column name:"
            raise MachineError(f"{where}field {k} of the header is {reason} "
                               f"{short_repr(n)} (expected x,y,z,i,j,k[,feed][,rapid], "
                               f"separated by commas)")
    missing = [n for n in LABELS[:6] if n not in names]
    if missing:
        raise MachineError(f"{where}the header has no column {','.join(missing)}")
    return names


def _layout(line: str, where: str) -> tuple[bool, tuple[str, ...], list[int]]:
    """From the first row: whether it is a header, the names of the columns, and the
    column of each of x, y, z, i, j, k, feed, rapid (-1 where absent)."""
    labels = _header(line.split(","), where)
    is_header = labels is not None
    if not is_header:
        count = line.count(",") + 1
        if count not in (6, 7):
            raise MachineError(f"{where}expected 6 values x,y,z,i,j,k or 7 with the "
                               f"feed, separated by commas; got {count}")
        labels = LABELS[:count]
    columns = [labels.index(n) if n in labels else -1 for n in LABELS + ("rapid",)]
    return is_header, labels, columns


def read_csv(lines: Iterator[tuple[int, str]], name: str) -> CLData:
    """The CL data of the rows of a CSV file (see :mod:`reconkin.machining.cl`)."""
    out = Points(name)
    labels = None
    for number, line in lines:
        if not line.strip():
            continue
        if labels is None:
            is_header, labels, columns = _layout(line, f"{name}:{number}: ")
            in_order = columns[7] < 0 and columns[:len(labels)] == _IN_ORDER[:len(labels)]
            if is_header:
                continue
        values = plain_numbers(line) or numbers(line, f"{name}:{number}: ", labels,
                                                 empty_ok=("feed",))
        if len(values) != len(labels):
            raise MachineError(f"{name}:{number}: expected {len(labels)} values "
                               f"({','.join(labels)}), separated by commas; got "
                               f"{len(values)}")
        if in_order:                                   # x,y,z,i,j,k[,feed]
            out.add(number, values if len(values) == 7 else values + [math.nan], False)
        else:
            out.add(number, [values[c] if c >= 0 else math.nan for c in columns[:7]],
                    _rapid(values, columns[7], f"{name}:{number}: "))
    return out.result("")


def _rapid(values: list[float], column: int, where: str) -> bool:
    if column < 0:
        return False
    if values[column] not in (0.0, 1.0):
        raise MachineError(f"{where}field {column + 1} (rapid) must be 0 or 1, got "
                           f"{values[column]!r}")
    return values[column] == 1.0
