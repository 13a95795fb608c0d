"""Worker processes that analyse structures under a per-structure time limit.

A :class:`Sandbox` is one child process (a Python that runs :func:`_child_main`) that
reads tasks as JSON lines on its stdin and answers each with one JSON line: the record of
:func:`~reconkin.catalogue.analysis.analyse`, or a ``timeout`` / ``error`` record. The time
limit is enforced twice:

1. in the child, by ``SIGALRM`` (``signal.setitimer``): the analysis is interrupted at the
   limit and the child answers ``timeout`` and goes on with the next task;
2. in the parent, as a backstop for code that does not return to the interpreter (a long
   call into C): a child that has not answered ``grace`` seconds after the limit is
   killed and replaced, and the structure is recorded as ``timeout``.

So a structure never hangs a sweep, and a dying child never takes the pool down. The
same sandboxes run inside Dask workers (:func:`dask_task`), where signals cannot reach
worker threads.

A failure record says, in ``cause``, when the failure was not a verdict about the
structure: ``"worker"`` (the child died, or answered out of step) or ``"environment"``
(an exception that :func:`environment_failure` attributes to the machine the worker
runs on). :mod:`.sweep` tries such a structure again and never stores an
``"environment"`` record.

A task names its job (``task["job"]``, default ``"analyse"``): one of the fixed table
:data:`~reconkin.catalogue.jobs.JOBS` — the catalogue's analysis, or the evaluation of a
structure on a path of :mod:`reconkin.select` — never code to run.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from importlib import import_module

from ..support.display import describe_exit
from ..errors import MachineError
from .jobs import (ENVIRONMENT_ERRORS, JOBS, Job, environment_failure, failure_record,
                   job_failure, job_of, not_run, run_task)

__all__ = ["Sandbox", "StartFailure", "failure_record", "job_failure", "not_run",
           "describe_exit", "run_task", "dask_task", "environment_failure", "Job", "JOBS",
           "ENVIRONMENT_ERRORS", "DEFAULT_GRACE", "DEFAULT_START_TIMEOUT"]

#: Seconds past the time limit before the parent kills a child that does not answer.
DEFAULT_GRACE = 5.0
#: Seconds a new child may take to import reconkin and say it is ready.
DEFAULT_START_TIMEOUT = 120.0
#: What a child runs. Not ``-m reconkin.catalogue.worker``: the package imports this
#: module first, so it would run as a second copy of it, with a RuntimeWarning that
#: became the last line on the child's stderr (what a record of its death quotes).
_CHILD = ("import sys; from reconkin.catalogue.worker import _child_main; "
          "sys.exit(_child_main())")


class StartFailure(MachineError):
    """A worker process that did not start: it died, did not say it was ready in time,
    answered something else, or died before it read its first task."""


def _die_with_parent(parent: int) -> None:
    """Linux: be killed (SIGKILL) when the parent process exits (``PR_SET_PDEATHSIG``).

    Elsewhere nothing happens: an orphaned child still ends at the end of its current
    task, within the time limit, when it finds its input closed.
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    PR_SET_PDEATHSIG = 1
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != parent:          # the parent died before prctl took effect
        os._exit(0)


def _child_main() -> int:
    """The child's loop: one JSON task per stdin line, one JSON record per stdout line."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides when we stop
    parent = os.environ.get("RECONKIN_SANDBOX_PARENT")
    if parent:
        _die_with_parent(int(parent))
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)                      # anything printed by libraries goes to stderr
    job = JOBS.get(os.environ.get("RECONKIN_SANDBOX_JOB", "analyse"), JOBS["analyse"])
    for module in job.preload:         # the heavy modules, before saying "ready"
        import_module(module)
    worker = f"{socket.gethostname()}:{os.getpid()}"
    proto.write(json.dumps({"ready": worker}) + "\n")
    for line in sys.stdin:
        if not line.strip():
            continue
        record = run_task(json.loads(line))
        record["worker"] = worker
        try:
            proto.write(json.dumps(record) + "\n")
        except BrokenPipeError:
            return 0
    return 0


class Sandbox:
    """One child process analysing one structure at a time.

    Parameters
    ----------
    grace : float
        Seconds past a task's time limit before the child is killed (default
        :data:`DEFAULT_GRACE`).
    start_timeout : float
        Seconds the child may take to start (default :data:`DEFAULT_START_TIMEOUT`).
    die_with_parent : bool
        Have the kernel kill the child when this process exits (Linux; default False).
        Only for a child started from the main thread: the kernel ties it to the
        thread that started it, and Dask runs tasks in threads it may retire.

    Attributes
    ----------
    worker : str
        ``host:pid`` of the current child.
    task : dict or None
        The task being analysed.
    deadline : float
        ``time.monotonic()`` after which :meth:`expire` is due.
    """

    def __init__(self, grace: float = DEFAULT_GRACE,
                 start_timeout: float = DEFAULT_START_TIMEOUT,
                 die_with_parent: bool = False, job: str = "analyse") -> None:
        if job not in JOBS:
            raise MachineError(f"unknown worker job {str(job)[:40]!r}")
        self.job = job
        self.grace = grace
        self.die_with_parent = die_with_parent
        self.start_timeout = start_timeout
        self.proc: subprocess.Popen | None = None
        self.worker = ""
        self.task: dict | None = None
        self.deadline = 0.0
        self.started = 0.0
        self._buf = b""
        self._err = None
        self._status: int | None = None
        self._detail = ""
        self._shared: tuple | None = None     # (a task's big list, its JSON text)

    # --- life cycle -----------------------------------------------------------------
    def start(self) -> None:
        """Start the child and wait until it says it is ready."""
        self.launch()
        self.wait_ready()

    def launch(self) -> None:
        """Start the child without waiting (then :meth:`wait_ready`)."""
        self._err = tempfile.TemporaryFile()
        env = dict(os.environ)
        env.pop("RECONKIN_SANDBOX_PARENT", None)
        env["RECONKIN_SANDBOX_JOB"] = self.job
        if self.die_with_parent:
            env["RECONKIN_SANDBOX_PARENT"] = str(os.getpid())
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=self._err, bufsize=0, env=env)
        os.set_blocking(self.proc.stdout.fileno(), False)
        self._buf = b""

    def wait_ready(self) -> None:
        """Wait for a launched child's "ready" line (at most ``start_timeout`` s).

        Raises
        ------
        StartFailure
            The child died first, answered something else, or did not answer in time
            (it is killed).
        """
        deadline = time.monotonic() + self.start_timeout
        line = None
        while line is None and self.proc is not None and time.monotonic() < deadline:
            if self.has_line() or self._wait_readable(deadline):
                line = self._read_line()
        if line is None:
            if self.proc is None:          # it died: its exit and last line are kept
                detail = describe_exit(self._status) + (f": {self._detail}" if self._detail
                                                         else "")
            else:
                detail = (f"no answer within {self.start_timeout:g} s"
                          + (f": {self._stderr_tail()}" if self._stderr_tail() else ""))
            self.kill()
            raise StartFailure(f"catalogue worker did not start ({detail})")
        try:
            self.worker = json.loads(line)["ready"]
        except (ValueError, KeyError, TypeError):
            self.kill()
            raise StartFailure(f"catalogue worker did not start: it answered "
                               f"{line[:80]!r}") from None

    def kill(self) -> None:
        """Kill the child (if any) and forget its task."""
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            for f in (self.proc.stdin, self.proc.stdout):
                f.close()
            self.proc = None
        if self._err is not None:
            self._err.close()
            self._err = None
        self.task = None

    def close(self) -> None:
        """Let the child finish (end of its stdin), then make sure it is gone."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=2)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()

    def _stderr_tail(self, limit: int = 300) -> str:
        """The child's last non-empty line on stderr (at most ``limit`` characters)."""
        if self._err is None:
            return ""
        try:
            size = self._err.seek(0, os.SEEK_END)
            self._err.seek(max(0, size - 8192))
            text = self._err.read().decode(errors="replace")
        except (OSError, ValueError):
            return ""
        lines = [" ".join(x.split()) for x in text.splitlines() if x.strip()]
        return lines[-1][-limit:] if lines else ""

    # --- reading --------------------------------------------------------------------
    def fileno(self) -> int:
        """The child's stdout, for a selector."""
        return self.proc.stdout.fileno()

    def _wait_readable(self, deadline: float) -> bool:
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        with selectors.DefaultSelector() as sel:
            sel.register(self.fileno(), selectors.EVENT_READ)
            return bool(sel.select(left))

    def has_line(self) -> bool:
        """A complete line was read already (the pipe's readiness does not show it)."""
        return b"\n" in self._buf

    def _buf_line(self) -> bytes | None:
        """A complete line already read (without reading more), or None."""
        if b"\n" not in self._buf:
            return None
        line, self._buf = self._buf.split(b"\n", 1)
        return line

    def _read_line(self) -> bytes | None:
        """A complete line: one already read, else from what is there, else None.

        All that is there is read (the pipe is non-blocking), so no complete line is
        ever left in the pipe, and a line read with an earlier one is returned before
        the pipe is looked at. On end of file the child is reaped (its exit status and
        last stderr line are kept for the record) and gone.
        """
        line = self._buf_line()
        if line is not None:
            return line
        while True:
            try:
                chunk = os.read(self.fileno(), 1 << 16)
            except BlockingIOError:
                return self._buf_line()
            if not chunk:
                self._status = self.proc.wait()
                self._detail = self._stderr_tail()
                task = self.task
                self.kill()
                self.task = task
                return None
            self._buf += chunk
            if b"\n" in chunk:
                return self._buf_line()

    # --- one task -------------------------------------------------------------------
    def _encoded(self, task: dict) -> bytes:
        """The task as one JSON line. A big list that every task of a sweep shares (its
        ``poses``, the same object each time) is encoded once and the text reused."""
        big = task.get("poses")
        if not (isinstance(big, list) and len(big) > 16):
            return (json.dumps(task) + "\n").encode()
        if self._shared is None or self._shared[0] is not big:
            self._shared = (big, json.dumps(big))
        rest = json.dumps({k: v for k, v in task.items() if k != "poses"})
        return (rest[:-1] + (", " if len(rest) > 2 else "") + '"poses": '
                + self._shared[1] + "}\n").encode()

    def submit(self, task: dict) -> None:
        """Send one task; its record comes from :meth:`poll` (or :meth:`expire`).

        A child that is gone (killed, or died while idle) is replaced first; its
        start-up does not count against the task's deadline.

        Raises
        ------
        StartFailure
            The new child did not start, or died before it read the task (the child
            is gone and the task not taken: submit it again).
        """
        data = self._encoded(task)
        for attempt in (1, 2):
            if self.proc is None or self.proc.poll() is not None:
                self.kill()
                self.start()
            try:
                self.proc.stdin.write(data)
                self.proc.stdin.flush()
                break
            except (BrokenPipeError, ConnectionResetError):
                if attempt == 2:
                    self.kill()
                    raise StartFailure(f"catalogue worker {self.worker} stopped reading "
                                       f"its tasks") from None
                self.kill()           # it died since it last answered: start another
        self.task = task
        self.started = time.monotonic()
        self.deadline = self.started + float(task["time_limit"]) + self.grace

    def poll(self) -> dict | None:
        """After the child's stdout became readable: its record, or None if incomplete.

        A child that died is gone afterwards (the next :meth:`submit` starts another);
        its structure gets an ``error`` record.
        """
        line = self._read_line()
        if line is not None:
            task, self.task = self.task, None
            try:
                rec = json.loads(line)
            except ValueError:
                rec = None
            if isinstance(rec, dict) and rec.get("code") == task["code"]:
                return rec
            self.kill()                  # out of step: do not trust it with another task
            return self._failure(task, "error", f"the worker process {self.worker} "
                                 f"answered {line[:60]!r}, not the record of this structure",
                                 cause="worker")
        if self.proc is None:
            task, self.task = self.task, None
            detail = f" (last line on its stderr: {self._detail})" if self._detail else ""
            return self._failure(task, "error", f"the worker process {self.worker} "
                                 f"{describe_exit(self._status)} while analysing it{detail}",
                                 cause="worker")
        return None

    def expire(self) -> dict:
        """Kill a child past its deadline; the ``timeout`` record of its structure."""
        task = self.task
        self.kill()
        limit = float(task["time_limit"])
        return self._failure(task, "timeout", f"exceeded the time limit of {limit:g} s "
                             f"(worker killed {self.grace:g} s after it)")

    def _failure(self, task: dict, status: str, why: str, cause: str | None = None) -> dict:
        """The ``status`` record of ``task``: why, which ``--retry`` analyses it again,
        and its ``cause`` (if given)."""
        rec = job_failure(task, status, why, time.monotonic() - self.started)
        rec["worker"] = self.worker
        if cause is not None:
            rec["cause"] = cause
        return rec

    def run(self, task: dict) -> dict:
        """Analyse one task and wait for its record (never longer than limit + grace)."""
        self.submit(task)
        while True:
            if self.has_line() or self._wait_readable(self.deadline):
                rec = self.poll()
                if rec is not None:
                    return rec
            elif time.monotonic() >= self.deadline:
                return self.expire()


_local = threading.local()


def dask_task(task: dict, grace: float = DEFAULT_GRACE) -> dict:
    """Run one task in a sandbox of this (Dask worker) thread; its record.

    Dask runs tasks in worker threads, where ``SIGALRM`` cannot interrupt them; the
    sandbox child enforces the limit, and the wait here is bounded by limit + grace.
    """
    box = getattr(_local, "sandbox", None)
    job = task.get("job", "analyse")
    if box is None or box.proc is None or box.job != job:
        if box is not None and box.proc is not None:
            box.close()
        job_of(task)                      # an unknown job: MachineError
        box = _local.sandbox = Sandbox(grace=grace, job=job)
        box.start()
    return box.run(task)

