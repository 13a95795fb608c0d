"""The complexity of the two Jacobian methods, measured: the paper's Table 3.

For a target (the unified CNC-R GKM, ``"gkm"``, or a concrete machine) and each
method (vector, eq. 14–17/19; Newton–Euler, eq. 8–11/18), :func:`measure` runs the
derivation and the exact simplification (:mod:`reconkin.symbolic.simplify`, whose random-point
check is part of it) ``repeat`` times, each in a process of its own (cold caches,
clean memory figures), and records

- derivation time and simplification time (``time.perf_counter``);
- peak memory: Python allocations (``tracemalloc``, in a separate traced pass, one
  per method) and the growth of the process's peak resident set over the timed pass
  (``VmHWM`` − ``VmRSS`` before the work);
- size of equations: operations (:mod:`reconkin.symbolic.opcount`: additions,
  multiplications and functions, and their sum) raw, simplified, and after common
  subexpression elimination; number of non-zero entries;
- agreement of the two methods: ``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` at random points
  (paper eq. 21).

Timings are summarised by median and spread (min, max). :data:`PAPER_TABLE3` holds
the figures the paper published for Maple 16 — published, not measured here.
:mod:`reconkin.symbolic.complexity_report` writes the result as Markdown or HTML.

Examples
--------
>>> PAPER_TABLE3["vector"]["time_s"], PAPER_TABLE3["newton-euler"]["memory_mb"]
(22.26, 260.5)
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

import numpy as np

from .complexity_pass import (pipeline, points_of, run_once, sizes, sizes_of,
                              target_of, timed_pass, traced_pass)
from ..errors import MachineError
from ..options import METHODS, short_repr
from ..support.parallel import cores
from ..support.progress import progress_bar

__all__ = ["PAPER_TABLE3", "PAPER_RATIO", "measure", "run_once", "sizes", "agreement",
           "REPORT_SUFFIXES", "summary",
           "timed_pass", "traced_pass", "sizes_of", "points_of", "agreement_of"]

#: The paper's Table 3 (Maple 16), as published.
PAPER_TABLE3 = {
    "newton-euler": {"memory_mb": 260.5, "time_s": 56.27, "size": "Big",
                     "manual": "High", "overall": "High"},
    "vector": {"memory_mb": 90.67, "time_s": 22.26, "size": "Medium",
               "manual": "Low", "overall": "Medium"},
}
#: Newton–Euler time over vector time in the paper ("almost 2.5 times").
PAPER_RATIO = PAPER_TABLE3["newton-euler"]["time_s"] / PAPER_TABLE3["vector"]["time_s"]
#: Most repetitions :func:`measure` takes (each is a process of its own).
MAX_REPEAT = 1000
#: The report formats of :func:`reconkin.symbolic.complexity_report.write_report`: Markdown (chart beside it) or HTML.
REPORT_SUFFIXES = (".md", ".html")


def _snapshot(target: Any) -> str | None:
    """The text the measurement processes load ``target`` from (checked), or None for
    the unified model and the built-ins: a machine file read once, a structure code
    under its geometry written out."""
    from .. import io
    if target == "gkm" or (type(target) is str and target in io.builtin_names()):
        return None
    if isinstance(target, io.StructureName):
        text = io.dumps(target.machine)
    else:
        text = io.read_text(Path(target))
    io.loads(text, origin=str(target))          # what is measured is a valid machine
    return text


def _server():
    """A :class:`reconkin.symbolic.passes.PassServer` of
    :func:`reconkin.symbolic.complexity_pass.one_pass`."""
    from .passes import PassServer
    return PassServer("complexity")


def _run(server, kind: str, target: str, method: str, engine: str, *, sizes: bool = False,
         points: bool = False, text: str | None = None) -> dict:
    """One pass on ``server``, its figures (the eq. 21 points as arrays)."""
    out = server.run(kind=kind, target=str(target), method=method, engine=engine,
                     sizes=sizes, points=points, text=text)
    if "points" in out:
        out["points"] = {k: None if v is None else np.array(v)
                         for k, v in out["points"].items()}
    return out


def agreement_of(vector: dict, newton_euler: dict) -> float:
    """``max |J_V − diag(⁰Rₙ, ⁰Rₙ)·J_NE|`` (eq. 21) from two :func:`points_of`."""
    R, JN = vector["R"], newton_euler["J"]
    conv = np.concatenate([R @ JN[:, :3], R @ JN[:, 3:]], axis=1)
    return float(np.abs(vector["J"] - conv).max())


def agreement(target: str, n_points: int = 64, seed: int = 7) -> float:
    """``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` over random points (eq. 21), simplified forms."""
    pts = {m: points_of(target, m, "sympy", pipeline(target, m, "sympy")[1], n_points, seed)
           for m in METHODS}
    return agreement_of(pts["vector"], pts["newton-euler"])


def summary(values: list[float]) -> dict:
    """Median and spread (min, max) of repeated measurements."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def measure(target: str = "gkm", engines: tuple[str, ...] = ("sympy",), repeat: int = 3,
            progress: bool | None = None) -> dict:
    """Measure both methods on ``target`` with every engine in ``engines``.

    Every pass runs in a process of its own, forked from a server that has imported
    the package and done nothing else: each starts with cold caches and clean memory
    figures, without paying for the imports. The timed passes run one at a time;
    the traced passes (peak Python allocations, one per method and engine, since
    tracing slows the work several times over and the figure does not vary) run
    beside them when there is a second core. The first timed pass of each method
    also counts the operations and evaluates the Jacobian for eq. 21.

    Parameters
    ----------
    target : str
        ``"gkm"`` or a machine (built-in name or file).
    engines : tuple of {"sympy", "symengine"}
        SymEngine applies to the unified GKM (concrete machines are built by the
        core in SymPy).
    repeat : int, default 3
        Timed repetitions; at least 3 for median and spread.
    progress : bool, optional
        A progress bar on stderr (:func:`reconkin.support.progress.progress_bar`): always
        (True), never (False), or only when stderr is a terminal (None, the default).

    Returns
    -------
    dict
        ``{"target", "repeat", "results": {engine: {method: {...}}}, "agreement",
        "ratio": {engine: NE/vector median total time}, "paper": PAPER_TABLE3}``.

    Raises
    ------
    MachineError
        Unknown target or engine, engine not installed, ``repeat`` < 1.
    """
    import queue
    import threading
    from .engines import check_installed
    if repeat < 1 or repeat > MAX_REPEAT:
        raise MachineError(f"--repeat must be 1 to {MAX_REPEAT}, got {short_repr(repeat)}")
    name = target if target == "gkm" else target_of(target).name
    text = _snapshot(target)
    if isinstance(engines, str) or not isinstance(engines, (tuple, list)):
        raise MachineError(f"engines must be a tuple of engine names, got "
                           f"{type(engines).__name__}")
    for e in engines:
        check_installed(e)
        if e != "sympy" and target != "gkm":
            raise MachineError(f"engine {e!r} applies to the 'gkm' target; machines are "
                               f"derived by the core in SymPy")
    jobs = [(e, m) for e in engines for m in METHODS]
    runs: dict = {job: [] for job in jobs}
    extras: dict = {}
    peaks: dict = {}
    done: queue.Queue = queue.Queue()
    traced_jobs: queue.SimpleQueue = queue.SimpleQueue()
    for job in sorted(jobs, key=lambda job: job[1] != "vector"):   # the longer first
        traced_jobs.put(job)

    def take_traced(server, report) -> None:
        while True:
            try:
                e, m = traced_jobs.get_nowait()
            except queue.Empty:
                return
            peaks[e, m] = _run(server, "traced", target, m, e, text=text)["python_peak_mb"]
            report()

    def second_lane(server) -> None:
        try:
            take_traced(server, lambda: done.put(None))
        except BaseException as exc:          # noqa: BLE001 (raised in the caller)
            done.put(exc)

    def drain(bar, block: bool = False) -> None:
        while True:
            try:
                item = done.get(block=block)
            except queue.Empty:
                return
            if isinstance(item, BaseException):
                raise item
            bar.advance()
            if block:
                return

    parallel = cores() > 1
    with _server() as first, (_server() if parallel else first) as second, \
            progress_bar(len(jobs) * (repeat + 1), f"measuring {name}", enabled=progress,
                         unit="runs") as bar:
        if parallel:                  # the traced passes, beside the timed ones
            threading.Thread(target=second_lane, args=(second,), daemon=True).start()
        for rep in range(repeat):     # the timed passes, one at a time
            for e, m in jobs:
                out = _run(first, "timed", target, m, e, sizes=rep == 0,
                           points=rep == 0 and e == engines[0], text=text)
                extras.setdefault((e, m), {}).update(
                    {k: out.pop(k) for k in ("sizes", "points") if k in out})
                runs[e, m].append(out)
                bar.advance()
                drain(bar)
        take_traced(first, bar.advance)       # what the second lane has not begun
        while len(peaks) < len(jobs):
            drain(bar, block=True)
        drain(bar)
    results: dict = {e: {} for e in engines}
    for (e, m), rs in runs.items():
        entry = {k: summary([r[k] for r in rs]) for k in rs[0]}
        entry["python_peak_mb"] = summary([peaks[e, m]])
        entry.update(extras[e, m]["sizes"])
        results[e][m] = entry
    ratio = {e: results[e]["newton-euler"]["total_s"]["median"]
             / results[e]["vector"]["total_s"]["median"] for e in engines}
    first = engines[0]
    return {"target": name, "repeat": repeat, "results": results,
            "agreement": agreement_of(extras[first, "vector"]["points"],
                                      extras[first, "newton-euler"]["points"]),
            "ratio": ratio, "paper": PAPER_TABLE3, "paper_ratio": PAPER_RATIO}
