"""G-code of five-axis programs: written with the machine's axis names, read back.

The dialect is RS-274 as LinuxCNC reads it: ``G21`` millimetres (``G20`` inches),
``G90`` absolute, ``G0`` rapid, ``G1`` feed, ``G94`` feed in units per minute, ``G93``
inverse time (each ``G1`` then carries ``F`` = 1 / minutes for that block: a feed in
mm/min means nothing for a rotary axis), rotary words in degrees, ``M2`` end;
comments in parentheses or after ``;``; no line numbers unless asked (``N`` words
are read and ignored). :func:`write_program` writes the ``generic`` dialect or
``linuxcnc`` (which adds ``G17 G40 G49`` and the blending tolerance ``G64 P``);
:func:`read_program` reads both, and programs written by hand in them.

Examples
--------
>>> import numpy as np
>>> text = write_program(["X", "Y", "Z", "A", "C"], [False] * 3 + [True] * 2,
...                      np.array([[0, 0, 50, 0, 0], [10, 0, 50, 0.1, 0.2]]),
...                      motion=["G0", "G1"], feed=[np.nan, 0.5], inverse=[False, True])
>>> print(text)
(reconkin post)
G21 G90 G94
G0 X0 Y0 Z50 A0 C0
G93 G1 X10 A5.72958 C11.45916 F0.5
M2
<BLANKLINE>
>>> p = read_program(text, ["X", "Y", "Z", "A", "C"], [False] * 3 + [True] * 2)
>>> p.q.round(6).tolist()[1], p.motion, p.feed.tolist()[1], p.inverse.tolist()
([10.0, 0.0, 50.0, 0.1, 0.2], ('G0', 'G1'), 0.5, [False, True])
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import MachineError

__all__ = ["Program", "write_program", "read_program", "DIALECTS", "DIGITS"]

#: The dialects :func:`write_program` writes.
DIALECTS = ("generic", "linuxcnc")
#: Decimals written: linear axes (0.01 µm in mm) and rotary axes (degrees: 1e-5°,
#: 1.7e-7 rad).
DIGITS = {"linear": 5, "rotary": 5, "feed": 6}
#: Words that are not axes: read and kept (G, M, F) or ignored (N, S, T, O, P).
_OTHER = set("GMFNSTOP")
_WORD = re.compile(r"([A-Za-z])\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)")


def _number(x: float, digits: int) -> str:
    text = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def write_program(names: Sequence[str], rotary: Sequence[bool], q: np.ndarray, *,
                  motion: Sequence[str], feed: Sequence[float],
                  inverse: Sequence[bool], units: str = "mm", dialect: str = "generic",
                  tolerance: float | None = None, comments: Sequence[str] | None = None,
                  title: str = "reconkin post") -> str:
    """The program of the blocks ``q`` (M, n) (rotary axes in rad, written in
    degrees): ``motion`` ``"G0"``/``"G1"`` a block, ``feed`` its F (mm/min, or
    1/min where ``inverse``: ``G93``), ``comments`` one (or ``""``) a block. Only the
    axes that change are written after the first block of each motion."""
    if dialect not in DIALECTS:
        raise MachineError(f"dialect must be one of {', '.join(DIALECTS)}, got {dialect!r}")
    if units not in ("mm", "inch"):
        raise MachineError(f"units must be 'mm' or 'inch', got {units!r}")
    q = np.asarray(q, dtype=float)
    shown = np.where(np.asarray(rotary, dtype=bool), np.degrees(q), q)
    digits = [DIGITS["rotary" if r else "linear"] for r in rotary]
    text = [[_number(x, d) for x, d in zip(row, digits)] for row in shown.tolist()]
    out = [f"({_comment(title)})"]
    head = ("G21" if units == "mm" else "G20") + " G90 G94"
    if dialect == "linuxcnc":
        head = "G17 G40 G49 " + head + (f" G64 P{_number(tolerance, 4)}"
                                        if tolerance else "")
    out.append(head)
    last: list | None = None
    mode = "G94"
    for k, row in enumerate(text):
        words = []
        if inverse[k] and mode != "G93":
            words.append("G93")
            mode = "G93"
        elif not inverse[k] and mode != "G94" and motion[k] == "G1":
            words.append("G94")
            mode = "G94"
        words.append(motion[k])
        for name, value, prev in zip(names, row, last or [None] * len(row)):
            if value != prev:
                words.append(f"{name}{value}")
        if motion[k] == "G1":
            words.append(f"F{_number(feed[k], DIGITS['feed'])}")
        if comments and comments[k]:
            words.append(f"({_comment(comments[k])})")
        out.append(" ".join(words))
        last = row
    out.append("M2")
    return "\n".join(out) + "\n"


def _comment(text: str) -> str:
    """A comment's text: printable ASCII only, without parentheses (G-code cannot hold
    them or line ends; a controller may choke on anything else)."""
    return "".join(c if " " <= c <= "~" and c not in "()" else " " for c in str(text)).strip()


@dataclass(frozen=True)
class Program:
    """A program read by :func:`read_program`: one row a motion block.

    Attributes
    ----------
    q : ndarray, shape (M, n)
        The axis values at the end of each block (rotary in rad), every axis (the
        values carried from the blocks before).
    motion : tuple of str
        ``"G0"`` or ``"G1"``.
    feed : ndarray, shape (M,)
        F of each block (mm/min, or 1/min where ``inverse``); NaN for ``G0``.
    inverse : ndarray of bool, shape (M,)
        ``G93`` (inverse time) in force.
    line : ndarray of int, shape (M,)
        The block's line in the file (from 1).
    units : str
        ``"mm"`` or ``"inch"`` (``G21``/``G20``; lengths as written).
    """

    q: np.ndarray
    motion: tuple
    feed: np.ndarray
    inverse: np.ndarray
    line: np.ndarray
    units: str


def read_program(text: str, names: Sequence[str], rotary: Sequence[bool], *,
                 source: str = "<program>", start: "Sequence[float] | None" = None
                 ) -> Program:
    """The motion blocks of the G-code ``text`` for a machine with axes ``names``
    (``rotary``: in degrees in the program, returned in rad). Axis values not yet
    given are those of ``start`` (default 0). Anything the dialect does not have
    (an unknown word or G/M code, ``G91``, a G1 without a feed) is a MachineError
    naming the line and the word."""
    names = [n.upper() for n in names]
    index = {n: i for i, n in enumerate(names)}
    rot = np.asarray(rotary, dtype=bool)
    state = np.zeros(len(names)) if start is None else np.array(start, dtype=float)
    state = np.where(rot, np.degrees(state), state)
    motion, mode, units, feed = None, "G94", "mm", math.nan
    rows, kinds, feeds, inverse, lines = [], [], [], [], []
    for number, raw in enumerate(text.splitlines(), start=1):
        body = re.sub(r"\([^)]*\)", " ", raw).split(";")[0].strip()
        if "(" in body or ")" in body:
            raise MachineError(f"{source}:{number}: unbalanced parentheses")
        if not body or body in ("%",):
            continue
        rest = _WORD.sub(" ", body).strip()
        if rest:
            raise MachineError(f"{source}:{number}: not a G-code word: {rest.split()[0]!r}")
        moved, f_here = False, None
        for letter, value in _WORD.findall(body):
            letter = letter.upper()
            x = float(value)
            if letter in index:
                state[index[letter]] = x
                moved = True
            elif letter == "G":
                code = _g(x, source, number)
                if code in ("G0", "G1"):
                    motion = code
                elif code in ("G93", "G94"):
                    mode = code
                elif code in ("G20", "G21"):
                    units = "inch" if code == "G20" else "mm"
                elif code == "G91":
                    raise MachineError(f"{source}:{number}: G91 (incremental) is not read: "
                                       f"write absolute coordinates (G90)")
            elif letter == "M":
                if x not in (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 30):
                    raise MachineError(f"{source}:{number}: unknown M code M{value}")
            elif letter == "F":
                f_here = x
            elif letter not in _OTHER:
                raise MachineError(f"{source}:{number}: {letter}{value}: {letter} is not an "
                                   f"axis of the machine ({', '.join(names)})")
        if f_here is not None:
            feed = f_here
        if moved:
            if motion is None:
                raise MachineError(f"{source}:{number}: an axis moves before any G0 or G1")
            if motion == "G1" and (mode == "G93" and f_here is None or math.isnan(feed)):
                raise MachineError(f"{source}:{number}: G1 without a feed (F)"
                                   + (" in inverse time (G93 wants F on every block)"
                                      if mode == "G93" else ""))
            rows.append(state.copy())
            kinds.append(motion)
            feeds.append(feed if motion == "G1" else math.nan)
            inverse.append(mode == "G93" and motion == "G1")
            lines.append(number)
    q = np.array(rows, dtype=float).reshape(-1, len(names))
    q[:, rot] = np.radians(q[:, rot])
    return Program(q, tuple(kinds), np.array(feeds, dtype=float),
                   np.array(inverse, dtype=bool), np.array(lines, dtype=int), units)


#: The G codes :func:`read_program` takes (others are refused).
_G_CODES = {0, 1, 17, 20, 21, 40, 49, 64, 90, 93, 94, 61, 91}


def _g(x: float, source: str, number: int) -> str:
    if x != int(x) or int(x) not in _G_CODES:
        raise MachineError(f"{source}:{number}: G{x:g} is not read (the dialect has "
                           f"G0 G1 G17 G20 G21 G40 G49 G61 G64 G90 G93 G94)")
    return f"G{int(x)}"
