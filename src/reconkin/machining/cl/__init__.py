"""Cutter-location (CL) data: the tool tip and the tool axis at each point of a tool
path, read from the CSV files and the APT CL data that CAM systems write.

Two formats are read (:func:`read_cl`, :func:`parse_cl`), chosen by ``format`` or else
by the file name's extension (``.csv``; ``.apt``, ``.cl``, ``.cls``, ``.aptsource``) or
else by the first line that is not blank:

* **CSV**: one point a line, ``x,y,z,i,j,k[,feed]``, separated by commas (not tabs or
  semicolons). A header row naming the columns (``x, y, z, i, j, k`` and optionally
  ``feed`` and ``rapid``, in any order, any case) may come first; without one the
  columns are ``x,y,z,i,j,k`` or ``x,y,z,i,j,k,feed``. Lengths are in mm, feeds in
  mm/min; an empty ``feed`` cell is a point without a feed; ``rapid`` is 0 or 1.
* **APT CL data** (one statement a line, ``WORD/arg, arg, ...``, words in any case):
  ``GOTO/x,y,z[,i,j,k]`` (a GOTO of three values keeps the tool axis of the point
  before, (0, 0, 1) at the start and after ``MULTAX/OFF``), ``FEDRAT/f[,MMPM|IPM]`` or
  ``FEDRAT/MMPM|IPM,f`` (the feed of the motions that follow, in the file's length unit
  per minute unless it says), ``RAPID`` (the next motion only is a rapid),
  ``UNITS/MM|INCHES`` (before the first motion), ``CUTTER/d[,r,...]`` and ``LOADTL/n``
  (:class:`Tool`), ``PARTNO text``, ``MULTAX[/ON|OFF]``, ``END``, ``FINI`` (the end:
  nothing after it is read). ``$$`` starts a comment (also after a statement); a
  ``$`` that ends a line continues the statement on the next line. Every other
  statement (``SPINDL``, ``COOLNT``, ``PPRINT``, ``MACHIN``, ...) is kept in
  :attr:`CLData.notes` with its line number.

Lengths are converted to mm and feeds to mm/min as they are read: :attr:`CLData.units`
says what the file was written in. Text is UTF-8 (a byte-order mark is skipped), with
any line ends. Files are read line by line: the memory held is that of the points
(about 65 bytes a point while reading), checked against what the machine has
(:func:`reconkin.support.memory.require`) as it grows.

Examples
--------
>>> text = "UNITS/MM\\nFEDRAT/500\\nGOTO/0,0,10,0,0,1\\nRAPID\\nGOTO/1,0,10"
>>> cl = parse_cl(text, "demo.apt")
>>> cl.points.tolist(), cl.feed.tolist(), cl.rapid.tolist(), cl.line.tolist()
([[0.0, 0.0, 10.0], [1.0, 0.0, 10.0]], [500.0, nan], [False, True], [3, 5])
>>> parse_cl("GOTO/0,0,1,0,abc,1", "part.apt")
Traceback (most recent call last):
...
reconkin.errors.MachineError: part.apt:1: GOTO: field 5 (j) is not a number: 'abc'
"""

from __future__ import annotations

import io
import os
from itertools import chain
from typing import Iterator

from ...errors import MachineError
from ...options import short_repr
from . import apt
from .apt import MM_PER_INCH
from .csv_rows import read_csv
from .data import CLData, Tool, write_cl_csv
from .text import MAX_LINE_BYTES, open_binary, read_lines

__all__ = ["CLData", "Tool", "read_cl", "parse_cl", "write_cl_csv", "FORMATS",
           "MM_PER_INCH", "MAX_LINE_BYTES"]

#: The formats read: ``"csv"`` and ``"apt"`` (APT CL data).
FORMATS = ("csv", "apt")
_SUFFIXES = {".csv": "csv", ".apt": "apt", ".cl": "apt", ".cls": "apt",
             ".aptsource": "apt"}


def _format(name: str, given: str | None, lines: list[tuple[int, str]]) -> str:
    """The format: ``given``, else from the extension, else from the first line that is
    not blank (APT when it is a ``$$`` comment or starts with an APT word)."""
    if given is not None:
        if given not in FORMATS:
            raise MachineError(f"format must be one of {', '.join(FORMATS)}, got "
                               f"{short_repr(given)}")
        return given
    suffix = os.path.splitext(name)[1].lower()
    if suffix in _SUFFIXES:
        return _SUFFIXES[suffix]
    text = next((line.strip() for _, line in lines if line.strip()), "")
    word = apt.STATEMENT(text)
    is_apt = text.startswith("$") or (word is not None and (
        word.group(1).upper() in apt.WORDS or word.group(2) == "/"))
    return "apt" if is_apt else "csv"


def _parse(lines: Iterator[tuple[int, str]], name: str, format: str | None) -> CLData:
    head = []
    for item in lines:
        head.append(item)
        if item[1].strip():
            break
    kind = _format(name, format, head)
    return (apt.read_apt if kind == "apt" else read_csv)(chain(head, lines), name)


def read_cl(path: str | os.PathLike, *, format: str | None = None) -> CLData:
    """Read a cutter-location file: CSV or APT CL data (see the module's description).

    Parameters
    ----------
    path : str or PathLike
        The file (UTF-8 text).
    format : {"csv", "apt"}, optional
        The format; by default from the extension, else from the content.

    Returns
    -------
    CLData

    Raises
    ------
    MachineError
        One line naming the file, the line and the field: a value that is not a number
        or not finite, a wrong count of values, a zero tool axis, an unknown unit, a
        file that is not a regular file, not UTF-8 text, or holds no point.
    """
    name = os.fspath(path)
    with open_binary(name) as stream:
        return _parse(read_lines(stream, name), name, format)


def parse_cl(text: str, source: str = "<text>", format: str | None = None) -> CLData:
    """The cutter-location data in ``text`` (as :func:`read_cl` reads a file);
    ``source`` names it in messages and chooses the format by its extension.

    Examples
    --------
    >>> parse_cl("x,y,z,i,j,k\\n0,0,5,0,3,4\\n").axes.tolist()
    [[0.0, 0.6, 0.8]]
    """
    stream = io.BytesIO(text.encode("utf-8", "surrogatepass"))
    return _parse(read_lines(stream, source), source, format)
