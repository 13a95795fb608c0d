"""Images of singularity maps: the heat map, its singular curves, and safe writing.

:func:`plot_map` draws a :class:`~reconkin.singularity.maps.SingularityMap` as a heat
map (matplotlib, Agg backend) with the zero curves of every condition from
:func:`reconkin.singularity.singular_conditions` drawn over it (the zeros of det J of
the paper's Jacobian, eq. 14–17, or of its Gram determinant for n ≠ 6);
:func:`save_map` writes the image and the numbers, checked first
(:func:`check_outputs`) and renamed only once both are complete
(:mod:`reconkin.support.files`).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from ..support.display import figure_text
from ..errors import MachineError
from ..support.files import check_writable, write_all
from .maps import SingularityMap, _csv_writer, map_curves

__all__ = ["plot_map", "save_map", "check_outputs", "image_suffixes"]

_log = logging.getLogger("reconkin")


def image_suffixes() -> tuple[str, ...]:
    """The file-name endings matplotlib can write (``".png"``, ``".pdf"``, ``".svg"``, ...).

    Examples
    --------
    >>> {".png", ".pdf", ".svg"} <= set(image_suffixes())
    True
    """
    from matplotlib.figure import Figure
    return tuple(sorted("." + k for k in Figure().canvas.get_supported_filetypes()))


def check_outputs(image: str | os.PathLike, csv: str | os.PathLike | None = None, *,
                  options: tuple[str, str] = ("-o", "--csv")) -> None:
    """Check, before any work, that the image (and the CSV) of a map can be written.

    The image's suffix must be one matplotlib writes (:func:`image_suffixes`); both
    paths must name regular files (or nothing yet) in writable folders, and not the
    same file (:func:`reconkin.support.files.check_writable`).

    Raises
    ------
    MachineError
        Naming the option (``options``) and the path.

    Examples
    --------
    >>> check_outputs("map.txt")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: -o map.txt: expected a file name ending in ... .png, ...
    """
    target = check_writable(image, image_suffixes(), option=options[0])
    if csv is not None and check_writable(csv, option=options[1]) == target:
        raise MachineError(f"{options[1]} {os.fspath(csv)}: the same file as "
                           f"{options[0]} {os.fspath(image)}")


def plot_map(smap: SingularityMap, path: str | os.PathLike, report=None,
             fine: int = 400) -> None:
    """Draw ``smap`` as a heat map with a colour bar and write it to ``path`` (PNG, or any
    format matplotlib writes, from the suffix), atomically.

    The condition number is drawn as its base-10 logarithm (infinite at a singular
    pose: shown at the largest finite value). With ``report`` (numeric geometry), the
    zero curve of every condition that involves one of the two joints is drawn over
    the map, labelled with its class; the title names the task (its Jacobian's rows)
    and the source of the curves, det J (square task Jacobian) or the Gram
    determinant (n ≠ rows). A constant map (:attr:`SingularityMap.constant`) is
    drawn in one colour with its value on the colour bar, and its notes (e.g. every
    point singular) in the figure and logged as warnings (logger ``"reconkin"``).

    Raises
    ------
    MachineError
        A suffix matplotlib does not write, or a path that cannot be written (checked
        before drawing; see :func:`check_outputs`).
    """
    save_map(smap, path, report=report, fine=fine)


def save_map(smap: SingularityMap, image: str | os.PathLike,
             csv: str | os.PathLike | None = None, report=None, fine: int = 400, *,
             options: tuple[str, str] = ("-o", "--csv")) -> list[Path]:
    """Write the image of ``smap`` (see :func:`plot_map`) and, with ``csv``, its numbers
    (see :func:`write_csv`): both paths checked first, both rendered to temporary files,
    then both renamed — an error leaves neither file written.

    Returns
    -------
    list of Path
        The files written.
    """
    check_outputs(image, csv, options=options)
    fmt = Path(image).suffix.lstrip(".").lower()
    with np.errstate(all="ignore"):       # curves of factors evaluated where they blow up
        fig = _figure(smap, report, fine)
    if smap.singular_everywhere:
        for note in smap.notes:
            _log.warning("reconkin: warning: %s", note)
    import matplotlib.pyplot as plt
    try:
        items = [(image, lambda name: fig.savefig(name, format=fmt))]
        if csv is not None:
            items.append((csv, _csv_writer(smap)))
        return write_all(items, option=list(options[:len(items)]))
    finally:
        plt.close(fig)


def _figure(smap: SingularityMap, report, fine: int):
    """The matplotlib figure of ``smap``: the field, the singular curves of ``report``
    (when given) with their legend, the axis labels and the title."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    I, J = smap.joints
    label = _measure_label(smap)
    fig, ax = plt.subplots(figsize=(8, 6.4), dpi=110)
    _draw_field(fig, ax, smap, label)
    handles = _draw_curves(ax, smap, report, fine) if report is not None else []
    if handles:
        leg = ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.75)
        leg.get_frame().set_facecolor("0.25")
        for text in leg.get_texts():
            text.set_color("white")
    ax.set_xlabel(f"q{I} [{figure_text(smap.axis_unit(0), 20)}]")
    ax.set_ylabel(f"q{J} [{figure_text(smap.axis_unit(1), 20)}]")
    ax.set_title(_title(smap, label, bool(handles)), fontsize=10)
    fig.tight_layout()
    return fig


def _draw_field(fig, ax, smap: SingularityMap, label: str) -> None:
    """The measure as an image with its colour bar: a constant map in one colour with
    its value and notes; the condition number as its base-10 logarithm."""
    data = smap.values
    extent = (smap.x[0], smap.x[-1], smap.y[0], smap.y[-1])
    bar_label = f"{label} (L = {smap.length:g} {figure_text(smap.machine.length_unit, 20)})"
    if smap.constant is not None:
        # a constant field: one colour and its value, not rounding noise stretched
        # over the whole colour scale
        im = ax.imshow(np.zeros_like(data), origin="lower", aspect="auto", cmap="viridis",
                       vmin=-1.0, vmax=1.0, extent=extent)
        bar = fig.colorbar(im, ax=ax, label=bar_label, ticks=[0.0])
        bar.ax.set_yticklabels([f"{smap.constant:.6g}"])
        ax.text(0.5, 0.5, "\n".join(_wrap(n, 60) for n in smap.notes),
                transform=ax.transAxes, ha="center", va="center", fontsize=9,
                color="white", bbox=dict(facecolor="0.2", alpha=0.8, edgecolor="none"))
        return
    if smap.measure == "condition":
        finite = np.isfinite(data)
        top = data[finite].max() if finite.any() else 1.0
        data = np.log10(np.where(finite, data, top))
    im = ax.imshow(data, origin="lower", aspect="auto", cmap="viridis", extent=extent)
    fig.colorbar(im, ax=ax, label=bar_label)


def _draw_curves(ax, smap: SingularityMap, report, fine: int) -> list:
    """The zero curve of each condition that crosses the slice (:func:`map_curves`);
    returns their legend handles, labelled with the class."""
    from matplotlib.lines import Line2D

    handles = []
    for k, (cond, X, Y, Z) in enumerate(map_curves(smap, report, fine)):
        finite = Z[np.isfinite(Z)]
        if not (finite.size and finite.min() <= 0 <= finite.max()):
            continue
        style, colour = _STYLES[k % len(_STYLES)], _COLOURS[k % len(_COLOURS)]
        ax.contour(X, Y, Z, levels=[0.0], colors=[colour], linestyles=[style],
                   linewidths=1.8)
        handles.append(Line2D([], [], color=colour, linestyle=style, linewidth=1.8,
                              label=f"{cond.cls}: {cond}"))
    return handles


def _title(smap: SingularityMap, label: str, curves: bool) -> str:
    """The title: machine, measure, the fixed joints, the source of the curves, and a
    warning for a map singular everywhere or constant."""
    m = smap.machine
    I, J = smap.joints
    others = ", ".join(
        f"q{k + 1}={np.degrees(v) if m.joints[k].is_rotational else v:.4g}"
        f"{'°' if m.joints[k].is_rotational else ' ' + figure_text(m.length_unit, 20)}"
        for k, v in enumerate(smap.fixed) if k + 1 not in (I, J))
    rows = smap.rows
    source = ("det J" if m.n == rows else
              f"the Gram determinant {'det(JᵀJ)' if m.n < rows else 'det(JJᵀ)'}")
    task = (f" [{smap.task} task, J {rows}×{m.n}]" if smap.task is not None
            else f" [J {rows}×{m.n}]")
    title = (f"{figure_text(m.name)}: {label} over q{I}, q{J}{task}\n{others}"
             + (f"; singular curves: zeros of {source}" if curves else ""))
    if smap.singular_everywhere:
        title += "\nWARNING: every point is singular"
    elif smap.constant is not None:
        title += f"\nconstant: {smap.constant:.6g}"
    return title


def _measure_label(smap: SingularityMap) -> str:
    """The colour-bar name of the measure; the manipulability says which determinant
    it is the root of (``det(ĴĴᵀ)`` for n ≥ rows, ``det(ĴᵀĴ)`` for n < rows, Ĵ the
    scaled (task) Jacobian; ``|det Ĵ|`` when square)."""
    if smap.measure == "manipulability":
        n, rows = smap.machine.n, smap.rows
        if n == rows and smap.task is not None:
            return "manipulability |det Ĵ|"
        return ("manipulability sqrt(det(Ĵ Ĵᵀ))" if n >= rows
                else "manipulability sqrt(det(Ĵᵀ Ĵ))")
    if smap.measure == "condition":
        return "condition number" if smap.constant is not None else "log10 condition number"
    return smap.measure


def _wrap(text: str, width: int) -> str:
    """``text`` broken into lines of at most ``width`` characters."""
    import textwrap
    return "\n".join(textwrap.wrap(text, width))


_STYLES = ("-", "--", "-.", ":")
_COLOURS = ("white", "red", "orange", "cyan", "magenta", "yellow")
