"""The cutter-location data of a tool path (:class:`CLData`, :class:`Tool`), the
arrays it is gathered in as a file is read (:class:`Points`), and its CSV writer."""

from __future__ import annotations

import math
import os
from array import array
from dataclasses import dataclass

import numpy as np

from ...errors import MachineError
from ...support import memory
from ...support.files import atomic_write

__all__ = ["CLData", "Tool", "Points", "write_cl_csv", "LABELS"]

#: The values of a point, in the order of a CSV file without a header.
LABELS = ("x", "y", "z", "i", "j", "k", "feed")
BYTES_PER_POINT = 7 * 8 + 8 + 1         # x..k and feed, the line number, the rapid flag
CHECK_EVERY = 1 << 16                   # points and notes between memory checks


@dataclass(frozen=True)
class Tool:
    """A tool of a CL program, from its ``LOADTL/n`` and ``CUTTER/d, r, ...``.

    Attributes
    ----------
    line : int
        The line of its first statement (1-based).
    start : int
        The index of the first point cut with it (the number of points before it).
    number : int or None
        The tool number of ``LOADTL``; None without one.
    diameter, corner_radius : float
        ``CUTTER``'s first two values, in mm; NaN where not given.
    """

    line: int
    start: int
    number: int | None = None
    diameter: float = math.nan
    corner_radius: float = math.nan


@dataclass(frozen=True, eq=False)
class CLData:
    """Cutter-location data: N points of a tool path (read-only arrays).

    Attributes
    ----------
    points : ndarray, shape (N, 3)
        The tool tip, in mm.
    axes : ndarray, shape (N, 3)
        The tool axis, a unit vector from the tip towards the spindle.
    feed : ndarray, shape (N,)
        The feed in mm/min; NaN at a rapid and where no feed was given yet.
    rapid : ndarray of bool, shape (N,)
        True where the motion to the point is a rapid.
    line : ndarray of int, shape (N,)
        The line of the source that gave the point (1-based; for a statement continued
        over several lines, its first line).
    units : str
        The length unit the file was written in, ``"mm"`` or ``"inch"`` (the arrays are
        in mm whatever it is).
    tools : tuple of Tool
        The tools, in the order they were loaded.
    notes : tuple of (int, str)
        The statements that were not read as points, feeds, units or tools: their line
        and their text.
    part : str
        The text of ``PARTNO``, or ``""``.
    source : str
        The file name, or the ``source`` given to :func:`parse_cl`.
    """

    points: np.ndarray
    axes: np.ndarray
    feed: np.ndarray
    rapid: np.ndarray
    line: np.ndarray
    units: str = "mm"
    tools: tuple[Tool, ...] = ()
    notes: tuple[tuple[int, str], ...] = ()
    part: str = ""
    source: str = "<text>"

    def __post_init__(self) -> None:
        for name, dtype, shape in (("points", float, (-1, 3)), ("axes", float, (-1, 3)),
                                   ("feed", float, (-1,)), ("rapid", bool, (-1,)),
                                   ("line", np.int64, (-1,))):
            a = np.array(getattr(self, name), dtype=dtype)
            if (a.ndim != len(shape) or a.shape[1:] != shape[1:]
                    or len(a) != len(self.points)):
                raise MachineError(f"CLData: {name} must have shape {shape} with N = "
                                   f"{len(self.points)}, got {a.shape}")
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return (f"CLData({len(self)} points, {int(self.rapid.sum())} rapid, "
                f"units {self.units!r}, {len(self.tools)} tools, {len(self.notes)} notes, "
                f"source {self.source!r})")


class Points:
    """The points read so far, in flat arrays (no list of rows), and the statements kept.

    The memory held is checked every :data:`CHECK_EVERY` points and notes."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.values = array("d")                 # x, y, z, i, j, k, feed a point
        self.rapid = array("b")
        self.line = array("q")
        self.notes: list[tuple[int, str]] = []
        self.note_bytes = 0
        self.unchecked = CHECK_EVERY            # points and notes until the next check

    def add(self, number: int, values: list[float], rapid: bool) -> None:
        self.values.extend(values)
        self.rapid.append(rapid)
        self.line.append(number)
        self.unchecked -= 1
        if not self.unchecked:
            self._check()

    def note(self, number: int, text: str) -> None:
        self.notes.append((number, text))
        self.note_bytes += 100 + len(text)
        self.unchecked -= 1
        if not self.unchecked:
            self._check()

    def _check(self) -> None:
        """MachineError unless there is room for twice the memory held: the arrays grow
        by up to as much again, and the result is made from them."""
        held = len(self.line) * BYTES_PER_POINT + self.note_bytes
        memory.require(2 * held, f"{self.name}: {len(self.line):,} cutter-location points "
                       f"and {len(self.notes):,} notes so far", "split the file")
        self.unchecked = CHECK_EVERY

    def result(self, word: str, **info) -> CLData:
        """The CL data: the axes normalized; MachineError at the first value that is not
        finite, a zero tool axis or a rapid with a feed, or when there is no point."""
        if not self.line:
            raise MachineError(f"{self.name}: no points (expected "
                               + ("GOTO statements)" if word else "rows x,y,z,i,j,k)"))
        V = np.frombuffer(self.values, dtype=float).reshape(-1, 7)     # (N, 7)
        lines = np.frombuffer(self.line, dtype=np.int64)
        rapid = np.frombuffer(self.rapid, dtype=np.int8).astype(bool)
        where = f"{word}: " if word else ""
        bad = ~np.isfinite(V[:, :6])
        bad = np.column_stack([bad, np.isinf(V[:, 6])])
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise MachineError(f"{self.name}:{lines[row]}: {where}field {col + 1} "
                               f"({LABELS[col]}) is not a finite number: "
                               f"{float(V[row, col])!r}")
        scale = np.abs(V[:, 3:6]).max(axis=1)
        if not scale.all():
            row = int(np.argmin(scale))
            raise MachineError(f"{self.name}:{lines[row]}: {where}fields 4-6 (i,j,k): the "
                               f"tool axis is zero")
        axes = _unit(V[:, 3:6], scale)
        with_feed = rapid & ~np.isnan(V[:, 6])
        if with_feed.any():
            row = int(np.argmax(with_feed))
            raise MachineError(f"{self.name}:{lines[row]}: field 7 (feed): a rapid point "
                               f"has no feed (leave the field empty)")
        return CLData(V[:, :3].copy(), axes, V[:, 6].copy(), rapid, lines.copy(),
                      notes=tuple(self.notes), source=self.name, **info)


def _unit(A: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The rows of ``A`` (N, 3) divided by their length, computed on ``A / scale`` (the
    largest entry of each row: no overflow or underflow); a row whose squared length
    is within 4 ε of 1 is kept as it is (a unit vector to rounding: written back and
    read again, it stays the same)."""
    B = A / scale[:, None]
    B /= np.sqrt(np.einsum("ij,ij->i", B, B))[:, None]
    unit = np.abs(np.einsum("ij,ij->i", A, A) - 1.0) <= 4 * np.finfo(float).eps
    return np.where(unit[:, None], A, B)


def write_cl_csv(data: CLData, path: str | os.PathLike) -> None:
    """Write ``data`` as CSV with the header ``x,y,z,i,j,k,feed,rapid`` (mm, mm/min;
    an empty feed where there is none; the numbers exact: :func:`read_cl` reads the same
    arrays back). Written atomically (:func:`reconkin.support.files.atomic_write`).

    Raises
    ------
    MachineError
        ``path`` cannot be written (one line naming it).
    """
    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write("x,y,z,i,j,k,feed,rapid\n")
            for p, a, feed, rapid in zip(data.points.tolist(), data.axes.tolist(),
                                         data.feed.tolist(), data.rapid.tolist()):
                f.write(",".join(map(repr, p + a)) + ","
                        + ("" if math.isnan(feed) else repr(feed)) + f",{int(rapid)}\n")

    atomic_write(path, write)
