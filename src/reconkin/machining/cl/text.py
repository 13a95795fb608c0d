"""Reading the text of a CL file: its lines (streamed, bounded, UTF-8) and the numbers
of a statement or a row, each refused with one line naming the file, line and field."""

from __future__ import annotations

import math
import os
import re
import stat
from typing import BinaryIO, Iterator

from ...errors import MachineError
from ...options import short_repr
from ...support.files import file_kind

__all__ = ["read_lines", "open_binary", "numbers", "plain_numbers", "NUMBER", "MAX_LINE_BYTES"]

#: The longest line, and the longest statement with its continuation lines, read.
MAX_LINE_BYTES = 100_000
#: A plain decimal number (no ``inf``, ``nan``, ``1_000``), as CAM systems write them.
NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII).fullmatch
_NUMERIC = re.compile(r"[0-9eE+\-., \t]*").fullmatch        # a row of plain numbers only


def read_lines(stream: BinaryIO, name: str, *,
               chunk: int = 1 << 20) -> Iterator[tuple[int, str]]:
    """``(number, line)`` for each line of ``stream`` (1-based, without its line end: LF,
    CR LF or CR; a UTF-8 byte-order mark skipped), read ``chunk`` bytes at a time;
    MachineError for a line of more than :data:`MAX_LINE_BYTES` or text that is not
    UTF-8."""
    number, rest = 0, stream.read(3).removeprefix(b"\xef\xbb\xbf")
    while True:
        more = stream.read(chunk)
        data = rest + more
        cut = data.rfind(b"\n") + 1 if more else len(data)
        data, rest = data[:cut], data[cut:]
        if len(rest) > MAX_LINE_BYTES:
            line = number + data.count(b"\n") + 1
            raise MachineError(f"{name}:{line}: a line of more than {MAX_LINE_BYTES:,} "
                               f"bytes")
        lines = _decode(data, name, number).split("\n")
        if lines[-1] == "":
            lines.pop()                                # the end of the last line
        yield from enumerate(lines, start=number + 1)
        number += len(lines)
        if not more:
            return


def _decode(data: bytes, name: str, number: int) -> str:
    """``data`` (whole lines after line ``number``) as text, its line ends LF."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = number + data.count(b"\n", 0, exc.start) + 1
        column = exc.start - data.rfind(b"\n", 0, exc.start)
        raise MachineError(f"{name}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x} "
                           f"at column {column})") from None
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


def open_binary(path: str) -> BinaryIO:
    """The regular file ``path`` opened for reading (opened non-blocking, so that a
    FIFO cannot block; its kind checked on the open descriptor)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise MachineError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except ValueError:                                     # a NUL in the name
        raise MachineError(f"{short_repr(path)}: cannot read: a file name cannot hold "
                           f"a NUL character") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise MachineError(f"{path}: cannot read: {file_kind(mode)}, not a CL file")
    return open(fd, "rb")


def plain_numbers(text: str) -> list[float] | None:
    """The comma-separated numbers of ``text`` when each is a plain decimal number, else
    None (the quick test of each line; :func:`numbers` says what is wrong)."""
    if _NUMERIC(text):
        try:
            return [float(c) for c in text.split(",")]
        except ValueError:
            pass
    return None


def numbers(text: str, where: str, labels: tuple[str, ...], *,
            empty_ok: tuple[str, ...] = ()) -> list[float]:
    """The comma-separated numbers of ``text``; MachineError naming the first field
    that is not a plain decimal number (``where``: ``"part.apt:7: GOTO: "``). A field
    named in ``empty_ok`` may be empty (NaN)."""
    quick = plain_numbers(text)
    if quick is not None:
        return quick
    out = []
    for k, cell in enumerate(text.split(","), start=1):
        label = f" ({labels[k - 1]})" if k <= len(labels) else ""
        if not cell.strip() and k <= len(labels) and labels[k - 1] in empty_ok:
            out.append(math.nan)
        elif not NUMBER(cell.strip()):
            raise MachineError(f"{where}field {k}{label} is "
                               + (f"not a number: {short_repr(cell.strip())}"
                                  if cell.strip() else "empty"))
        else:
            out.append(float(cell))
    return out
