"""The memory budget: how many bytes a new allocation may take now, and the one check
that refuses a size before anything is allocated.

Every size that comes from a user (a batch of poses, a seed table, a map's grid, a
path) is checked here by :func:`require` with an estimate of the operation's peak,
against the smallest of what the machine and the process's limits allow
(:func:`available`):

* ``MemAvailable`` of ``/proc/meminfo`` (else the free physical pages);
* the soft address-space limit ``RLIMIT_AS`` minus the address space in use;
* the soft data limit ``RLIMIT_DATA`` minus the data segment in use;
* the ``memory.max`` of the process's cgroup (and of each cgroup above it) minus its
  ``memory.current``, where it is readable.

A refusal is one line naming the size, the need, what is available and which limit
bound it. Imports only :mod:`reconkin.support.outputs` (whose kept memory is freed before a
refusal) and the errors.

Examples
--------
>>> from reconkin.support import memory
>>> memory.require(1 << 20, "a small table")             # below MEMORY_CHECK_BYTES
>>> memory.require(1 << 62, "a batch of 10^18 poses")    # doctest: +ELLIPSIS
Traceback (most recent call last):
...
reconkin.errors.MachineError: a batch of 10^18 poses needs about 4.29e+09 GiB of memory; ...
"""

from __future__ import annotations

import os

from . import outputs
from ..errors import MachineError

try:
    import resource
except ImportError:                                   # not on this platform
    resource = None

__all__ = ["MEMORY_CHECK_BYTES", "available", "require", "rows", "gib"]

#: Needs below this many bytes are not checked (reading the limits costs a few µs).
MEMORY_CHECK_BYTES = 1 << 26

_CGROUP_ROOT = "/sys/fs/cgroup"
_PROC_CGROUP = "/proc/self/cgroup"


def gib(nbytes: float) -> str:
    """``nbytes`` in GiB for a message, three significant digits.

    Examples
    --------
    >>> gib(3 << 29)
    '1.5 GiB'
    """
    return f"{nbytes / 2**30:.3g} GiB"


def _mem_available() -> tuple[int, str] | None:
    try:
        with open("/proc/meminfo", "rb") as f:
            for line in f:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024, "MemAvailable"
    except (OSError, ValueError, IndexError):
        pass
    try:
        return (os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"),
                "free physical memory")
    except (AttributeError, ValueError, OSError):
        return None


def _statm() -> list[int] | None:
    """``/proc/self/statm`` in bytes: size (address space), resident, shared, text,
    lib, data (+ stack); None where it cannot be read."""
    try:
        with open("/proc/self/statm", "rb") as f:
            page = os.sysconf("SC_PAGE_SIZE")
            return [int(v) * page for v in f.read().split()]
    except (OSError, ValueError, AttributeError):
        return None


def _rlimits() -> list[tuple[int, str]]:
    """The room left under the soft ``RLIMIT_AS`` and ``RLIMIT_DATA`` that are set."""
    if resource is None:
        return []
    out = []
    statm = None
    for name, field, label in (("RLIMIT_AS", 0, "the address-space limit RLIMIT_AS"),
                               ("RLIMIT_DATA", 5, "the data limit RLIMIT_DATA")):
        kind = getattr(resource, name, None)
        if kind is None:
            continue
        soft = resource.getrlimit(kind)[0]
        if soft == resource.RLIM_INFINITY:
            continue
        statm = statm or _statm()
        used = statm[field] if statm is not None and len(statm) > field else 0
        out.append((max(0, soft - used), label))
    return out


def _cgroup() -> tuple[int, str] | None:
    """The least room under ``memory.max`` of the process's cgroup v2 and the cgroups
    above it, where readable."""
    try:
        with open(_PROC_CGROUP, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    rel = next((line[3:] for line in lines if line.startswith("0::")), None)
    if rel is None:
        return None
    best = None
    path = os.path.normpath(_CGROUP_ROOT + "/" + rel.strip("/"))
    while path.startswith(_CGROUP_ROOT):
        room = _cgroup_room(path)
        if room is not None and (best is None or room < best):
            best = room
        if path == _CGROUP_ROOT:
            break
        path = os.path.dirname(path)
    return None if best is None else (best, "the cgroup's memory.max")


def _cgroup_room(path: str) -> int | None:
    try:
        with open(os.path.join(path, "memory.max"), encoding="ascii") as f:
            limit = f.read().strip()
        if limit == "max":
            return None
        with open(os.path.join(path, "memory.current"), encoding="ascii") as f:
            current = int(f.read().strip())
        return max(0, int(limit) - current)
    except (OSError, ValueError):
        return None


def available() -> tuple[int | None, str]:
    """``(bytes, limit)``: the bytes a new allocation may take now, and the name of the
    limit that bounds it (the smallest of those in the module docstring); ``(None,
    "")`` when none can be read.

    Examples
    --------
    >>> nbytes, limit = available()
    >>> nbytes > 0 and limit != ""
    True
    """
    bounds = [b for b in (_mem_available(), _cgroup()) if b is not None] + _rlimits()
    if not bounds:
        return None, ""
    return min(bounds)


def require(nbytes: int, what: str, advice: str = "") -> None:
    """Raise MachineError, before anything is allocated, if ``what`` needs about
    ``nbytes`` bytes and fewer are available (:func:`available`).

    Needs below :data:`MEMORY_CHECK_BYTES` are not checked. The memory kept from an
    earlier batch output (:mod:`reconkin.support.outputs`) is freed first when it would not
    leave enough.

    Parameters
    ----------
    nbytes : int
        The operation's estimated peak, in bytes (a measured cost per item, with a
        margin).
    what : str
        The subject of the message: what is asked for, with its size, e.g.
        ``"ikine_batch of 100,000,000 targets"``.
    advice : str, optional
        Appended to the message after a colon (e.g. ``"give fewer poses at a time"``).

    Raises
    ------
    MachineError
        One line: ``"{what} needs about X GiB of memory; Y GiB is available ({limit})"``.
    """
    if nbytes < MEMORY_CHECK_BYTES:
        return
    free, limit = available()
    if free is not None and nbytes > free and outputs.spare_bytes():
        outputs.release()
        free, limit = available()
    if free is not None and nbytes > free:
        raise MachineError(f"{what} needs about {gib(nbytes)} of memory; {gib(free)} "
                           f"is available ({limit})" + (f": {advice}" if advice else ""))


def rows(array, ndim: int) -> int:
    """The length N of ``array`` when it is an array (anything with a ``shape``) of
    ``ndim`` dimensions, read from its shape (a broadcast view of no memory of its own
    is not converted), else 0: a list holds more memory than the array it becomes.

    Examples
    --------
    >>> import numpy as np
    >>> rows(np.broadcast_to(np.eye(4), (10**12, 4, 4)), 3), rows([np.eye(4)], 3)
    (1000000000000, 0)
    """
    shape = getattr(array, "shape", ())
    return int(shape[0]) if len(shape) == ndim else 0
