"""APT CL data (ISO 3592 / 4343 style, as CAM systems write it): statements, continued
lines and comments, and the meaning of the statements that make a tool path."""

from __future__ import annotations

import math
import re
from typing import Iterator

from ...errors import MachineError
from ...options import short_repr
from .data import LABELS, CLData, Points, Tool
from .text import MAX_LINE_BYTES, numbers, plain_numbers

__all__ = ["read_apt", "STATEMENT", "WORDS", "MM_PER_INCH"]

#: Length of an inch in mm.
MM_PER_INCH = 25.4
#: A statement: its word, the slash after it (or ``""``), the rest.
STATEMENT = re.compile(r"([A-Za-z][A-Za-z0-9_]*)\s*(/?)\s*(.*)", re.S).fullmatch
#: Words that start an APT statement (a file that starts with one is APT CL data).
WORDS = {"GOTO", "FEDRAT", "RAPID", "UNITS", "CUTTER", "LOADTL", "SPINDL", "COOLNT",
         "MULTAX", "PARTNO", "END", "FINI", "PPRINT", "INSERT", "TLAXIS", "CLRSRF"}
_UNITS = {"MM": ("mm", 1.0), "INCHES": ("inch", MM_PER_INCH), "INCH": ("inch", MM_PER_INCH)}
_FEED_UNITS = {"MMPM": 1.0, "IPM": MM_PER_INCH}
_NO_GOTO = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0)      # before the first GOTO: the axis (0, 0, 1)


def _expect(values: list, counts: tuple[int, ...], where: str, what: str) -> None:
    """MachineError unless there are as many ``values`` as one of ``counts``."""
    if len(values) not in counts:
        raise MachineError(f"{where}expected {what}, got {len(values)} value"
                           + ("s" if len(values) != 1 else ""))


def _statements(lines: Iterator[tuple[int, str]], name: str) -> Iterator[tuple[int, str]]:
    """``(first line, text)`` of each statement: ``$$`` comments removed, lines ending in
    ``$`` joined to the next, blank statements skipped."""
    start, parts, size = 0, [], 0
    for number, line in lines:
        if "$" in line:
            line = line.split("$$", 1)[0].rstrip()
            if line.endswith("$"):
                start = start or number
                parts.append(line[:-1])
                size += len(line)
                if size > MAX_LINE_BYTES:
                    raise MachineError(f"{name}:{start}: a statement of more than "
                                       f"{MAX_LINE_BYTES:,} characters")
                continue
        if parts and not line.strip():
            continue                          # a comment or blank line in a statement
        if parts:
            parts.append(line)
            line, number = "".join(parts), start
            start, parts, size = 0, [], 0
        if line.strip():
            yield number, line.strip()
    if parts:
        raise MachineError(f"{name}:{start}: the statement continues ($) past the end of "
                           f"the file")


class _Apt:
    """The state of an APT CL program as it is read: units, feed, tool axis, tools."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.out = Points(name)
        self.units, self.scale = "mm", 1.0
        self.feed = math.nan
        self.rapid = False
        self.last: list | tuple = _NO_GOTO          # the last GOTO of six values
        self.tools: list[Tool] = []
        self.part = ""
        self.number = 0                          # the line of the statement being read

    def at(self, word: str) -> str:
        """``"part.apt:7: GOTO: "``: where the statement being read is, for a message."""
        return f"{self.name}:{self.number}: {word}: "

    def goto(self, args: str) -> None:
        v = plain_numbers(args) or numbers(args, self.at("GOTO"), LABELS[:6])
        if len(v) == 6:
            self.last = v
        elif len(v) == 3:
            v += self.last[3:6]
        else:
            _expect(v, (3, 6), self.at("GOTO"), "3 values (x,y,z) or 6 (x,y,z,i,j,k)")
        if self.scale != 1.0:
            v[:3] = [x * self.scale for x in v[:3]]
        v.append(math.nan if self.rapid else self.feed)
        self.out.add(self.number, v, self.rapid)
        self.rapid = False

    def fedrat(self, args: str) -> None:
        where = self.at("FEDRAT")
        cells = [c.strip() for c in args.split(",")]
        unit = self.scale
        if len(cells) == 2 and cells[0].upper() in _FEED_UNITS:
            cells.reverse()
        if len(cells) == 2:
            if cells[1].upper() not in _FEED_UNITS:
                raise MachineError(f"{where}field 2 (unit) must be MMPM or IPM (a feed per "
                                   f"minute), got {short_repr(cells[1])}")
            unit = _FEED_UNITS[cells.pop().upper()]
        _expect(cells, (1,), where, "the feed and optionally MMPM or IPM")
        f = numbers(cells[0], where, ("feed",))[0]
        if not (math.isfinite(f) and f > 0):
            raise MachineError(f"{where}field 1 (feed) must be a number > 0, got {f!r}")
        self.feed = f * unit

    def units_(self, args: str) -> None:
        where = self.at("UNITS")
        word = args.strip().upper()
        if word not in _UNITS:
            raise MachineError(f"{where}expected MM or INCHES, got {short_repr(args)}")
        if _UNITS[word][0] != self.units and self.out.line:
            raise MachineError(f"{where}the units change after the first GOTO: give "
                               f"UNITS before any motion")
        self.units, self.scale = _UNITS[word]

    def tool(self) -> Tool:
        """The tool being defined: the last one, unless a point was cut since."""
        count = len(self.out.line)
        if not self.tools or self.tools[-1].start != count:
            self.tools.append(Tool(self.number, count))
        return self.tools[-1]

    def cutter(self, args: str) -> None:
        where = self.at("CUTTER")
        v = numbers(args, where, ("diameter", "corner radius"))
        if any(not math.isfinite(x) or x < 0 for x in v[:2]):
            raise MachineError(f"{where}the diameter and corner radius must be finite "
                               f"and >= 0")
        last = self.tool()
        d, r = (list(v[:2]) + [math.nan])[:2]
        self.tools[-1] = Tool(last.line, last.start, last.number, d * self.scale,
                              r * self.scale)

    def loadtl(self, args: str) -> None:
        where = self.at("LOADTL")
        first = args.split(",")[0].strip()
        if not first.isdigit() or not first.isascii():
            raise MachineError(f"{where}field 1 (tool number) is not a whole number: "
                               f"{short_repr(first)}")
        last = self.tool()
        self.tools[-1] = Tool(last.line, last.start, int(first), last.diameter,
                              last.corner_radius)

    def multax(self, args: str) -> None:
        word = args.strip().upper()
        if word not in ("", "ON", "OFF"):
            raise MachineError(f"{self.at('MULTAX')}expected MULTAX, MULTAX/ON or "
                               f"MULTAX/OFF")
        if word == "OFF":
            self.last = _NO_GOTO


_HANDLERS = {"GOTO": _Apt.goto, "FEDRAT": _Apt.fedrat, "UNITS": _Apt.units_,
             "CUTTER": _Apt.cutter, "LOADTL": _Apt.loadtl, "MULTAX": _Apt.multax}


def read_apt(lines: Iterator[tuple[int, str]], name: str) -> CLData:
    """The CL data of the statements of an APT file (see :mod:`reconkin.machining.cl`)."""
    apt = _Apt(name)
    for number, text in _statements(lines, name):
        apt.number = number
        if text[:5].upper() == "GOTO/":
            apt.goto(text[5:])
            continue
        match = STATEMENT(text)
        word = match.group(1).upper() if match else ""
        if word == "FINI":
            break
        if word == "RAPID":
            apt.rapid = True
        elif word == "PARTNO":
            apt.part = apt.part or match.group(3).strip()
        elif word in _HANDLERS:
            if not match.group(2) and word != "MULTAX":
                raise MachineError(f"{apt.at(word)}expected {word}/ and its values")
            _HANDLERS[word](apt, match.group(3))
        elif word != "END":
            apt.out.note(number, text)
    return apt.out.result("GOTO", units=apt.units, tools=tuple(apt.tools), part=apt.part)
