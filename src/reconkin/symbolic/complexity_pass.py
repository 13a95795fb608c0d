"""One pass of the complexity measurement (:mod:`reconkin.symbolic.complexity`), in this process.

A pass derives a target's Jacobian by one method and simplifies it exactly
(:mod:`reconkin.symbolic.simplify`): :func:`timed_pass` times it and measures the growth of the
peak resident set, :func:`traced_pass` measures the peak of Python allocations;
:func:`sizes_of` and :func:`points_of` measure the forms it made. :func:`one_pass` is
the job that :mod:`reconkin.symbolic.passes` runs in a fresh process for every pass.
"""

from __future__ import annotations

import time
import tracemalloc
from typing import Any

import numpy as np

from ..model import MachineModel as Machine
from ..options import check_engine, check_method

__all__ = ["timed_pass", "traced_pass", "run_once", "one_pass", "sizes_of", "sizes",
           "points_of", "pipeline", "target_of"]

_NATIVE = {"vector": "base", "newton-euler": "end-effector"}


#: In a measurement process: the text of each target's machine file as the parent read
#: it once for the whole measurement (``reconkin.symbolic.complexity._snapshot``), so that every
#: pass measures the same machine even if the file changes meanwhile.
_SNAPSHOTS: dict[str, str] = {}


def target_of(name: str) -> "str | Machine":
    """The target a pass measures: ``"gkm"``, or the machine ``name`` names (loaded
    from the text the parent read, if it sent one)."""
    if name == "gkm":
        return "gkm"
    from .. import io
    text = _SNAPSHOTS.get(name)
    return io.load(name) if text is None else io.loads(text, origin=str(name))


def pipeline(target: str, method: str, engine: str) -> tuple[Any, Any, float, float]:
    """Derive then simplify: ``(raw, simplified, derive_s, simplify_s)``."""
    check_method(method)
    check_engine(engine)
    t0 = time.perf_counter()
    if target == "gkm":
        from .. import gkm
        from .engines import get_engine
        from .simplify import simplify_unified
        raw, _ = gkm.derive(method, engine)
        t1 = time.perf_counter()
        eng = get_engine(engine)
        simp = simplify_unified(raw, gkm.gkm_identities(gkm.gkm_symbols(engine), eng), eng,
                                gkm.sampler(engine))
    else:
        from .simplify import simplify_machine_jacobian
        m = target_of(target)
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
        target_of(target)                    # load (and validate) outside the timing
    from .. import gkm  # noqa: F401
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
    raw, simp, d, s = pipeline(target, method, engine)
    rss = (_status_kb("VmHWM") - rss0) / 1024
    return ({"derive_s": d, "simplify_s": s, "total_s": d + s, "rss_mb": max(rss, 0.0)},
            raw, simp)


def traced_pass(target: str, method: str, engine: str) -> float:
    """Peak Python allocations (MiB, ``tracemalloc``) of the pipeline, caches cleared
    first. Tracing slows the work several times over, so it is never the timed pass."""
    from sympy.core.cache import clear_cache
    from .. import gkm
    _preload(target, engine)
    clear_cache()
    gkm.gkm_symbols.cache_clear()
    tracemalloc.start()
    try:
        pipeline(target, method, engine)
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


def one_pass(kind: str, target: str, method: str, engine: str, sizes: bool = False,
             points: bool = False, text: str | None = None) -> dict:
    """One pass of a measurement process, as JSON-ready figures; after the timing,
    the :func:`sizes_of` and :func:`points_of` of its forms when asked. ``text``: the
    target's machine file as the parent read it."""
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


def sizes_of(target: str, method: str, engine: str, raw: Any, simp: Any) -> dict:
    """:func:`sizes` of forms already derived and simplified."""
    from .opcount import count
    if target == "gkm":
        raw_sp = raw if engine == "sympy" else pipeline(target, method, "sympy")[0]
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
    """Size of the equations of one method, by :func:`reconkin.symbolic.opcount.count`: the
    totals raw, simplified and after CSE (``ops_raw``, ``ops_simplified``,
    ``ops_cse``), each form's additions, multiplications and functions
    (``operations``), and the non-zero entries."""
    raw, simp, _, _ = pipeline(target, method, engine)
    return sizes_of(target, method, engine, raw, simp)


def _values(target: str, engine: str, n_points: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    if target == "gkm":
        from .. import gkm
        return gkm.sampler(engine)(n_points, rng)
    from .pointwise import machine_sampler
    return machine_sampler(target_of(target))(n_points, rng)


def points_of(target: str, method: str, engine: str, simp: Any, n_points: int = 64,
              seed: int = 7) -> dict:
    """The simplified Jacobian of one method at seeded random points (``"J"``, shape
    ``(n_points, 6, n)``) and, for the vector method, ``⁰Rₙ`` there (``"R"``): what
    :func:`agreement_of` compares."""
    from .pointwise import evaluate
    values = _values(target, engine, n_points, seed)
    if target == "gkm":
        from .. import gkm
        J = np.array(simp.evaluate(values)).T.reshape(n_points, 6, 6)
        R = (np.array(evaluate(gkm.derive("vector", engine)[1], values)).T
             .reshape(n_points, 3, 3) if method == "vector" else None)
    else:
        from ..transforms import joint_symbols
        m = target_of(target)
        J = np.array(evaluate(list(simp), values)).T.reshape(n_points, 6, m.n)
        qs = np.array([values[q] for q in joint_symbols(m.n)]).T
        R = (np.array([m.fkine_all(q)[-1][:3, :3] for q in qs])   # ⁰Rₙ of the DH chain
             if method == "vector" else None)
    return {"J": J, "R": R}
