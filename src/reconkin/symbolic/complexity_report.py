"""The paper's Table 3, measured, as people read it: Markdown, a chart, an HTML report.

:func:`table3_markdown` sets a result of :func:`reconkin.symbolic.complexity.measure` beside
the figures the paper published for Maple 16 (:data:`reconkin.symbolic.complexity.PAPER_TABLE3`);
:func:`write_report` writes it as Markdown (the chart as a PNG beside it) or HTML
(the conversion: :mod:`reconkin.symbolic.markdown_html`), checked first and written atomically.
"""

from __future__ import annotations

import base64
import io as _io
import os
from pathlib import Path

import numpy as np

from .complexity import REPORT_SUFFIXES
from ..support.display import figure_text, one_line
from ..support.files import atomic_write_text, check_writable, write_all
from .markdown_html import paragraphs_html, tables_html
from ..options import METHODS

__all__ = ["table3_markdown", "check_report", "write_report"]


def _fmt(s: dict, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    if s["n"] == 1:
        return f"{s['median'] * scale:.{digits}g} {unit}"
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
        lines += [f"### {one_line(result['target'])}, engine {e} (median, min–max of "
                  f"{result['repeat']} runs)", "",
                  "| | Newton–Euler (measured) | Vector (measured) | "
                  "Newton–Euler (Maple 16, published) | Vector (Maple 16, published) |",
                  "|---|---|---|---|---|",
                  f"| Consumed memory (peak Python allocations, one traced pass) | "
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
    """Time and memory beside the paper's Maple 16 figures (log scale: they differ by
    about a thousand times), and the operation counts (which do not vary between
    runs, so they have no error bars)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paper = result["paper"]
    panels = [("total_s", "time_s", "calculation time (s)"),
              ("python_peak_mb", "memory_mb", "consumed memory (MB)"),
              ("ops_cse", None, "operations after CSE")]
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.8))
    for ax, (key, paper_key, title) in zip(axes, panels):
        labels, vals, errs, colors = [], [], [], []
        for e, res in result["results"].items():
            for m in METHODS:
                v = res[m][key]
                labels.append(f"{m}\n{e}")
                colors.append("tab:orange" if m == "newton-euler" else "tab:blue")
                if isinstance(v, dict) and v["n"] > 1:         # repeated: a spread
                    errs.append((len(vals), v["median"], v["median"] - v["min"],
                                 v["max"] - v["median"]))
                vals.append(v["median"] if isinstance(v, dict) else v)
        if paper_key is not None:
            for m in METHODS:
                labels.append(f"{m}\nMaple 16")
                vals.append(paper[m][paper_key])
                colors.append("navajowhite" if m == "newton-euler" else "lightsteelblue")
            ax.set_yscale("log")
        ax.bar(range(len(vals)), vals, color=colors)
        if errs:
            i, mid, lo, hi = np.array(errs).T
            ax.errorbar(i, mid, yerr=[lo, hi], fmt="none", ecolor="black", capsize=3)
        ax.set_xticks(range(len(vals)), labels, fontsize=7)
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"{figure_text(result['target'])}: Newton–Euler vs vector method, measured "
                 f"(median, min–max of {result['repeat']}) and published")
    fig.tight_layout()
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def check_report(path: str | os.PathLike, *, option: str | None = "--report") -> list[Path]:
    """Check, before measuring, that a report can be written at ``path``.

    The suffix must be one of :data:`REPORT_SUFFIXES`; the report (and, for Markdown,
    the chart ``<stem>.png`` beside it) must name regular files or nothing yet, in a
    writable folder (:func:`reconkin.support.files.check_writable`).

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
    temporary files and renamed, the report last (:func:`reconkin.support.files.write_all`),
    so an error leaves neither.

    Returns
    -------
    list of Path
        The files written, the report first.
    """
    paths = check_report(path, option=option)
    png = _chart_png(result)
    table = table3_markdown(result)
    intro = (f"# Complexity of the Jacobian methods: {one_line(result['target'])}\n\n"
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
