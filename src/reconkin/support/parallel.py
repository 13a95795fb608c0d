"""The cores this process may use, for the compiled batches' split.

A compiled batch of :data:`reconkin.native.THREAD_ROWS` rows or more is split in C
across this many threads, which are joined before the call returns: no Python-level
thread pool, so a Ctrl-C (raised once the call has returned) never leaves a thread
writing into memory the caller has let go of.

Examples
--------
>>> from reconkin.support import parallel
>>> parallel.cores() >= 1
True
"""

from __future__ import annotations

import os

__all__ = ["cores"]


def cores() -> int:
    """The cores this process may run on (its affinity mask where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:              # pragma: no cover - not Linux
        return os.cpu_count() or 1
