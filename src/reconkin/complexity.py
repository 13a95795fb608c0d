"""The complexity of the two Jacobian methods, measured: the paper's Table 3.

For a target (the unified CNC-R GKM, ``"gkm"``, or a concrete machine) and each
method (vector, eq. 14–17/19; Newton–Euler, eq. 8–11/18), :func:`measure` runs the
derivation and the exact simplification (:mod:`reconkin.simplify`, whose random-point
check is part of it) ``repeat`` times, each in a process of its own (cold caches,
clean memory figures), and records

- derivation time and simplification time (``time.perf_counter``);
- peak memory: Python allocations (``tracemalloc``, in a separate traced pass, one
  per method) and the growth of the process's peak resident set over the timed pass
  (``VmHWM`` − ``VmRSS`` before the work);
- size of equations: operations (:mod:`reconkin.opcount`: additions,
  multiplications and functions, and their sum) raw, simplified, and after common
  subexpression elimination; number of non-zero entries;
- agreement of the two methods: ``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` at random points
  (paper eq. 21).

Timings are summarised by median and spread (min, max). :data:`PAPER_TABLE3` holds
the figures the paper published for Maple 16 — published, not measured here.
:mod:`reconkin.complexity_report` writes the result as Markdown or HTML.

Examples
--------
>>> PAPER_TABLE3["vector"]["time_s"], PAPER_TABLE3["newton-euler"]["memory_mb"]
(22.26, 260.5)
"""

from __future__ import annotations

import statistics
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

from .errors import MachineError
from .progress import progress_bar
from .model import MachineModel as Machine
from .options import METHODS, check_engine, check_method, short_repr
from .parallel import cores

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
#: The report formats of :func:`reconkin.complexity_report.write_report`: Markdown (chart beside it) or HTML.
REPORT_SUFFIXES = (".md", ".html")

_NATIVE = {"vector": "base", "newton-euler": "end-effector"}


#: In a measurement process: the text of each target's machine file as the parent read
#: it once for the whole measurement (:func:`_snapshot`), so that every pass measures
#: the same machine even if the file changes meanwhile.
_SNAPSHOTS: dict[str, str] = {}


def _target(name: str) -> "str | Machine":
    if name == "gkm":
        return "gkm"
    from . import io
    text = _SNAPSHOTS.get(name)
    return io.load(name) if text is None else io.loads(text, origin=str(name))


def _snapshot(target: Any) -> str | None:
    """The text the measurement processes load ``target`` from (checked), or None for
    the unified model and the built-ins: a machine file read once, a structure code
    under its geometry written out."""
    from . import io
    if target == "gkm" or (type(target) is str and target in io.builtin_names()):
        return None
    if isinstance(target, io.StructureName):
        text = io.dumps(target.machine)
    else:
        text = io.read_text(Path(target))
    io.loads(text, origin=str(target))          # what is measured is a valid machine
    return text


def _pipeline(target: str, method: str, engine: str) -> tuple[Any, Any, float, float]:
    """Derive then simplify; returns (raw, simplified, derive_s, simplify_s)."""
    check_method(method)
    check_engine(engine)
    t0 = time.perf_counter()
    if target == "gkm":
        from . import gkm
        from .engines import get_engine
        from .simplify import simplify_unified
        raw, _ = gkm.derive(method, engine)
        t1 = time.perf_counter()
        eng = get_engine(engine)
        simp = simplify_unified(raw, gkm.gkm_identities(gkm.gkm_symbols(engine), eng), eng,
                                gkm.sampler(engine))
    else:
        from .simplify import simplify_machine_jacobian
        m = _target(target)
        t0 = time.perf_counter()
        raw = m.symbolic_jacobian(method, _NATIVE[method])
        t1 = time.perf_counter()
        simp = simplify_machine_jacobian(m, raw)
    t2 = time.perf_counter()
    return raw, simp, t1 - t0, t2 - t1


def _status_kb(key: str) -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return float(line.split()[1])
    raise RuntimeError(f"{key} not in /proc/self/status")


def _reset_peak_rss() -> None:
    """Make ``VmHWM`` the current resident set (Linux ``clear_refs``), so a process
    forked from a larger one measures its own peak; silently a no-op elsewhere."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        pass


def _preload(target: str, engine: str) -> None:
    """Imports and loading outside the measurement."""
    if target != "gkm":
        _target(target)                    # load (and validate) outside the timing
    from . import gkm  # noqa: F401
    from .engines import get_engine
    get_engine(engine)


def timed_pass(target: str, method: str, engine: str) -> tuple[dict, Any, Any]:
    """The timed pass of one repetition in this process.

    Returns
    -------
    figures : dict
        ``derive_s``, ``simplify_s``, ``total_s``, ``rss_mb`` (growth of the peak
        resident set over the pass).
    raw, simplified
        The two forms, for :func:`sizes_of` and :func:`points_of`.
    """
    _preload(target, engine)
    _reset_peak_rss()
    rss0 = _status_kb("VmRSS")
    raw, simp, d, s = _pipeline(target, method, engine)
    rss = (_status_kb("VmHWM") - rss0) / 1024
    return ({"derive_s": d, "simplify_s": s, "total_s": d + s, "rss_mb": max(rss, 0.0)},
            raw, simp)


def traced_pass(target: str, method: str, engine: str) -> float:
    """Peak Python allocations (MiB, ``tracemalloc``) of the pipeline, caches cleared
    first. Tracing slows the work several times over, so it is never the timed pass."""
    from sympy.core.cache import clear_cache
    from . import gkm
    _preload(target, engine)
    clear_cache()
    gkm.gkm_symbols.cache_clear()
    tracemalloc.start()
    try:
        _pipeline(target, method, engine)
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def run_once(target: str, method: str, engine: str) -> dict:
    """One repetition in this process: :func:`timed_pass`, then :func:`traced_pass`.

    Returns
    -------
    dict
        ``derive_s``, ``simplify_s``, ``total_s``, ``rss_mb`` (growth of the peak
        resident set), ``python_peak_mb`` (tracemalloc peak of a second, cache-cleared
        pass).
    """
    figures, _, _ = timed_pass(target, method, engine)
    figures["python_peak_mb"] = traced_pass(target, method, engine)
    return figures


def _one_pass(kind: str, target: str, method: str, engine: str, sizes: bool = False,
              points: bool = False, text: str | None = None) -> dict:
    """One pass of a measurement process, as JSON-ready figures; after the timing,
    the :func:`sizes_of` and :func:`points_of` of its forms when asked. ``text``: the
    target's machine file as :func:`_snapshot` read it."""
    if text is not None:
        _SNAPSHOTS[target] = text
    if kind == "traced":
        return {"python_peak_mb": traced_pass(target, method, engine)}
    out, raw, simp = timed_pass(target, method, engine)
    if sizes:
        out["sizes"] = sizes_of(target, method, engine, raw, simp)
    if points:
        out["points"] = {k: None if v is None else v.tolist()
                         for k, v in points_of(target, method, engine, simp).items()}
    return out


def _server():
    """A :class:`reconkin.passes.PassServer` of :func:`_one_pass`."""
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


def sizes_of(target: str, method: str, engine: str, raw: Any, simp: Any) -> dict:
    """:func:`sizes` of forms already derived and simplified."""
    from .opcount import count
    if target == "gkm":
        raw_sp = raw if engine == "sympy" else _pipeline(target, method, "sympy")[0]
        counts = [count(raw_sp, "raw"), count(list(simp.matrix()), "simplified"),
                  simp.operations()]
        nonzero = simp.nonzero()
    else:
        import sympy as sp
        temps, (red,) = sp.cse(simp)
        counts = [count(raw, "raw"), count(simp, "simplified"),
                  count(red, "after CSE", temps)]
        nonzero = int(sum(1 for e in simp if e != 0))
    return {"ops_raw": counts[0].total, "ops_simplified": counts[1].total,
            "ops_cse": counts[2].total, "nonzero": nonzero,
            "operations": {c.form: c.as_dict() for c in counts}}


def sizes(target: str, method: str, engine: str = "sympy") -> dict:
    """Size of the equations of one method, by :func:`reconkin.opcount.count`: the
    totals raw, simplified and after CSE (``ops_raw``, ``ops_simplified``,
    ``ops_cse``), each form's additions, multiplications and functions
    (``operations``), and the non-zero entries."""
    raw, simp, _, _ = _pipeline(target, method, engine)
    return sizes_of(target, method, engine, raw, simp)


def _values(target: str, engine: str, n_points: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    if target == "gkm":
        from . import gkm
        return gkm.sampler(engine)(n_points, rng)
    from .simplify import _machine_sampler
    return _machine_sampler(_target(target))(n_points, rng)


def points_of(target: str, method: str, engine: str, simp: Any, n_points: int = 64,
              seed: int = 7) -> dict:
    """The simplified Jacobian of one method at seeded random points (``"J"``, shape
    ``(n_points, 6, n)``) and, for the vector method, ``⁰Rₙ`` there (``"R"``): what
    :func:`agreement_of` compares."""
    from .simplify import evaluate
    values = _values(target, engine, n_points, seed)
    if target == "gkm":
        from . import gkm
        J = np.array(simp.evaluate(values)).T.reshape(n_points, 6, 6)
        R = (np.array(evaluate(gkm.derive("vector", engine)[1], values)).T
             .reshape(n_points, 3, 3) if method == "vector" else None)
    else:
        from .transforms import joint_symbols
        m = _target(target)
        J = np.array(evaluate(list(simp), values)).T.reshape(n_points, 6, m.n)
        qs = np.array([values[q] for q in joint_symbols(m.n)]).T
        R = (np.array([m.fkine_all(q)[-1][:3, :3] for q in qs])   # ⁰Rₙ of the DH chain
             if method == "vector" else None)
    return {"J": J, "R": R}


def agreement_of(vector: dict, newton_euler: dict) -> float:
    """``max |J_V − diag(⁰Rₙ, ⁰Rₙ)·J_NE|`` (eq. 21) from two :func:`points_of`."""
    R, JN = vector["R"], newton_euler["J"]
    conv = np.concatenate([R @ JN[:, :3], R @ JN[:, 3:]], axis=1)
    return float(np.abs(vector["J"] - conv).max())


def agreement(target: str, n_points: int = 64, seed: int = 7) -> float:
    """``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` over random points (eq. 21), simplified forms."""
    pts = {m: points_of(target, m, "sympy", _pipeline(target, m, "sympy")[1], n_points, seed)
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
        A progress bar on stderr (:func:`reconkin.progress.progress_bar`): always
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
    name = target if target == "gkm" else _target(target).name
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
