"""The C compiler of the ``"c"`` backend and the disk cache of compiled kernels.

A kernel's generated C source is compiled with the machine's C compiler (``$CC``, else
``cc`` or ``gcc``; flags ``-O2`` or ``$RECONKIN_CFLAGS``, plus ``-shared -fPIC``) into
a shared library kept on disk, keyed by a hash of the source, the compiler, the flags
and the processor, in ``$RECONKIN_CACHE_DIR``, else ``$XDG_CACHE_HOME/reconkin``, else
``~/.cache/reconkin``. No compiler: MachineError, never a silent fallback. Nothing here
imports SymPy; :mod:`reconkin.kernels` uses it and re-exports its public names.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from .errors import MachineError

__all__ = ["DEFAULT_CFLAGS", "cache_dir", "find_compiler", "compiler_flags",
           "build_library"]

DEFAULT_CFLAGS = ("-O2",)
_LINK_FLAGS = ("-shared", "-fPIC")
_COMPILER_IDS: dict[tuple, str] = {}


def cache_dir() -> Path:
    """Directory of compiled kernels: ``$RECONKIN_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/reconkin``, else ``~/.cache/reconkin``."""
    env = os.environ.get("RECONKIN_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "reconkin"


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else ``cc``, else ``gcc`` from PATH.

    Raises
    ------
    MachineError
        No such compiler; the message names what was looked for.
    """
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise MachineError(f"backend 'c' needs a C compiler: CC={env!r} is not found "
                               f"on PATH")
        return command
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return [path]
    raise MachineError("backend 'c' needs a C compiler: gcc (or cc) is not found on PATH; "
                       "install gcc or set CC, or use backend 'numpy'")


def compiler_flags(default: tuple[str, ...] = DEFAULT_CFLAGS) -> list[str]:
    """Compiler flags: ``$RECONKIN_CFLAGS`` (split like a shell) or ``default``
    (``-O2``), then ``-shared -fPIC``."""
    env = os.environ.get("RECONKIN_CFLAGS")
    return [*(shlex.split(env) if env is not None else default), *_LINK_FLAGS]


def _compiler_id(compiler: list[str]) -> str:
    """The compiler's path and first line of ``--version`` (part of the cache key)."""
    key = tuple(compiler)
    if key not in _COMPILER_IDS:
        try:
            run = subprocess.run([*compiler, "--version"], capture_output=True, text=True,
                                 timeout=60)
            version = (run.stdout or run.stderr).splitlines()[0] if run.returncode == 0 else ""
        except (OSError, subprocess.SubprocessError, IndexError) as exc:
            raise MachineError(f"backend 'c': cannot run {compiler[0]}: {exc}") from None
        _COMPILER_IDS[key] = f"{shutil.which(compiler[0])} {' '.join(compiler[1:])}: {version}"
    return _COMPILER_IDS[key]


@lru_cache(maxsize=1)
def _cpu_id() -> str:
    """The processor (architecture, model and feature flags), part of the cache key so
    that a library built with ``-march=native`` is never loaded on another CPU."""
    parts = [platform.machine(), platform.processor()]
    try:
        info = Path("/proc/cpuinfo").read_text(errors="replace").splitlines()
        parts += [next((line for line in info if line.startswith(key)), "")
                  for key in ("model name", "flags", "Features", "CPU part")]
    except OSError:
        pass
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def build_library(source: str, compiler: list[str], extra_flags=(),
                  default_flags: tuple[str, ...] = DEFAULT_CFLAGS) -> Path:
    """Path of the shared library compiled from ``source`` (with
    :func:`compiler_flags` of ``default_flags``, then ``extra_flags``, e.g. include
    directories), compiling it if it is not in the cache. Written to a temporary name
    and renamed: never half written."""
    flags = [*compiler_flags(default_flags), *extra_flags]
    key = hashlib.sha256("\n".join([_compiler_id(compiler), " ".join(flags), _cpu_id(),
                                    source]).encode()).hexdigest()[:32]
    folder = cache_dir()
    target = folder / f"rk_{key}.so"
    if target.exists():
        return target
    try:
        folder.mkdir(parents=True, exist_ok=True)
        build = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    except OSError as exc:
        raise MachineError(f"backend 'c': cannot write the kernel cache {folder}: "
                           f"{exc.strerror or exc}; set RECONKIN_CACHE_DIR") from None
    try:
        c_file, so_file = build / f"rk_{key}.c", build / f"rk_{key}.so"
        c_file.write_text(source, encoding="utf-8")
        try:
            run = subprocess.run([*compiler, *flags, "-o", str(so_file), str(c_file), "-lm"],
                                 capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise MachineError(f"backend 'c': cannot run {compiler[0]}: {exc}") from None
        if run.returncode != 0:
            first = (run.stderr.strip().splitlines() or ["no message"])[0]
            raise MachineError(f"backend 'c': {' '.join(compiler)} failed with status "
                               f"{run.returncode}: {first}")
        os.replace(c_file, folder / c_file.name)     # the source, for inspection
        os.replace(so_file, target)
    finally:
        shutil.rmtree(build, ignore_errors=True)
    return target
