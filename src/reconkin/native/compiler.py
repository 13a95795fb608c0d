"""The C compiler of the ``"c"`` backend: which one, its flags and time limit, and
running it.

The compiler is ``$CC``, else ``cc`` or ``gcc`` (:func:`find_compiler`); its flags are
``-O2`` or ``$RECONKIN_CFLAGS``, plus ``-shared -fPIC`` (:func:`compiler_flags`). It
runs in a session of its own (:func:`run`) and is killed with its whole process group
when it runs longer than :func:`compiler_timeout`, on Ctrl-C and at interpreter exit.
:func:`compiler_id` and :func:`cpu_id` are part of the keys of the disk cache of
compiled kernels (:mod:`reconkin.native.kernel_cache`). No compiler:
:class:`~reconkin.errors.BuildError`, never a silent fallback.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import platform
import shlex
import shutil
import warnings
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from ..support.display import one_line
from ..errors import BuildError

if TYPE_CHECKING:  # pragma: no cover
    import subprocess

__all__ = ["DEFAULT_CFLAGS", "CC_TIMEOUT", "CC_TIMEOUT_PER_MB", "VERSION_TIMEOUT",
           "find_compiler", "available", "compiler_flags", "compiler_timeout", "run",
           "compiler_id",
           "cpu_id", "cpu_info"]

DEFAULT_CFLAGS = ("-O2",)
#: Seconds a build may take, plus :data:`CC_TIMEOUT_PER_MB` per megabyte of C source
#: (unless ``$RECONKIN_CC_TIMEOUT`` says how many seconds). The built-in machines'
#: kernels (about 0.1 MB of C) compile in 3–5 s on a loaded 2-core machine, the inverse
#: kinematics solver in under 1 s (2 s for 32 joints); a 64-joint machine's 7.8 MB of
#: C takes about 220 s.
CC_TIMEOUT = 30.0
#: Seconds more per megabyte of C source.
CC_TIMEOUT_PER_MB = 60.0
#: Seconds that ``$CC --version`` may take (less if ``$RECONKIN_CC_TIMEOUT`` says less).
VERSION_TIMEOUT = 10.0
_LINK_FLAGS = ("-shared", "-fPIC")
_COMPILER_IDS: dict[tuple, str] = {}
_RUNNING: set = set()                    # the compilers running now (Popen)


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else ``cc``, else ``gcc`` from PATH.

    Raises
    ------
    BuildError
        No such compiler; the message names what was looked for.
    """
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise BuildError(f"backend 'c' needs a C compiler: CC={env!r} is not found "
                               f"on PATH")
        return command
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return [path]
    raise BuildError("backend 'c' needs a C compiler: gcc (or cc) is not found on PATH; "
                       "install gcc or set CC, or use backend 'numpy'")


def available() -> bool:
    """Whether a C compiler is found (:func:`find_compiler`; the compiled kernels and
    the compiled inverse kinematics solver can then be built); looked up once per
    value of ``$CC`` and ``$PATH``. A ``$CC`` that is set but not found is said in
    one warning line (the default backends then answer without compiled code, as
    with no compiler at all)."""
    return _available(os.environ.get("CC", ""), os.environ.get("PATH", ""))


@lru_cache(maxsize=8)
def _available(cc: str, path: str) -> bool:
    try:
        find_compiler()
    except BuildError as exc:
        if cc.strip():
            warnings.warn(f"reconkin: {one_line(exc, 300)}; no compiled code, the "
                          f"reference answers", RuntimeWarning, stacklevel=4)
        return False
    return True


def compiler_flags(default: tuple[str, ...] = DEFAULT_CFLAGS) -> list[str]:
    """Compiler flags: ``$RECONKIN_CFLAGS`` (split like a shell) or ``default``
    (``-O2``), then ``-shared -fPIC``."""
    env = os.environ.get("RECONKIN_CFLAGS")
    return [*(shlex.split(env) if env is not None else default), *_LINK_FLAGS]


def compiler_timeout(source_bytes: int = 0) -> float:
    """Seconds a build of ``source_bytes`` of C may take: ``$RECONKIN_CC_TIMEOUT``, else
    :data:`CC_TIMEOUT` plus :data:`CC_TIMEOUT_PER_MB` per megabyte.

    Raises
    ------
    BuildError
        ``$RECONKIN_CC_TIMEOUT`` is not a positive number.
    """
    env = os.environ.get("RECONKIN_CC_TIMEOUT")
    if env is None or not env.strip():
        return CC_TIMEOUT + CC_TIMEOUT_PER_MB * source_bytes / 1e6
    try:
        seconds = float(env)
    except ValueError:
        seconds = float("nan")
    if not 0 < seconds < float("inf"):
        raise BuildError(f"RECONKIN_CC_TIMEOUT must be a positive number of seconds, "
                           f"got {one_line(env, 40)!r}")
    return seconds


def run(command: list[str], timeout: float, cwd: Path | None = None
         ) -> subprocess.CompletedProcess:
    """Run ``command`` in a session of its own, killed with its whole process group
    after ``timeout`` seconds, on any exception (Ctrl-C) and at interpreter exit.

    Raises
    ------
    BuildError
        It cannot be started, or it ran out of time.
    """
    import subprocess                # only to build: a library on disk loads without it
    try:
        proc = subprocess.Popen(command, cwd=cwd, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, errors="replace", start_new_session=True)
    except (OSError, ValueError) as exc:
        raise BuildError(f"backend 'c': cannot run {one_line(command[0], 100)}: "
                           f"{one_line(exc, 200)}") from None
    _RUNNING.add(proc)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill(proc)
        raise BuildError(f"backend 'c': {one_line(command[0], 100)} did not finish "
                           f"within {timeout:g} s and was stopped (RECONKIN_CC_TIMEOUT "
                           f"sets the limit)") from None
    except BaseException:
        _kill(proc)
        raise
    finally:
        _RUNNING.discard(proc)
    return subprocess.CompletedProcess(command, proc.returncode, out, err)


def _kill(proc: subprocess.Popen) -> None:
    """Kill ``proc``'s process group (it leads its own session) and reap it."""
    import signal
    import subprocess
    with contextlib.suppress(OSError):
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, signal.SIGKILL)
        else:                                              # no process groups (Windows)
            proc.kill()
    with contextlib.suppress(OSError, subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    for stream in (proc.stdout, proc.stderr):
        with contextlib.suppress(OSError):
            stream.close()


@atexit.register
def _kill_running() -> None:
    """At interpreter exit, no compiler is left running (a background build's)."""
    for proc in list(_RUNNING):
        _kill(proc)


def compiler_id(compiler: list[str]) -> str:
    """The compiler's path and first line of ``--version`` (part of the cache key)."""
    key = tuple(compiler)
    if key not in _COMPILER_IDS:
        done = run([*compiler, "--version"], min(VERSION_TIMEOUT, compiler_timeout()))
        lines = (done.stdout or done.stderr).splitlines() if done.returncode == 0 else []
        _COMPILER_IDS[key] = (f"{shutil.which(compiler[0])} {' '.join(compiler[1:])}: "
                              f"{lines[0] if lines else ''}")
    return _COMPILER_IDS[key]


@lru_cache(maxsize=1)
def cpu_id() -> str:
    """The processor (architecture, model and feature flags), part of the cache key so
    that a library built with ``-march=native`` is never loaded on another CPU."""
    return hashlib.sha256("\n".join([platform.machine(), platform.processor(),
                                     *cpu_info()]).encode()).hexdigest()[:16]


@lru_cache(maxsize=1)
def cpu_info() -> tuple[str, ...]:
    """The model and feature lines of ``/proc/cpuinfo`` (empty where there is none)."""
    try:
        info = Path("/proc/cpuinfo").read_text(errors="replace").splitlines()
    except OSError:
        return ()
    return tuple(next((line for line in info if line.startswith(key)), "")
                 for key in ("model name", "flags", "Features", "CPU part"))
