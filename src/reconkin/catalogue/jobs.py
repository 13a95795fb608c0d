"""What a worker runs: the fixed table of jobs, and the records of a task that failed.

A task names its job (``task["job"]``, default ``"analyse"``): one of :data:`JOBS` —
the catalogue's analysis, or the evaluation of a structure on a path of
:mod:`reconkin.select` — never code to run. :func:`run_task` runs a task's job under
its time limit in this process (the worker processes of
:mod:`reconkin.catalogue.worker` call it); a failure is the job's own record, with
``cause`` ``"environment"`` when :func:`environment_failure` attributes it to the
machine the worker runs on.

Examples
--------
>>> sorted(JOBS)
['analyse', 'evaluate']
>>> job_of({"job": "evaluate"}).module
'reconkin.select.worker'
"""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import time
from importlib import import_module
from typing import Any, NamedTuple

from ..errors import BuildError, InternalError, MachineError

__all__ = ["Job", "JOBS", "job_of", "job_failure", "not_run", "failure_record",
           "analyse_task", "run_task", "environment_failure", "ENVIRONMENT_ERRORS"]


class _SoftTimeout(BaseException):
    """Raised by SIGALRM in the child; a BaseException so ``except Exception`` passes it."""


class Job(NamedTuple):
    """A kind of task a worker runs (see :data:`JOBS`).

    Attributes
    ----------
    module : str
        The module of reconkin that holds the two functions (imported on first use).
    run : str
        ``run(task) -> record`` (a dict with ``code`` and ``status``).
    failure : str
        ``failure(task, status, message, wall_time) -> record`` of a structure that
        timed out or failed.
    retry : str
        What to run to try such a structure again, for messages (``{status}`` is
        replaced), or ``""``.
    preload : tuple of str
        Modules a child imports before it says it is ready (the heavy ones its tasks
        need, so that the first task's time limit is not spent importing).
    """

    module: str
    run: str
    failure: str
    retry: str
    preload: tuple = ()

    def function(self, name: str):
        """The function ``name`` of the job's module."""
        return getattr(import_module(self.module), name)


#: Exceptions that are the environment's, not a verdict about the structure being worked
#: on: the operating system (a file, the disk, a permission, a library that ``ctypes``
#: cannot load), memory, a module or compiled extension that cannot be imported, an
#: SQLite file (the shipped catalogue), a subprocess (the compiler), a failed
#: cross-check of a result (a damaged library or a bug in reconkin), and compiled code
#: that cannot be built or loaded (:class:`~reconkin.errors.BuildError`).
ENVIRONMENT_ERRORS = (OSError, MemoryError, ImportError, sqlite3.Error,
                      subprocess.SubprocessError, InternalError, BuildError)


def environment_failure(exc: BaseException) -> bool:
    """Whether ``exc`` is the environment's failure rather than a verdict on a structure.

    True if ``exc``, or an exception it was raised while handling (its ``__cause__``
    or ``__context__``, as a :class:`~reconkin.errors.MachineError` that reports a
    library that cannot be loaded), is one of :data:`ENVIRONMENT_ERRORS`. Any other
    exception (a ``MachineError`` or other ``ValueError``, an ``ArithmeticError``, a
    ``RecursionError``, ...) comes from working on the structure's own data: it is
    the structure's result, stored as ``error``.

    Examples
    --------
    >>> environment_failure(OSError("rk_1.so: file too short"))
    True
    >>> environment_failure(MachineError("the structure has no joint 7"))
    False
    >>> try:
    ...     try:
    ...         raise OSError("rk_1.so: file too short")
    ...     except OSError:
    ...         raise MachineError("cannot load the kernel") from None
    ... except MachineError as exc:
    ...     environment_failure(exc)
    True
    """
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, ENVIRONMENT_ERRORS):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


#: The jobs a task may name: a fixed table, so that a task never names code to run.
JOBS = {"analyse": Job("reconkin.catalogue.jobs", "analyse_task", "failure_record",
                       "'reconkin catalogue build --retry {status}' analyses it again",
                       ("sympy", "reconkin.catalogue.analysis")),
        "evaluate": Job("reconkin.select.worker", "evaluate_task", "failure_record",
                        "'reconkin select ... --retry {status}' evaluates it again",
                        ("reconkin.select.worker", "reconkin.ik.solver"))}


def job_of(task: dict) -> Job:
    """The :class:`Job` a task names (``task["job"]``, default ``"analyse"``), else
    MachineError."""
    name = task.get("job", "analyse")
    if name not in JOBS:
        raise MachineError(f"unknown worker job {str(name)[:40]!r}")
    return JOBS[name]


def _hint(task: dict, status: str) -> str:
    """``"; <how to retry>"`` for a message, or ``""``."""
    retry = job_of(task).retry
    return f"; {retry.format(status=status)}" if retry else ""


def job_failure(task: dict, status: str, message: str, wall_time: float) -> dict[str, Any]:
    """The ``status`` record of a task that timed out or failed, by its job's
    ``failure`` function; ``message`` gets the job's retry hint."""
    job = job_of(task)
    return job.function(job.failure)(task, status, f"{message}{_hint(task, status)}",
                                     wall_time)


def not_run(task: dict, message: str) -> dict[str, Any]:
    """The record of a task that no worker could run because of the environment (its
    ``cause`` is ``"environment"``: never stored, see :mod:`.sweep`)."""
    job = job_of(task)
    rec = job.function(job.failure)(task, "error", message, 0.0)
    rec["cause"] = "environment"
    return rec


def _structure(task: dict):
    from .structures import parse_code
    return parse_code(task["code"], model=task["model"])


def failure_record(task: dict, status: str, message: str, wall_time: float) -> dict[str, Any]:
    """A ``timeout`` or ``error`` record for ``task`` (no analysis results)."""
    from .analysis import model_of
    from .structures import family_of
    s = _structure(task)
    return {"code": s.code, "model": model_of(s), "n": len(s.types), "types": s.types,
            "twists": list(s.twists), "family": family_of(s), "status": status,
            "generic_rank": None, "ops_vector": None, "ops_newton_euler": None,
            "ops_frames": None, "cheapest_frame": None, "singularity": None, "classes": [],
            "message": message, "wall_time": wall_time}


def analyse_task(task: dict) -> dict[str, Any]:
    """The catalogue record of one task: ``code``, ``model``, ``template`` (JSON)."""
    from .analysis import analyse
    from .structures import GeometryTemplate
    return analyse(_structure(task), GeometryTemplate.from_json(task["template"]))


def run_task(task: dict) -> dict[str, Any]:
    """Run one task's job in this process, under its time limit (main thread only).

    ``task`` has ``time_limit`` (seconds), ``job`` (a name of :data:`JOBS`, default
    ``"analyse"``) and what the job reads: for ``"analyse"``, ``code``, ``model`` and
    ``template`` (JSON).
    """
    job = job_of(task)
    limit = float(task["time_limit"])
    start = time.perf_counter()

    def _alarm(signum, frame):
        raise _SoftTimeout

    previous = signal.signal(signal.SIGALRM, _alarm)
    try:
        signal.setitimer(signal.ITIMER_REAL, limit)
        try:
            record = job.function(job.run)(task)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except _SoftTimeout:
        return job_failure(task, "timeout", f"exceeded the time limit of {limit:g} s",
                           time.perf_counter() - start)
    except Exception as exc:  # recorded as the row's status and message, never dropped
        record = job.function(job.failure)(task, "error", f"{type(exc).__name__}: {exc}",
                                           time.perf_counter() - start)
        if environment_failure(exc):
            record["cause"] = "environment"
    finally:
        signal.signal(signal.SIGALRM, previous)
    return record
