"""The plot of a posted program (:func:`reconkin.machining.post.post`): the rotary axes
in degrees and the linear axes in the machine's length unit on panels of their own,
each axis named by its word (``C``, ``A``, ``X`` …) with its limits dashed in its
colour, the tool tip's feed, and the program's events as vertical lines by kind,
against the block number (block 1 the first, as the command line's text and JSON
count).

The feed panel shows the feed of the tool tip along the programmed path in the
length unit per minute for every feed block (``G1``): for a ``G94`` block its F word;
for a ``G93`` block (inverse time, F = 1 / minutes) the equivalent tip feed, the tip's
path over the block (the chord between the tip positions at the block's ends, the
forward kinematics of the axis values) divided by the block's time. Rapids (``G0``)
leave a gap.

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.machining.post import post
>>> from reconkin.pictures.figures import agg_figure
>>> m = reconkin.load("five-axis-table-table")
>>> t = np.linspace(-1, 1, 21)
>>> P = np.stack([60 * t, np.full(21, 10.0), 150 + 5 * np.cos(t)], 1)
>>> A = np.stack([np.sin(0.3 * t), np.full(21, 0.1), np.cos(0.3 * t)], 1)
>>> r = post(m, P, A / np.linalg.norm(A, axis=1, keepdims=True))
>>> fig = program_figure(m, r, agg_figure())
>>> [ax.get_ylabel() for ax in fig.axes]
['rotary axes [deg]', 'linear axes [mm]', 'tip feed [mm/min]']
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..support.display import figure_text, one_line
from ..support.files import atomic_write
from .figures import agg_figure, check_output, pyplot
from .path_plot import EVENT_STYLES, UNREACHED, _groups, _joints, _unit, _vertical_lines

__all__ = ["program_figure", "write_program_figure", "save_program_figure",
           "PROGRAM_EVENT_STYLES", "tip_feed"]

#: How each kind of event of a program (:class:`reconkin.machining.post.PostEvent`)
#: is drawn: colour and line style of its vertical lines, at the event's first block
#: (a stretch of blocks is shaded lightly too).
PROGRAM_EVENT_STYLES = {
    "pole": ("magenta", "-."),
    "rewind": EVENT_STYLES["rewind"],
    "branch-change": EVENT_STYLES["branch-change"],
    "feed-limited": ("goldenrod", ":"),
    "not-reached": (UNREACHED, "-"),
    "over-tolerance": ("darkorange", "--"),
}


def tip_feed(machine: Machine, result) -> np.ndarray:
    """The tool tip's feed of each block (length unit per minute, shape (M,)): a
    ``G94`` block's F word; for a ``G93`` block the tip's chord over the block
    (:meth:`~reconkin.model.MachineModel.fkine_batch` of the axis values at its ends)
    over the block's time; NaN for a rapid or a block of no time."""
    tip = machine.fkine_batch(np.asarray(result.q, dtype=float), backend="reference")[:, :3, 3]
    chord = np.concatenate([[0.0], np.linalg.norm(np.diff(tip, axis=0), axis=1)])
    feed_block = np.array(result.motion) == "G1"
    time = np.asarray(result.time, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        equivalent = np.where(time > 0, chord / time, np.nan)
    inverse = np.asarray(result.inverse, dtype=bool)
    return np.where(feed_block, np.where(inverse, equivalent, result.feed), np.nan)


def _events(ax, result, base: int) -> None:
    """The events on ``ax``: one line collection per kind, at each event's first
    block, and each stretch of more than one block shaded in its kind's colour."""
    for kind, (colour, style) in PROGRAM_EVENT_STYLES.items():
        chosen = [e for e in result.events if e.kind == kind]
        if not chosen:
            continue
        _vertical_lines(ax, np.array([e.first for e in chosen]) + base, colour, style,
                        kind, f"event:{kind}")
        for e in chosen:
            if e.last > e.first:
                ax.axvspan(e.first + base, e.last + base, color=colour, alpha=0.08,
                           linewidth=0, gid=f"stretch:{kind}")


def _feed(ax, machine: Machine, result, x: np.ndarray) -> None:
    """The tip feed, ``G94`` and ``G93`` blocks drawn apart, named in the legend."""
    f = tip_feed(machine, result)
    inverse = np.asarray(result.inverse, dtype=bool)
    ax.plot(x, f, color="0.6", linewidth=0.8, gid="feed")
    for mask, marker, label in ((~inverse, "o", "G94: F"),
                                (inverse, "s", "G93: tip path / time")):
        if (mask & np.isfinite(f)).any():
            ax.plot(x[mask], f[mask], linestyle="none", marker=marker, markersize=2.5,
                    label=label)
    finite = f[np.isfinite(f)]
    if len(finite) and finite.max() > 0:
        ax.set_ylim(0.0, float(finite.max()) * 1.08)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_ylabel(f"tip feed [{_unit(machine)}/min]")


def _size(machine: Machine) -> tuple[float, float]:
    return (9.0, 2.2 * (1 + len(_groups(machine))) + 1.0)


def program_figure(machine: Machine, result, fig=None, *, block_base: int = 1):
    """Draw the program ``result`` of ``machine`` (:func:`reconkin.machining.post.post`).

    Panels, on one block axis: the rotary axes in degrees; the linear axes in the
    machine's length unit; each axis named by its word (``result.names``) in its
    panel's legend and its finite limits dashed in its colour; the tip feed (module
    docstring, :func:`tip_feed`). On every panel, the events as vertical lines at
    their first block, one style per kind (:data:`PROGRAM_EVENT_STYLES`, keyed on
    the first panel), a stretch of blocks (a pole stretch) shaded.

    Parameters
    ----------
    machine : Machine
        The machine the program was posted for.
    result : PostResult
        What :func:`reconkin.machining.post.post` returned for ``machine`` (any object
        with its attributes ``q``, ``motion``, ``feed``, ``inverse``, ``time``,
        ``names``, ``events``).
    fig : matplotlib Figure, optional
        Drawn into (a new pyplot figure by default).
    block_base : int, default 1
        The number of the first block on the x axis (1, as the command line counts).

    Returns
    -------
    matplotlib Figure

    Raises
    ------
    MachineError
        When ``result`` has axis values of another number of axes.
    """
    q = np.asarray(result.q, dtype=float)
    if q.ndim != 2 or q.shape[1] != machine.n or len(result.names) != machine.n:
        raise MachineError(f"{one_line(machine.name, 60)}: the program has axis values of "
                           f"shape {q.shape}, expected (M, {machine.n})")
    if fig is None:
        fig = pyplot().figure(figsize=_size(machine))
    groups = _groups(machine, ("rotary axes", "linear axes"))
    axes = fig.subplots(1 + len(groups), 1, sharex=True, squeeze=False)[:, 0]
    x = np.arange(len(q)) + block_base
    _events(axes[0], result, block_base)         # first: named in the first legend
    for ax, (which, scale, label) in zip(axes, groups):
        _joints(ax, machine, q, x, which, scale, names=tuple(result.names))
        ax.set_ylabel(label)
    _feed(axes[-1], machine, result, x)
    for ax in axes[1:]:
        _events(ax, result, block_base)
    axes[-1].set_xlabel(f"block ({block_base} = first)")
    fig.suptitle(f"{figure_text(machine.name)}: {len(q)} blocks, "
                 f"{float(np.sum(result.time)):.4g} min, {len(result.events)} event(s)")
    fig.set_layout_engine("constrained")
    return fig


def write_program_figure(machine: Machine, result, name: str | os.PathLike, *,
                         block_base: int = 1, dpi: int = 100) -> None:
    """Write :func:`program_figure` to the file ``name``, in the format its ending
    names (directly: :func:`save_program_figure` checks the name and writes
    atomically)."""
    fig = program_figure(machine, result, agg_figure(_size(machine), dpi),
                         block_base=block_base)
    fig.savefig(name, format=os.path.splitext(os.fspath(name))[1].lstrip(".").lower())


def save_program_figure(machine: Machine, result, path: str | os.PathLike, *,
                        block_base: int = 1, option: str = "--plot", dpi: int = 100) -> None:
    """Write :func:`program_figure` to ``path`` atomically, in the format its ending
    names; a path that cannot be written, or whose ending is no image format, is
    refused first in one :class:`~reconkin.MachineError` line naming ``option``."""
    check_output(path, option=option)
    atomic_write(path, lambda name: write_program_figure(machine, result, name,
                                                         block_base=block_base, dpi=dpi),
                 option=option)
