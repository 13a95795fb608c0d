"""Reading input files safely, and the files shipped in the package.

:func:`read_text` reads only a regular file of at most :data:`MAX_FILE_BYTES` (1 MiB)
in UTF-8: a FIFO, a device, a socket or a directory is refused without being opened
for reading, so nothing blocks; :func:`parse_toml` reads its TOML, every failure one
line. :func:`shipped_names` and :func:`shipped_file` list
and find the TOML files of the package's data folders (``machines``, ``geometries``,
``machine_tools``).
"""

from __future__ import annotations

import os
import stat
import tomllib
from importlib import resources
from pathlib import Path

from ..errors import MachineError
from ..options import short_repr
from .files import file_kind

__all__ = ["MAX_FILE_BYTES", "read_text", "parse_toml", "shipped_names", "shipped_file"]

#: Largest machine file that :func:`load` reads (1 MiB; a 64-joint table is 5 kB).
MAX_FILE_BYTES = 1 << 20


def shipped_names(folder: str) -> list[str]:
    """Names (without ``.toml``) of the TOML files shipped in the package's ``folder``."""
    files = resources.files("reconkin") / folder
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def shipped_file(folder: str, name: str, what: str) -> Path:
    """Path of the shipped ``folder/name.toml``, else MachineError listing the names
    (``what`` names the kind in the message: "machine", "geometry")."""
    names = shipped_names(folder)
    if name not in names:
        raise MachineError(f"unknown built-in {what} {name!r}: built-ins are "
                           f"{', '.join(names)}")
    return Path(str(resources.files("reconkin") / folder / f"{name}.toml"))


def read_text(path: Path, what: str = "machine file") -> str:
    """The UTF-8 text of the regular file ``path``, at most :data:`MAX_FILE_BYTES`.

    The type and size are checked with ``stat`` before opening, and again on the open
    descriptor (opened non-blocking, so a FIFO swapped in meanwhile cannot block).
    ``what`` names the kind of file in the messages (a machine file, a geometry file).
    Raises MachineError (one line naming the path) for anything else."""
    def refuse(reason: str) -> MachineError:
        return MachineError(f"{path}: cannot read: {reason}")

    def check(info: os.stat_result) -> None:
        if not stat.S_ISREG(info.st_mode):
            raise refuse(f"{file_kind(info.st_mode)}, not a {what}")
        if info.st_size > MAX_FILE_BYTES:
            raise refuse(f"{info.st_size} bytes; a {what} has at most "
                         f"{MAX_FILE_BYTES} bytes (1 MiB)")

    try:
        check(os.stat(path))
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_CLOEXEC", 0))
        try:
            check(os.fstat(fd))
            chunks, size = [], 0
            while size <= MAX_FILE_BYTES:
                chunk = os.read(fd, MAX_FILE_BYTES + 1 - size)
                if not chunk:
                    break
                chunks.append(chunk)
                size += len(chunk)
        finally:
            os.close(fd)
    except MachineError:
        raise
    except OSError as exc:
        raise refuse(exc.strerror or str(exc)) from None
    except ValueError:               # a NUL character in the path
        raise MachineError(f"{short_repr(str(path))}: cannot read: a file name cannot "
                           f"hold a NUL character") from None
    if size > MAX_FILE_BYTES:
        raise refuse(f"more than {MAX_FILE_BYTES} bytes (1 MiB), the most a {what} "
                     f"may have")
    data = b"".join(chunks)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MachineError(f"{path}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x} "
                           f"at offset {exc.start})") from None


def parse_toml(text: str, origin: str, what: str) -> dict:
    """The TOML ``text`` (from ``origin``, a ``what`` such as "machine file") as a
    table; a syntax error, nesting thousands deep or an integer of thousands of digits
    is one MachineError line naming ``origin``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MachineError(f"{origin}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise MachineError(f"{origin}: TOML nested too deeply (arrays or tables inside "
                           f"one another, thousands of levels); not a {what}") from None
    except ValueError as exc:       # an integer of more than 4300 digits
        raise MachineError(f"{origin}: TOML value out of range: {exc}") from None
