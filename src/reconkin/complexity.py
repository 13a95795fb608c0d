"""The complexity of the two Jacobian methods, measured: the paper's Table 3.

For a target (the unified CNC-R GKM, ``"gkm"``, or a concrete machine) and each
method (vector, eq. 14–17/19; Newton–Euler, eq. 8–11/18), :func:`measure` runs the
derivation and the exact simplification (:mod:`reconkin.simplify`, whose random-point
check is part of it) ``repeat`` times, each in a fresh Python process (cold caches,
clean memory figures), and records

- derivation time and simplification time (``time.perf_counter``);
- peak memory: Python allocations (``tracemalloc``, a separate pass) and the growth
  of the process's peak resident set (``VmHWM`` − ``VmRSS`` before the work);
- size of equations: operations (:mod:`reconkin.opcount`: additions,
  multiplications and functions, and their sum) raw, simplified, and after common
  subexpression elimination; number of non-zero entries;
- agreement of the two methods: ``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` at random points
  (paper eq. 21).

Timings are summarised by median and spread (min, max). :data:`PAPER_TABLE3` holds
the figures the paper published for Maple 16 — published, not measured here.
:func:`write_report` writes the result as Markdown or HTML (the conversion:
:mod:`reconkin.markdown_html`).

Examples
--------
>>> PAPER_TABLE3["vector"]["time_s"], PAPER_TABLE3["newton-euler"]["memory_mb"]
(22.26, 260.5)
"""

from __future__ import annotations

import base64
import io as _io
import json
import os
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from .errors import MachineError
from .files import atomic_write_text, check_writable, write_all
from .markdown_html import paragraphs_html, tables_html
from .progress import progress_bar
from .model import Machine
from .options import METHODS, check_engine, check_method

__all__ = ["PAPER_TABLE3", "PAPER_RATIO", "measure", "run_once", "sizes", "agreement",
           "table3_markdown", "write_report", "check_report", "REPORT_SUFFIXES", "summary"]

#: The paper's Table 3 (Maple 16), as published.
PAPER_TABLE3 = {
    "newton-euler": {"memory_mb": 260.5, "time_s": 56.27, "size": "Big",
                     "manual": "High", "overall": "High"},
    "vector": {"memory_mb": 90.67, "time_s": 22.26, "size": "Medium",
               "manual": "Low", "overall": "Medium"},
}
#: Newton–Euler time over vector time in the paper ("almost 2.5 times").
PAPER_RATIO = PAPER_TABLE3["newton-euler"]["time_s"] / PAPER_TABLE3["vector"]["time_s"]
#: The report formats of :func:`write_report`: Markdown (chart beside it) or HTML.
REPORT_SUFFIXES = (".md", ".html")

_NATIVE = {"vector": "base", "newton-euler": "end-effector"}


def _target(name: str) -> "str | Machine":
    if name == "gkm":
        return "gkm"
    from . import io
    m = io.load(name)
    return m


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


def run_once(target: str, method: str, engine: str) -> dict:
    """One repetition in this process: times, RSS growth, then a tracemalloc pass.

    Returns
    -------
    dict
        ``derive_s``, ``simplify_s``, ``total_s``, ``rss_mb`` (growth of the peak
        resident set), ``python_peak_mb`` (tracemalloc peak of a second, cache-cleared
        pass).
    """
    from sympy.core.cache import clear_cache
    if target != "gkm":
        _target(target)                    # load (and validate) outside the timing
    from . import gkm  # noqa: F401  (imports outside the measurement)
    from .engines import get_engine
    get_engine(engine)
    rss0 = _status_kb("VmRSS")
    _, _, d, s = _pipeline(target, method, engine)
    rss = (_status_kb("VmHWM") - rss0) / 1024
    clear_cache()
    gkm.gkm_symbols.cache_clear()
    tracemalloc.start()
    _pipeline(target, method, engine)
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return {"derive_s": d, "simplify_s": s, "total_s": d + s, "rss_mb": max(rss, 0.0),
            "python_peak_mb": peak}


def _fresh_run(target: str, method: str, engine: str) -> dict:
    """:func:`run_once` in a new Python process (cold caches, clean RSS)."""
    code = ("import json, sys; from reconkin.complexity import run_once; "
            "print(json.dumps(run_once(*sys.argv[1:4])))")
    out = subprocess.run([sys.executable, "-c", code, target, method, engine],
                         capture_output=True, text=True, env=os.environ.copy())
    if out.returncode != 0:
        raise RuntimeError(f"measurement process failed: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def sizes(target: str, method: str, engine: str = "sympy") -> dict:
    """Size of the equations of one method, by :func:`reconkin.opcount.count`: the
    totals raw, simplified and after CSE (``ops_raw``, ``ops_simplified``,
    ``ops_cse``), each form's additions, multiplications and functions
    (``operations``), and the non-zero entries."""
    from .opcount import count
    raw, simp, _, _ = _pipeline(target, method, engine)
    if target == "gkm":
        raw_sp = raw if engine == "sympy" else _pipeline(target, method, "sympy")[0]
        counts = [count(raw_sp, "raw"), count(list(simp.matrix()), "simplified"),
                  simp.operations()]
        nonzero = simp.nonzero()
    else:
        temps, (red,) = sp.cse(simp)
        counts = [count(raw, "raw"), count(simp, "simplified"),
                  count(red, "after CSE", temps)]
        nonzero = int(sum(1 for e in simp if e != 0))
    return {"ops_raw": counts[0].total, "ops_simplified": counts[1].total,
            "ops_cse": counts[2].total, "nonzero": nonzero,
            "operations": {c.form: c.as_dict() for c in counts}}


def agreement(target: str, n_points: int = 64, seed: int = 7) -> float:
    """``max |J_V − diag(⁰R_n, ⁰R_n)·J_NE|`` over random points (eq. 21), simplified forms."""
    from .simplify import evaluate
    rng = np.random.default_rng(seed)
    if target == "gkm":
        from . import gkm
        values = gkm.sampler()(n_points, rng)
        JV = np.array(gkm.unified_form("vector").evaluate(values)).T.reshape(-1, 6, 6)
        JN = np.array(gkm.unified_form("newton-euler").evaluate(values)).T.reshape(-1, 6, 6)
        R = np.array(evaluate(gkm.derive("vector")[1], values)).T.reshape(-1, 3, 3)
    else:
        from .simplify import _machine_sampler, simplify_machine_jacobian
        from .transforms import joint_symbols
        m = _target(target)
        values = _machine_sampler(m)(n_points, rng)
        JV = np.array(evaluate(list(simplify_machine_jacobian(
            m, m.symbolic_jacobian("vector", "base"))), values)).T.reshape(-1, 6, m.n)
        JN = np.array(evaluate(list(simplify_machine_jacobian(
            m, m.symbolic_jacobian("newton-euler", "end-effector"))), values)
        ).T.reshape(-1, 6, m.n)
        qs = np.array([values[q] for q in joint_symbols(m.n)]).T
        R = np.array([m.fkine_all(q)[-1][:3, :3] for q in qs])   # ⁰Rₙ of the DH chain
    conv = np.concatenate([R @ JN[:, :3], R @ JN[:, 3:]], axis=1)
    return float(np.abs(JV - conv).max())


def summary(values: list[float]) -> dict:
    """Median and spread (min, max) of repeated measurements."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def measure(target: str = "gkm", engines: tuple[str, ...] = ("sympy",), repeat: int = 3,
            progress: bool | None = None) -> dict:
    """Measure both methods on ``target`` with every engine in ``engines``.

    Parameters
    ----------
    target : str
        ``"gkm"`` or a machine (built-in name or file).
    engines : tuple of {"sympy", "symengine"}
        SymEngine applies to the unified GKM (concrete machines are built by the
        core in SymPy).
    repeat : int, default 3
        Repetitions (each in a fresh process); at least 3 for median and spread.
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
    from .engines import get_engine
    if repeat < 1:
        raise MachineError(f"--repeat must be at least 1, got {repeat}")
    name = target if target == "gkm" else _target(target).name
    if isinstance(engines, str) or not isinstance(engines, (tuple, list)):
        raise MachineError(f"engines must be a tuple of engine names, got "
                           f"{type(engines).__name__}")
    for e in engines:
        get_engine(e)
        if e != "sympy" and target != "gkm":
            raise MachineError(f"engine {e!r} applies to the 'gkm' target; machines are "
                               f"derived by the core in SymPy")
    jobs = [(e, m) for e in engines for m in METHODS]
    results: dict = {e: {} for e in engines}
    runs: dict = {job: [] for job in jobs}
    with progress_bar(len(jobs) * repeat, f"measuring {name}", enabled=progress,
                      unit="runs") as bar:
        for _ in range(repeat):
            for job in jobs:
                runs[job].append(_fresh_run(target, job[1], job[0]))
                bar.advance()
    for (e, m), rs in runs.items():
        entry = {k: summary([r[k] for r in rs]) for k in rs[0]}
        entry.update(sizes(target, m, e))
        results[e][m] = entry
    ratio = {e: results[e]["newton-euler"]["total_s"]["median"]
             / results[e]["vector"]["total_s"]["median"] for e in engines}
    return {"target": name, "repeat": repeat, "results": results,
            "agreement": agreement(target), "ratio": ratio, "paper": PAPER_TABLE3,
            "paper_ratio": PAPER_RATIO}


def _fmt(s: dict, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    return (f"{s['median'] * scale:.{digits}g} {unit} "
            f"({s['min'] * scale:.{digits}g}–{s['max'] * scale:.{digits}g})")


def _split(entry: dict) -> str:
    c = entry["operations"]["after CSE"]
    return f"{c['additions']} + {c['multiplications']} + {c['functions']}"


def table3_markdown(result: dict) -> str:
    """The measurement as a Markdown table shaped like the paper's Table 3."""
    lines = []
    P = result["paper"]
    for e, res in result["results"].items():
        ne, ve = res["newton-euler"], res["vector"]
        lines += [f"### {result['target']}, engine {e} (median, min–max of "
                  f"{result['repeat']} runs)", "",
                  "| | Newton–Euler (measured) | Vector (measured) | "
                  "Newton–Euler (Maple 16, published) | Vector (Maple 16, published) |",
                  "|---|---|---|---|---|",
                  f"| Consumed memory (peak Python allocations) | "
                  f"{_fmt(ne['python_peak_mb'], 'MB')} | {_fmt(ve['python_peak_mb'], 'MB')} | "
                  f"{P['newton-euler']['memory_mb']} MB | {P['vector']['memory_mb']} MB |",
                  f"| Process peak RSS growth | {_fmt(ne['rss_mb'], 'MB')} | "
                  f"{_fmt(ve['rss_mb'], 'MB')} | – | – |",
                  f"| Calculation time (derivation + simplification) | "
                  f"{_fmt(ne['total_s'], 'ms', 1e3)} | {_fmt(ve['total_s'], 'ms', 1e3)} | "
                  f"{P['newton-euler']['time_s']} s | {P['vector']['time_s']} s |",
                  f"| – derivation | {_fmt(ne['derive_s'], 'ms', 1e3)} | "
                  f"{_fmt(ve['derive_s'], 'ms', 1e3)} | – | – |",
                  f"| – simplification (with its random-point check) | "
                  f"{_fmt(ne['simplify_s'], 'ms', 1e3)} | {_fmt(ve['simplify_s'], 'ms', 1e3)}"
                  f" | – | – |",
                  f"| Size of equations: ops raw / simplified / after CSE | "
                  f"{ne['ops_raw']} / {ne['ops_simplified']} / {ne['ops_cse']} | "
                  f"{ve['ops_raw']} / {ve['ops_simplified']} / {ve['ops_cse']} | "
                  f"{P['newton-euler']['size']} | {P['vector']['size']} |",
                  f"| – after CSE: additions, multiplications, functions | "
                  f"{_split(ne)} | {_split(ve)} | – | – |",
                  f"| Non-zero entries | {ne['nonzero']} | {ve['nonzero']} | – | – |",
                  f"| Manual simplifications | none | none | "
                  f"{P['newton-euler']['manual']} | {P['vector']['manual']} |", "",
                  f"Newton–Euler / vector time ratio here: **{result['ratio'][e]:.2f}×** "
                  f"(the paper, Maple 16: {result['paper_ratio']:.2f}×, \"almost 2.5\").", ""]
    lines.append(f"Agreement of the methods, max |J_V − diag(⁰Rₙ, ⁰Rₙ)·J_NE| at 64 random "
                 f"points: {result['agreement']:.3g}.")
    return "\n".join(lines)


def _chart_png(result: dict) -> bytes:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metrics = [("total_s", "time (ms)", 1e3), ("python_peak_mb", "peak Python memory (MB)", 1),
               ("ops_cse", "operations after CSE", 1)]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    labels = [f"{m}\n{e}" for e in result["results"] for m in METHODS]
    for ax, (key, title, scale) in zip(axes, metrics):
        vals, errs = [], []
        for e, res in result["results"].items():
            for m in METHODS:
                v = res[m][key]
                if isinstance(v, dict):
                    vals.append(v["median"] * scale)
                    errs.append([(v["median"] - v["min"]) * scale,
                                 (v["max"] - v["median"]) * scale])
                else:
                    vals.append(v)
                    errs.append([0, 0])
        colors = ["tab:orange" if "newton" in lab else "tab:blue" for lab in labels]
        ax.bar(range(len(vals)), vals, yerr=np.array(errs).T, color=colors, capsize=3)
        ax.set_xticks(range(len(vals)), labels, fontsize=8)
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"{result['target']}: Newton–Euler vs vector method (median, min–max)")
    fig.tight_layout()
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def check_report(path: str | os.PathLike, *, option: str | None = "--report") -> list[Path]:
    """Check, before measuring, that a report can be written at ``path``.

    The suffix must be one of :data:`REPORT_SUFFIXES`; the report (and, for Markdown,
    the chart ``<stem>.png`` beside it) must name regular files or nothing yet, in a
    writable folder (:func:`reconkin.files.check_writable`).

    Returns
    -------
    list of Path
        The paths that :func:`write_report` will write, the report last.

    Raises
    ------
    MachineError
        One line naming ``option`` and the path.

    Examples
    --------
    >>> check_report("r.pdf")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: --report r.pdf: expected a file name ending in .md or .html
    >>> [p.name for p in check_report("r.md")]
    ['r.png', 'r.md']
    """
    check_writable(path, REPORT_SUFFIXES, option=option)
    path = Path(path)
    if path.suffix.lower() != ".md":
        return [path]
    chart = path.with_suffix(".png")
    check_writable(chart, option=f"{option} chart" if option else "chart")
    return [chart, path]


def write_report(result: dict, path: str | os.PathLike, *,
                 option: str | None = "--report") -> list[Path]:
    """Write a Markdown (``.md``) or HTML (``.html``) report with a bar chart.

    Markdown: the chart is written beside the report as ``<stem>.png``; HTML: embedded.
    The paths are checked first (:func:`check_report`); both files are written to
    temporary files and renamed, the report last (:func:`reconkin.files.write_all`),
    so an error leaves neither.

    Returns
    -------
    list of Path
        The files written, the report first.
    """
    paths = check_report(path, option=option)
    png = _chart_png(result)
    table = table3_markdown(result)
    intro = (f"# Complexity of the Jacobian methods: {result['target']}\n\n"
             "Measured here (each run in a fresh Python process) beside the paper's "
             "Table 3 (Filiposka, Djuric, ElMaraghy 2014), whose Maple 16 figures are "
             "published, not measured here. The simplification is exact and automatic and "
             "includes its check at random points.\n")
    if len(paths) == 2:
        chart, report = paths
        text = f"{intro}\n![bar chart]({chart.name})\n\n{table}\n"
        write_all([(chart, lambda name: Path(name).write_bytes(png)),
                   (report, lambda name: Path(name).write_text(text, encoding="utf-8"))],
                  option=[f"{option} chart" if option else "chart", option])
        return [report, chart]
    html = tables_html(table)
    b64 = base64.b64encode(png).decode()
    atomic_write_text(path, f"<!doctype html><html><head><meta charset='utf-8'><title>reconkin "
                            f"complexity</title></head><body>{paragraphs_html(intro)}"
                            f"<img alt='bar chart' src='data:image/png;base64,{b64}'>{html}"
                            f"</body></html>\n", option=option)
    return [Path(path)]
