"""Rows of a batch split across the cores: a persistent pool of worker threads.

The compiled batch kernels run with the GIL released (:mod:`ctypes`), so threads
run them side by side. The calling thread computes the first share itself and
worker threads the others; the workers are started once per process (again in a
child after ``fork``, whose threads did not survive it). A Ctrl-C during a split
batch is raised only once every share has finished, so no thread is left writing
into memory that the interrupted caller frees.

Examples
--------
>>> from reconkin import parallel
>>> parallel.shares(10, 3)
[(0, 4), (4, 4), (8, 2)]
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Callable

__all__ = ["cores", "shares", "run"]

_lock = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_workers = 0


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:              # pragma: no cover - not Linux
        return os.cpu_count() or 1


def shares(N: int, parts: int) -> list[tuple[int, int]]:
    """``(start, rows)`` of ``parts`` near-equal shares of ``N`` rows (fewer when
    ``N`` is small; none when it is 0)."""
    step = -(-N // max(1, parts)) if N else 0
    return [(s, min(step, N - s)) for s in range(0, N, step)] if step else []


def _executor(workers: int) -> ThreadPoolExecutor:
    global _pool, _workers
    with _lock:
        if _pool is None or _workers < workers:
            if _pool is not None:
                _pool.shutdown(wait=False)
            _pool = ThreadPoolExecutor(workers, thread_name_prefix="reconkin-batch")
            _workers = workers
        return _pool


def _forget_pool() -> None:                  # in a forked child: the threads are gone
    global _pool, _workers, _lock
    _pool, _workers, _lock = None, 0, threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def run(work: Callable[[int, int], object], N: int, threads: int | None = None) -> None:
    """Call ``work(start, rows)`` on every share of ``N`` rows, one share per thread
    (``threads``: default :func:`cores`), the first in the calling thread; return
    when all are done. ``work`` must release the GIL to gain anything."""
    parts = shares(N, threads or cores())
    if len(parts) <= 1:
        for start, rows in parts:
            work(start, rows)
        return
    pool = _executor(len(parts) - 1)
    futures: list[Future] = [pool.submit(work, s, r) for s, r in parts[1:]]
    interrupted: BaseException | None = None
    try:
        work(*parts[0])
    except BaseException as exc:           # noqa: BLE001 - re-raised below
        interrupted = exc
    for future in futures:
        while True:
            try:
                future.result()
                break
            except KeyboardInterrupt as exc:   # the shares still write: wait for them
                interrupted = interrupted or exc
            except BaseException as exc:       # noqa: BLE001 - re-raised below
                interrupted = interrupted or exc
                break
    if interrupted is not None:
        raise interrupted
