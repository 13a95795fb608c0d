"""The figure of a sweep: worst condition number against joint travel, every structure.

Feasible structures are filled dots, the others grey crosses; the Pareto front (the
rows marked ``pareto``: by default on reach fraction, worst condition and joint
travel, else on the criteria the ranking was made by) is drawn as a line through its
structures in order of travel. A structure with no pose reached, or a singular one
(infinite condition number), has no place on a log scale: the title counts them.

Examples
--------
>>> import os, tempfile
>>> rows = [{"code": "A", "feasible": True, "pareto": True, "worst_condition": 5.0,
...          "travel": 1.0}, {"code": "B", "feasible": False, "pareto": False,
...          "worst_condition": float("inf"), "travel": 0.0}]
>>> path = os.path.join(tempfile.mkdtemp(), "ranking.png")
>>> plot_ranking(rows, path, title="demo")
>>> os.path.getsize(path) > 0
True
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

from ..support.files import atomic_write

__all__ = ["plot_ranking"]


def _draw(rows: Sequence[dict], name: str, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    shown = [r for r in rows if math.isfinite(r["worst_condition"] or math.inf)]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for feasible, style in ((False, dict(marker="x", color="0.6", linestyle="none",
                                         label="not feasible")),
                            (True, dict(marker="o", color="tab:blue", linestyle="none",
                                        label="feasible"))):
        pts = [r for r in shown if bool(r["feasible"]) == feasible]
        ax.plot([r["travel"] for r in pts], [r["worst_condition"] for r in pts], **style)
    front = sorted((r for r in shown if r.get("pareto")), key=lambda r: r["travel"])
    if front:
        ax.plot([r["travel"] for r in front], [r["worst_condition"] for r in front],
                color="tab:red", drawstyle="steps-post", label="Pareto front")
    if shown:
        ax.set_yscale("log")
    ax.set_xlabel("joint travel (rad, and translational travel / geometry length)")
    ax.set_ylabel("worst condition number along the path")
    hidden = len(rows) - len(shown)
    ax.set_title(title + (f" ({hidden} not shown: no pose reached or singular)"
                          if hidden else ""), fontsize="medium")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(name, format=Path(name).suffix.lstrip(".").lower() or "png")
    plt.close(fig)


def plot_ranking(rows: Sequence[dict], path: str | os.PathLike, *, title: str = "",
                 option: str | None = None) -> None:
    """Draw the structures of a sweep and write the figure to ``path``, atomically.

    Parameters
    ----------
    rows : sequence of dict
        :attr:`reconkin.select.SweepResult.ranking` (summaries with ``feasible``,
        ``pareto``, ``worst_condition``, ``travel``), or ``Evaluation.summary()``
        dicts.
    path : path-like
        A file name whose suffix matplotlib writes (``.png``, ``.svg``, ``.pdf``).
    title : str
    option : str, optional
        The command-line option that named ``path``, for error messages.

    Raises
    ------
    MachineError
        ``path`` cannot be written (see :func:`reconkin.support.files.atomic_write`).
    """
    atomic_write(path, lambda name: _draw(rows, name, title), option=option)
