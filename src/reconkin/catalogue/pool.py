"""The local pool: worker processes on this machine, each structure under its time limit.

:func:`run_local` keeps ``workers`` :class:`~reconkin.catalogue.worker.Sandbox` children
busy, kills and replaces one that passes its deadline (its structure: ``timeout``) or
dies (``error``), starts again one that dies while it starts (up to
:data:`START_TRIES` times in a row), and yields each record as it arrives;
:mod:`.sweep` writes them.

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
from functools import partial
from typing import Iterator, Sequence

from .worker import DEFAULT_GRACE, Sandbox, StartFailure, not_run

__all__ = ["run_local", "default_workers", "START_TRIES"]

#: Times in a row a worker process may fail to start (die, or not say it is ready)
#: before the pool stops starting it: the first failure is met by starting it once more.
START_TRIES = 2


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_local(tasks: Sequence[dict], workers: int, grace: float = DEFAULT_GRACE,
              start_tries: int = START_TRIES) -> Iterator[dict]:
    """Analyse tasks on ``workers`` child processes; yield each record as it finishes.

    A child that passes its deadline is killed and replaced (its structure: ``timeout``);
    one that dies is replaced (its structure: ``error``); the pool goes on. A child
    that fails to start ``start_tries`` times in a row is not started again; if no
    child is left, each task not run gets a record whose ``cause`` is
    ``"environment"`` (not a result: the environment cannot start workers), saying why.
    """
    pending = list(reversed(tasks))
    job = tasks[0].get("job", "analyse") if tasks else "analyse"
    every = [Sandbox(grace=grace, die_with_parent=threading.current_thread()
                     is threading.main_thread(), job=job)
             for _ in range(min(workers, len(tasks)))]
    failures = {box: (0, "") for box in every}     # start failures in a row, the last one
    boxes = every
    finished = False
    try:
        for box in every:
            box.launch()
        for box in every:
            _started(box, box.wait_ready, failures)
        while pending or any(b.task is not None for b in boxes):
            for box in boxes:
                while box.task is None and pending and failures[box][0] < start_tries:
                    task = pending.pop()          # submit (re)starts a replaced child first
                    if not _started(box, partial(box.submit, task), failures):
                        pending.append(task)
            boxes = [b for b in boxes if failures[b][0] < start_tries]
            if not boxes:
                why = (f"no worker process started ({start_tries} tries each): "
                       f"{failures[every[-1]][1]}")
                yield from (not_run(task, why) for task in reversed(pending))
                break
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
        for box in every:
            if finished:
                box.close()       # idle children: they exit at the end of their input
            else:
                box.kill()        # interrupted: do not wait for running analyses


def _started(box: Sandbox, start, failures: dict) -> bool:
    """Run ``start()``, which starts ``box``'s child (if it is not running); count in
    ``failures[box]`` the start failures in a row and keep the last message."""
    try:
        start()
    except StartFailure as exc:
        failures[box] = (failures[box][0] + 1, str(exc))
        return False
    failures[box] = (0, "")
    return True
