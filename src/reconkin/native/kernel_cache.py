"""The disk cache of compiled kernels of the ``"c"`` backend.

A kernel's generated C source is compiled with the machine's C compiler
(:mod:`reconkin.native.compiler`, whose public names are importable here too: ``$CC``, else
``cc`` or ``gcc``; flags ``-O2`` or ``$RECONKIN_CFLAGS``, plus ``-shared -fPIC``) into
a shared library kept on disk, keyed by a hash of the source, the compiler, the flags
and the processor, in ``$RECONKIN_CACHE_DIR``, else ``$XDG_CACHE_HOME/reconkin``, else
``~/.cache/reconkin``. No compiler: :class:`~reconkin.errors.BuildError` (a
MachineError), never a silent fallback. Nothing here imports SymPy;
:mod:`reconkin.kernels` uses it and re-exports its public names.

**Only what reconkin built is loaded.** Beside each library ``rk_<key>.so`` lies
``rk_<key>.so.sha256``, its SHA-256 digest (in the format of ``sha256sum``), written
when it was built. Before a library is loaded, :func:`opened_library` checks that

* the cache folder is a folder owned by the user and not writable by group or others,
  and every folder above it (links resolved) is the user's or root's and not writable
  by group or others unless sticky, as ``/tmp`` is (else it is refused in one warning
  line, and a private temporary folder of this process is used instead, removed at
  exit);
* the library and its digest file are regular files (not links) owned by the user and
  not writable by group or others;
* the library's content, read from an open file, has the recorded digest; the library
  is then loaded by its path, checked just before and after the load to be that same
  file (in folders that only the user can change, no one else can swap it between).

A library that fails a check (planted, damaged, truncated, from an older reconkin
without a digest) is rebuilt, with one warning line. A build is compiled in a private
folder inside the cache, flushed to disk (``fsync``) and renamed into place, the digest
last: an entry is never half written.

**Environment failures are one line.** Every failure to build or load is a
:class:`~reconkin.errors.BuildError` (a MachineError) of one line: a compiler that
fails, or that runs longer than :func:`compiler_timeout` (it is then killed with its whole process
group, as it is on Ctrl-C and at interpreter exit: the compiler runs in a session of
its own). A cache that cannot be written (read-only, full, a file) is not an error: the
library is built in a private temporary folder of this process instead, with one
warning line; only when that fails too is it a BuildError.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import errno
import hashlib
import os
import shutil
import stat
import tempfile
import threading
import time
import warnings
from pathlib import Path
from typing import Iterator, NamedTuple

from . import compiler as c_compiler
from .compiler import (CC_TIMEOUT, CC_TIMEOUT_PER_MB, DEFAULT_CFLAGS, VERSION_TIMEOUT,
                       compiler_flags, compiler_timeout, find_compiler)
from ..support.display import one_line
from ..errors import BuildError

__all__ = ["DEFAULT_CFLAGS", "CC_TIMEOUT", "CC_TIMEOUT_PER_MB", "VERSION_TIMEOUT",
           "cache_dir", "find_compiler", "compiler_flags", "compiler_timeout",
           "opened_library", "Opened", "forget_warnings"]

_SAID: set = set()                       # warnings given in this process
_lock = threading.Lock()
_PRIVATE: list[Path] = []                # this process's temporary cache, once made
_OTHERS = stat.S_IWGRP | stat.S_IWOTH
_OPEN_FLAGS = (os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
               | getattr(os, "O_NONBLOCK", 0))          # a FIFO does not block


class _Unwritable(Exception):
    """The cache folder cannot be written (read-only, full, not a folder)."""


class _Distrusted(Exception):
    """A cached file that is not loaded (the message says why)."""


class Opened(NamedTuple):
    """A verified library: ``path``, its file in the cache, to be loaded inside
    :func:`opened_library` (which checks before and after that it is still the file
    that was verified)."""

    path: Path

    def cdll(self, *names: str) -> ctypes.CDLL:
        """The library loaded with :mod:`ctypes`, with the functions ``names``.

        Raises
        ------
        BuildError
            It cannot be loaded, or lacks one of ``names`` (the compiler wrote another
            library than the source's).
        """
        try:
            lib = ctypes.CDLL(str(self.path))
        except OSError as exc:
            raise BuildError(f"backend 'c': cannot load the kernel {self.path}: "
                               f"{one_line(exc, 200)}") from None
        missing = [name for name in names if not hasattr(lib, name)]
        if missing:
            raise BuildError(f"backend 'c': the kernel {one_line(self.path, 200)} has no "
                             f"function {missing[0]} (the compiler did not build it from "
                             f"its source)")
        return lib


def cache_dir() -> Path:
    """Directory of compiled kernels: ``$RECONKIN_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/reconkin``, else ``~/.cache/reconkin``."""
    env = os.environ.get("RECONKIN_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "reconkin"


# --- the cache folder ------------------------------------------------------------------

def forget_warnings() -> None:
    """Forget which warnings were given (each is given once per process): the next
    problem with the cache or the compiler is said again."""
    with _lock:
        _SAID.clear()


def _say(text: str) -> None:
    """One warning line, once per process."""
    with _lock:
        if text in _SAID:
            return
        _SAID.add(text)
    warnings.warn(f"reconkin: {text}", RuntimeWarning, stacklevel=2)


def _owner_problem(st: os.stat_result) -> str | None:
    """Why a file or folder of these attributes is not trusted, or None."""
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        return f"is owned by another user (uid {st.st_uid})"
    if st.st_mode & _OTHERS:
        return f"is writable by others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _folder_problem(folder: Path) -> tuple[Path, str | None]:
    """``folder`` with its links resolved (after creating it if missing, mode 0700),
    and why it cannot be trusted as a cache, or None. A folder that cannot be created
    is not trusted either, nor one inside a folder that others could change
    (:func:`_ancestor_problem`)."""
    try:
        if not os.path.lexists(folder):
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        real = Path(os.path.realpath(folder))
        st = os.stat(real)
    except OSError as exc:
        return folder, f"cannot be made ({one_line(exc.strerror or exc, 100)})"
    if not stat.S_ISDIR(st.st_mode):
        return real, "is not a folder"
    return real, _owner_problem(st) or _ancestor_problem(real)


def _ancestor_problem(folder: Path) -> str | None:
    """Why a folder above ``folder`` (links resolved) would let another user swap the
    cache for a folder of theirs, or None: each must be owned by the user or by root,
    and not writable by group or others unless it is sticky (as ``/tmp``, where only
    an entry's owner may rename it)."""
    for parent in folder.parents:
        try:
            st = os.stat(parent)
        except OSError as exc:
            return (f"lies in {one_line(parent, 200)}, which cannot be read "
                    f"({one_line(exc.strerror or exc, 100)})")
        if hasattr(os, "geteuid") and st.st_uid not in (0, os.geteuid()):
            return (f"lies in {one_line(parent, 200)}, owned by another user "
                    f"(uid {st.st_uid})")
        if st.st_mode & _OTHERS and not st.st_mode & stat.S_ISVTX:
            return (f"lies in {one_line(parent, 200)}, which others can write (mode "
                    f"{stat.S_IMODE(st.st_mode):o})")
    return None


def _private() -> Path:
    """This process's private temporary cache (mode 0700), removed at exit.

    Raises
    ------
    BuildError
        It cannot be made.
    """
    with _lock:
        if not _PRIVATE:
            try:
                private = Path(os.path.realpath(tempfile.mkdtemp(prefix="reconkin-kernels-")))
            except OSError as exc:
                raise BuildError(f"backend 'c': cannot make a temporary folder for "
                                 f"the compiled kernels: "
                                 f"{one_line(exc.strerror or exc, 100)}") from None
            atexit.register(shutil.rmtree, private, ignore_errors=True)
            problem = _ancestor_problem(private)
            if problem:
                raise BuildError(f"backend 'c': the temporary folder {one_line(private, 200)} "
                                 f"{problem}: no compiled kernels (set TMPDIR)")
            _PRIVATE.append(private)
        return _PRIVATE[0]


def _folders() -> Iterator[Path]:
    """The cache folders to use, in turn: the configured one if it can be trusted (else
    one warning line), then this process's private folder."""
    folder, problem = _folder_problem(cache_dir())
    if problem is None:
        yield folder                    # links resolved: loaded through trusted folders
    else:
        _say(f"the kernel cache {one_line(folder, 200)} {problem}: refused; using "
             f"{one_line(_private(), 200)} instead")
    yield _private()


# --- verifying and building ------------------------------------------------------------

def _digest_line(digest: str, name: str) -> str:
    return f"{digest}  {name}\n"


def _sha256(fd: int) -> str:
    """SHA-256 of the whole file open as ``fd`` (read from its start)."""
    h = hashlib.sha256()
    os.lseek(fd, 0, os.SEEK_SET)
    while chunk := os.read(fd, 1 << 20):
        h.update(chunk)
    return h.hexdigest()


def _open_trusted(path: Path) -> int:
    """``path`` opened for reading if it is a regular file (not a link) owned by the
    user and not writable by others.

    Raises
    ------
    FileNotFoundError
        There is no such file.
    _Distrusted
        It is not trusted (the message says why).
    """
    try:
        fd = os.open(path, _OPEN_FLAGS)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise _Distrusted("is a symbolic link" if exc.errno == errno.ELOOP
                          else f"cannot be read ({one_line(exc.strerror or exc, 100)})"
                          ) from None
    st = os.fstat(fd)
    problem = ("is not a regular file" if not stat.S_ISREG(st.st_mode)
               else _owner_problem(st))
    if problem:
        os.close(fd)
        raise _Distrusted(problem)
    return fd


def _verified(target: Path) -> int | None:
    """The cached library ``target`` opened, if reconkin built it (trusted file, the
    digest recorded beside it); None if it is missing, or (after one warning line) if
    it is not trusted or damaged."""
    try:
        fd = _open_trusted(target)
    except FileNotFoundError:
        return None
    except (_Distrusted, OSError) as exc:
        _say(f"the cached kernel {one_line(target, 200)} {exc}: not loaded; rebuilding it")
        return None
    try:
        recorded = _recorded(target)
        problem = ("has no recorded digest" if recorded is None else
                   None if recorded == _digest_line(_sha256(fd), target.name) else
                   "is damaged (its content is not what was built)")
    except _Distrusted as exc:
        problem = f"has a digest file that {exc}"
    except OSError as exc:
        problem = f"cannot be read ({one_line(exc.strerror or exc, 100)})"
    if problem:
        os.close(fd)
        _say(f"the cached kernel {one_line(target, 200)} {problem}: not loaded; "
             f"rebuilding it")
        return None
    return fd


def _recorded(target: Path) -> str | None:
    """The digest line recorded beside ``target``, None if there is none."""
    try:
        fd = _open_trusted(_digest_path(target))
    except FileNotFoundError:
        return None
    try:
        return os.read(fd, 4096).decode("ascii", errors="replace")
    finally:
        os.close(fd)


def _digest_path(target: Path) -> Path:
    return target.with_name(target.name + ".sha256")


def _write(path: Path, data: bytes) -> None:
    """Write a new file ``path`` (mode 0644 less the umask), flushed to disk."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)


#: Seconds after which a build folder is taken as left by a process that was killed
#: (``kill -9``: no clean-up ran); far longer than any build's time limit.
STALE_BUILD_SECONDS = 86400.0


def _remove_stale_builds(folder: Path) -> None:
    """Remove the build folders in ``folder`` untouched for :data:`STALE_BUILD_SECONDS`
    (left by killed processes); a folder that cannot be removed stays."""
    now = time.time()
    for build in folder.glob(".build-*"):
        try:
            st = build.lstat()
        except OSError:
            continue
        if stat.S_ISDIR(st.st_mode) and now - st.st_mtime > STALE_BUILD_SECONDS:
            shutil.rmtree(build, ignore_errors=True)


def _build(folder: Path, name: str, source: str, compiler: list[str],
           flags: list[str]) -> int:
    """Compile ``source`` into ``folder/name`` (its source and digest beside it) and
    return the new library opened.

    Raises
    ------
    BuildError
        The compiler failed or ran out of time.
    _Unwritable
        ``folder`` cannot be written.
    """
    _remove_stale_builds(folder)
    try:
        build = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    except OSError as exc:
        raise _Unwritable(exc.strerror or str(exc)) from None
    stem = name[:-len(".so")]
    try:
        c_file, so_file = build / f"{stem}.c", build / name
        _write(c_file, source.encode("utf-8"))
        run = c_compiler.run([*compiler, *flags, "-o", so_file.name, c_file.name, "-lm"],
                             compiler_timeout(len(source)), cwd=build)  # names in the library
        if run.returncode != 0:                                # do not depend on `build`
            first = (run.stderr.strip().splitlines() or ["no message"])[0]
            raise BuildError(f"backend 'c': {one_line(' '.join(compiler), 100)} failed "
                               f"with status {run.returncode}: {one_line(first, 200)}")
        fd = _settle(build, name)
        try:
            os.replace(c_file, folder / c_file.name)       # the source, for inspection
            os.replace(so_file, folder / name)
            os.replace(build / f"{name}.sha256", _digest_path(folder / name))
        except OSError:
            os.close(fd)
            raise
        return fd
    except OSError as exc:
        raise _Unwritable(exc.strerror or str(exc)) from None
    finally:
        shutil.rmtree(build, ignore_errors=True)


def _settle(build: Path, name: str) -> int:
    """The library just compiled in ``build``, made writable by the user alone,
    flushed to disk, its digest recorded beside it; returned open.

    Raises
    ------
    BuildError
        The compiler wrote no library (or not a file).
    """
    so_file = build / name
    try:
        os.chmod(so_file, stat.S_IMODE(os.lstat(so_file).st_mode) & ~_OTHERS)
        fd = _open_trusted(so_file)
    except (FileNotFoundError, _Distrusted) as exc:
        raise BuildError(f"backend 'c': the compiler wrote no library {name}"
                           + ("" if isinstance(exc, FileNotFoundError) else f" ({exc})")
                           ) from None
    try:
        os.fsync(fd)
        _write(build / f"{name}.sha256", _digest_line(_sha256(fd), name).encode("ascii"))
    except BaseException:
        os.close(fd)
        raise
    return fd


def _library_fd(name: str, source: str, compiler: list[str], flags: list[str]
                ) -> tuple[Path, int]:
    """The verified library ``name`` (from the cache, or built): its path and an open
    file of it."""
    unwritable = []
    for folder in _folders():
        target = folder / name
        fd = _verified(target)
        if fd is not None:
            return target, fd
        try:
            return target, _build(folder, name, source, compiler, flags)
        except _Unwritable as exc:
            unwritable.append(f"{one_line(folder, 200)} ({one_line(exc, 100)})")
            if folder != _private():
                _say(f"cannot write the kernel cache {unwritable[-1]}; building in "
                     f"{one_line(_private(), 200)} instead")
    raise BuildError(f"backend 'c': cannot write the kernel cache "
                       f"{' nor '.join(unwritable)}; set RECONKIN_CACHE_DIR")


def _check_same(path: Path, fd: int) -> None:
    """``path`` is still the file open as ``fd`` (the one whose digest was checked).

    Raises
    ------
    BuildError
        It was replaced.
    """
    try:
        now = os.stat(path)
    except OSError:
        now = None
    st = os.fstat(fd)
    if now is None or (st.st_dev, st.st_ino) != (now.st_dev, now.st_ino):
        raise BuildError(f"backend 'c': the kernel {one_line(path, 200)} was replaced "
                           f"while it was loaded")


@contextlib.contextmanager
def opened_library(source: str, compiler: list[str], extra_flags=(),
                   default_flags: tuple[str, ...] = DEFAULT_CFLAGS) -> Iterator[Opened]:
    """The shared library compiled from ``source`` (with :func:`compiler_flags` of
    ``default_flags``, then ``extra_flags``, e.g. include directories), from the cache
    if reconkin built it there, else compiled now; open while the ``with`` block runs,
    to be loaded by its :attr:`~Opened.path` (or :meth:`Opened.cdll`) inside the
    block.

    Raises
    ------
    BuildError
        No compiler, the compiler failed or ran out of time, or no folder could be
        written (one line each).
    """
    flags = [*compiler_flags(default_flags), *extra_flags]
    key = hashlib.sha256("\n".join([c_compiler.compiler_id(compiler), " ".join(flags),
                                    c_compiler.cpu_id(), source]).encode()).hexdigest()[:32]
    path, fd = _library_fd(f"rk_{key}.so", source, compiler, flags)
    try:
        _check_same(path, fd)
        yield Opened(path)
        _check_same(path, fd)
    finally:
        os.close(fd)
