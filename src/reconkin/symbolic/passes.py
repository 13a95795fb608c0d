"""Fresh processes for measurements, without paying for the imports every time.

A measurement that must start from a clean process (cold caches, clean memory
figures: :mod:`reconkin.symbolic.complexity`) would pay for importing NumPy, SymPy and the
package in every pass. A :class:`PassServer` is one process that imports them once and
then, for every pass asked of it, forks a child from that idle state: each child
starts with cold caches and no work done, and answers one JSON line.

The jobs a server can run are named in :data:`JOBS` (a job is a function of this
package and the modules to import before forking); a request is JSON (keyword
arguments of the function), never code. Where there is no ``fork`` (Windows), every
pass is a new interpreter instead: slower, the same figures.

Examples
--------
>>> sorted(JOBS)
['complexity']
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import tempfile
from typing import Any

from ..support.display import describe_exit
from ..errors import InternalError, MachineError

__all__ = ["PassServer", "JOBS", "serve"]

#: Job name -> (module, function, modules imported before forking). The complexity
#: job imports the parts of SymPy that the derivation and simplification import on
#: first use, so that neither the times nor the memory peaks of a pass include
#: importing modules.
JOBS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "complexity": ("reconkin.symbolic.complexity_pass", "one_pass",
                   ("reconkin.symbolic.complexity_pass", "reconkin.gkm", "reconkin.symbolic.simplify",
                    "reconkin.io", "reconkin.jacobian", "sympy", "sympy.combinatorics",
                    "sympy.tensor.tensor", "sympy.sets.setexpr")),
}


def _function(job: str):
    module, name, _ = JOBS[job]
    return getattr(importlib.import_module(module), name)


def _answer(job: str, request: dict) -> list:
    """``["ok", figures]``, ``["input", message]`` (bad input: a MachineError) or
    ``["error", message]`` (anything else); the server adds ``["ended", why]`` for a
    process that ended without an answer."""
    try:
        return ["ok", _function(job)(**request)]
    except MachineError as exc:
        return ["input", str(exc)]
    except BaseException as exc:                 # noqa: BLE001 (reported by the caller)
        return ["error", f"{type(exc).__name__}: {exc}"]


def _ended(status: int) -> str:
    """Why a pass's process ended without an answer, from its wait status."""
    return describe_exit(os.waitstatus_to_exitcode(status))


def serve(job: str) -> None:
    """The loop of a server (started by :class:`PassServer`): import, then for each
    request line on stdin fork a child that runs the pass, and write its answer as one
    JSON line on stdout. Ctrl-C ends the child quietly; the server ends when its stdin
    closes."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in JOBS[job][2]:
        importlib.import_module(name)
    _function(job)
    for line in sys.stdin:
        request = json.loads(line)
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:                                         # the child
            try:
                os.close(r)
                signal.signal(signal.SIGINT, signal.SIG_DFL)
                text = json.dumps(_answer(job, request))
                with os.fdopen(w, "w") as fh:
                    fh.write(text)
            finally:                                         # never back into the loop
                os._exit(0)
        os.close(w)
        with os.fdopen(r) as fh:
            text = fh.read()
        _, status = os.waitpid(pid, 0)
        if not text:
            text = json.dumps(["ended", _ended(status)])
        sys.stdout.write(text + "\n")
        sys.stdout.flush()


class PassServer:
    """A process that imports once and forks a fresh child for every pass.

    Parameters
    ----------
    job : str
        A key of :data:`JOBS`.

    Examples
    --------
    >>> with PassServer("complexity") as server:                      # doctest: +SKIP
    ...     server.run(kind="timed", target="pa10-6c", method="vector",
    ...                engine="sympy")["total_s"]
    0.46
    """

    def __init__(self, job: str) -> None:
        if job not in JOBS:
            raise MachineError(f"unknown job {job!r}: expected one of {', '.join(JOBS)}")
        self.job = job
        self._errors = tempfile.TemporaryFile(mode="w+")
        self._env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        self._proc = None
        if hasattr(os, "fork"):
            code = "import sys; from reconkin.symbolic.passes import serve; serve(sys.argv[1])"
            self._proc = subprocess.Popen([sys.executable, "-c", code, job],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          stderr=self._errors, text=True, env=self._env)

    def run(self, **request: Any) -> dict:
        """One pass in a fresh process: the job's function called with ``request``
        (JSON values); its result.

        Raises
        ------
        MachineError
            The pass met bad input, or its process ended without an answer (killed,
            out of memory): one line.
        InternalError
            The pass failed otherwise (a bug).
        """
        if self._proc is None:
            code = ("import json, sys; from reconkin.symbolic.passes import _answer; "
                    "print(json.dumps(_answer(sys.argv[1], json.loads(sys.argv[2]))))")
            done = subprocess.run([sys.executable, "-c", code, self.job, json.dumps(request)],
                                  capture_output=True, text=True, env=self._env)
            line = (done.stdout.strip().splitlines()[-1:] or [""])[0]
            self._errors.write(done.stderr)
        else:
            self._proc.stdin.write(json.dumps(request) + "\n")
            self._proc.stdin.flush()
            line = self._proc.stdout.readline()
        if not line:
            self._errors.seek(0)
            detail = self._errors.read().strip().splitlines()[-1:] or ["no message"]
            raise MachineError(f"the measurement server ended: {detail[0][:300]}")
        status, out = json.loads(line)
        if status == "input":          # bad input met in the pass
            raise MachineError(out)
        if status == "ended":
            raise MachineError(f"a measurement process {out}: nothing was measured")
        if status != "ok":
            raise InternalError(f"measurement process failed: {out[:500]}")
        return out

    def close(self) -> None:
        """End the server; idempotent."""
        if self._proc is not None:
            try:
                self._proc.stdin.close()
            except OSError:
                pass
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            self._proc.stdout.close()
            self._proc = None
        self._errors.close()

    def __enter__(self) -> "PassServer":
        return self

    def __exit__(self, kind, *exc) -> None:
        if kind is not None and self._proc is not None:    # interrupted: do not wait
            self._proc.kill()
        self.close()
