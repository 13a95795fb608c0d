"""The local pool: worker processes on this machine, each structure under its time limit.

:func:`run_local` keeps ``workers`` :class:`~reconkin.catalogue.worker.Sandbox` children
busy, kills and replaces one that passes its deadline (its structure: ``timeout``) or
dies (``error``), and yields each record as it arrives; :mod:`.sweep` writes them.

Examples
--------
>>> default_workers() >= 1
True
>>> list(run_local([], workers=2))
[]
"""

from __future__ import annotations

import os
import selectors
import threading
import time
from typing import Iterator, Sequence

from .worker import DEFAULT_GRACE, Sandbox

__all__ = ["run_local", "default_workers"]


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_local(tasks: Sequence[dict], workers: int, grace: float = DEFAULT_GRACE
              ) -> Iterator[dict]:
    """Analyse tasks on ``workers`` child processes; yield each record as it finishes.

    A child that passes its deadline is killed and replaced (its structure: ``timeout``);
    one that dies is replaced (its structure: ``error``); the pool goes on.
    """
    pending = list(reversed(tasks))
    job = tasks[0].get("job", "analyse") if tasks else "analyse"
    boxes = [Sandbox(grace=grace, die_with_parent=threading.current_thread()
                     is threading.main_thread(), job=job)
             for _ in range(min(workers, len(tasks)))]
    finished = False
    try:
        for box in boxes:
            box.launch()
        for box in boxes:
            box.wait_ready()
        while pending or any(b.task is not None for b in boxes):
            for box in boxes:
                if box.task is None and pending:
                    box.submit(pending.pop())     # (re)starts a replaced child first
            busy = [b for b in boxes if b.task is not None]
            wait = max(0.0, min(b.deadline for b in busy) - time.monotonic())
            buffered = [b for b in busy if b.has_line()]     # read with an earlier line
            with selectors.DefaultSelector() as sel:
                for b in busy:
                    sel.register(b.fileno(), selectors.EVENT_READ, b)
                ready = [key.data for key, _ in sel.select(0 if buffered else min(wait, 1.0))]
            ready = list(dict.fromkeys(buffered + ready))
            for box in ready:
                rec = box.poll()
                if rec is not None:
                    yield rec
            now = time.monotonic()
            for box in busy:
                if box.task is not None and box not in ready and now >= box.deadline:
                    # an answer may have arrived while another child was starting
                    rec = box.poll()
                    yield rec if rec is not None else box.expire()
        finished = True
    finally:
        for box in boxes:
            if finished:
                box.close()       # idle children: they exit at the end of their input
            else:
                box.kill()        # interrupted: do not wait for running analyses
