"""The Dask path: connect to a cluster (or start a LocalCluster) and run tasks on it.

:func:`dask_client` refuses, in bounded time, an address where no Dask scheduler
answers; :func:`run_dask` submits each task (a sandboxed analysis on a Dask worker,
:func:`~reconkin.catalogue.worker.dask_task`), submits again one the cluster lost, and
yields each record as it finishes. ``distributed`` is imported only here, on first use.

Examples
--------
A running cluster has the workers it has (and without ``distributed`` installed, this
is the error saying so):

>>> from reconkin.errors import MachineError
>>> try:
...     dask_client("tcp://127.0.0.1:1", workers=2, connect_timeout=1.0)
... except MachineError as exc:
...     print(type(exc).__name__)
MachineError
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Iterator, Sequence

from ..errors import MachineError
from .pool import default_workers
from .worker import DEFAULT_GRACE, dask_task, job_failure

if TYPE_CHECKING:  # pragma: no cover
    import distributed

__all__ = ["dask_client", "run_dask"]


def dask_client(address: str, workers: int | None, connect_timeout: float
                ) -> tuple["distributed.Client", "distributed.LocalCluster | None"]:
    """Connect to Dask: ``(client, cluster)``; ``cluster`` is the LocalCluster or None.

    Parameters
    ----------
    address : str
        A scheduler address (``tcp://host:8786``) or ``"local"`` for a LocalCluster of
        ``workers`` single-threaded worker processes on this machine.
    workers : int, optional
        Only with ``"local"`` (default: all cores).
    connect_timeout : float
        Seconds to wait for the scheduler to answer.

    Raises
    ------
    MachineError
        distributed is not installed, or the scheduler did not answer in time.
    """
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError:
        raise MachineError("--dask needs the 'dask' extra: pip install 'reconkin[dask]'") \
            from None
    if address == "local":
        cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                               processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        return Client(cluster), cluster
    if workers is not None:
        raise MachineError("--workers sets the size of the local pool or of --dask local; "
                           "a running Dask cluster has the workers it has")
    _probe_scheduler(address, connect_timeout)
    try:
        return Client(address, timeout=connect_timeout), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise MachineError(f"--dask {address}: no Dask scheduler answered within "
                           f"{connect_timeout:g} s ({type(exc).__name__}: {exc})") from None


def _probe_scheduler(address: str, timeout: float) -> None:
    """Ask ``address`` for its identity, every step bounded by ``timeout`` seconds.

    ``distributed.Client(timeout=...)`` waits forever on a peer that accepts the TCP
    connection and then stays silent; this probe does not.
    """
    import asyncio

    from distributed.comm import connect

    async def identity() -> dict:
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    try:
        reply = asyncio.run(identity())
    except (ValueError, TypeError) as exc:
        raise MachineError(f"--dask {address}: not a scheduler address like "
                           f"tcp://host:8786 or 'local' ({exc})") from None
    except (OSError, TimeoutError, asyncio.TimeoutError) as exc:
        raise MachineError(f"--dask {address}: no Dask scheduler answered within "
                           f"{timeout:g} s ({type(exc).__name__}: {exc})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise MachineError(f"--dask {address}: the peer is not a Dask scheduler "
                           f"(it answered {str(reply)[:80]!r})")


def run_dask(tasks: Sequence[dict], client: "distributed.Client",
             grace: float = DEFAULT_GRACE, resubmit: int = 3) -> Iterator[dict]:
    """Analyse tasks on a Dask cluster; yield each record as it finishes.

    Parameters
    ----------
    tasks : sequence of dict
    client : distributed.Client
        Connected to the cluster (see :func:`dask_client`).
    grace : float
        See :class:`~reconkin.catalogue.worker.Sandbox`.
    resubmit : int
        How many times a task whose Dask execution fails is submitted again (default
        3). The task function never raises for a structure (an analysis that fails is
        an ``error`` record), so such a failure is the cluster's: a lost worker past
        the scheduler's allowed failures, a communication error. After that many, the
        structure's record is an ``error`` with the exception and ``cause``
        ``"environment"``: not stored (see :mod:`.sweep`).

    Notes
    -----
    Each task runs in a sandbox child of its Dask worker, which enforces the time
    limit. When a worker dies, the scheduler runs its tasks again elsewhere; a task may
    thus finish twice, and the catalogue keeps one row (its key is the code).
    """
    from distributed import as_completed
    stamp = f"{os.getpid()}-{time.time_ns()}"

    def submit(task: dict, attempt: int):
        return client.submit(dask_task, task, grace=grace, pure=False,
                             key=f"reconkin-catalogue-{task['code']}-{stamp}-{attempt}")

    live: dict[str, tuple[dict, int, object]] = {}     # key -> (task, attempt, future)
    for t in tasks:
        f = submit(t, 0)
        live[f.key] = (t, 0, f)
    done = as_completed([f for _, _, f in live.values()])
    try:
        for fut in done:
            task, attempt, _ = live.pop(fut.key)
            try:
                rec = fut.result()
            except Exception as exc:  # the cluster's failure: submit again, or record it
                if attempt < resubmit:
                    again = submit(task, attempt + 1)
                    live[again.key] = (task, attempt + 1, again)
                    done.add(again)
                    fut.release()
                    continue
                rec = job_failure(task, "error", f"dask: {type(exc).__name__}: {exc} "
                                     f"(after {attempt + 1} attempts)", 0.0)
                rec["cause"] = "environment"        # the cluster's: never stored
            fut.release()
            yield rec
    finally:
        if live:
            client.cancel([f for _, _, f in live.values()])
