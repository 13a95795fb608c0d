"""Finding a compiled library on disk without making its source: the cache's index.

A library of :mod:`reconkin.native.kernel_cache` is named by a hash of its C source, which
takes milliseconds to make (and, for other callers, more). Beside it, :func:`record`
writes ``rk_<quick key>.index``: the library's name under a key cheap to compute
(:func:`quick_key`: what the source is made from, the compiler's file, the flags, the
processor), with a little data of the caller's (plain JSON). A later process finds
the library with :func:`indexed_library`, which trusts the record only as the cache
trusts a library (a regular file of the user's, writable by no one else, not a link,
in a trusted folder) and loads the library it names only after every check of
:func:`~reconkin.native.kernel_cache.opened_library` (its recorded SHA-256 digest, its owner,
the same file before and after the load).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import re
import shutil
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

from ..support.display import one_line
from ..errors import BuildError
from .compiler import cpu_info
from .kernel_cache import (DEFAULT_CFLAGS, Opened, _check_same, _Distrusted,
                           _folder_problem, _open_trusted, _verified, cache_dir,
                           compiler_flags)

__all__ = ["quick_key", "record", "indexed_library", "recorded_info"]

_INDEX_NAME = re.compile(r"rk_[0-9a-f]{32}\.so")


def quick_key(parts: Sequence[str], compiler: list[str], extra_flags=(),
              default_flags: tuple[str, ...] = DEFAULT_CFLAGS) -> str:
    """A key of a library that is cheap to compute (no source, no compiler run):
    ``parts`` (what the caller's source is made from: its table, the digest of the
    code that writes it), the compiler's resolved path, size and modification time,
    the flags as for :func:`~reconkin.native.kernel_cache.opened_library`, and the
    processor's model and features. Anything that changes the library's source or
    compiler changes it.

    Raises
    ------
    BuildError
        The compiler is not found.
    """
    found = shutil.which(compiler[0])
    if found is None:
        raise BuildError(f"backend 'c' needs a C compiler: {one_line(compiler[0], 100)} "
                         f"is not found on PATH")
    real = os.path.realpath(found)
    st = os.stat(real)
    flags = [*compiler_flags(default_flags), *extra_flags]
    text = "\n".join([real, *compiler[1:], f"{st.st_size} {st.st_mtime_ns}", *flags,
                      platform.machine(), *cpu_info(), *parts])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _index_path(folder: Path, quick: str) -> Path:
    return folder / f"rk_{quick}.index"


def record(path: Path, quick: str, info: dict) -> None:
    """Record the name of the library ``path`` (just given by
    :func:`~reconkin.native.kernel_cache.opened_library`) and ``info`` (plain JSON types)
    under the :func:`quick_key` ``quick`` beside it, for :func:`indexed_library`; only
    in the configured cache folder (not in a process's private one), atomically. An
    index that cannot be written only means that the next process makes the source."""
    if path.parent != Path(os.path.realpath(cache_dir())):
        return
    data = json.dumps({"library": path.name, "info": info}).encode("ascii")
    with contextlib.suppress(OSError):
        fd, tmp = tempfile.mkstemp(prefix=".index-", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, _index_path(path.parent, quick))
        except OSError:
            os.unlink(tmp)
            raise


def _read_index(folder: Path, quick: str) -> "tuple[str, dict] | None":
    """The library name and info recorded under ``quick`` in ``folder``, None when
    there is none or it is not trusted (as a library is: a regular file of the user's
    that others cannot write) or not of the recorded form."""
    try:
        fd = _open_trusted(_index_path(folder, quick))
    except (FileNotFoundError, _Distrusted, OSError):
        return None
    try:
        entry = json.loads(os.read(fd, 1 << 16).decode("ascii"))
    except (OSError, ValueError):
        return None
    finally:
        os.close(fd)
    name = entry.get("library") if isinstance(entry, dict) else None
    info = entry.get("info") if isinstance(entry, dict) else None
    if not (isinstance(name, str) and _INDEX_NAME.fullmatch(name)
            and isinstance(info, dict)):
        return None
    return name, info


def recorded_info(path: Path, quick: str) -> "dict | None":
    """The info recorded under ``quick`` for the library ``path`` (just given by
    :func:`~reconkin.native.kernel_cache.opened_library`, so verified), None when the record
    is missing, not trusted, or names another library."""
    found = _read_index(path.parent, quick)
    return found[1] if found is not None and found[0] == path.name else None


@contextlib.contextmanager
def indexed_library(quick: str) -> Iterator["tuple[Opened, dict] | None"]:
    """The library recorded under the :func:`quick_key` ``quick`` by :func:`record`,
    and the info recorded with it: verified as
    :func:`~reconkin.native.kernel_cache.opened_library` verifies a cached library (a trusted
    file in a trusted cache folder, the SHA-256 digest recorded when it was built),
    open while the ``with`` block runs; None when there is none (nothing is built,
    and no warning is given but for a recorded library that fails its checks)."""
    folder, problem = _folder_problem(cache_dir())
    found = None if problem else _read_index(folder, quick)
    fd = None if found is None else _verified(folder / found[0])
    if fd is None:
        yield None
        return
    path = folder / found[0]
    try:
        _check_same(path, fd)
        yield Opened(path), found[1]
        _check_same(path, fd)
    finally:
        os.close(fd)
