"""The plot of a followed path (:func:`reconkin.path.follow`): the condition number and
σ_min of the scaled task Jacobian, the R joints in degrees and the T joints in the
machine's length unit on axes of their own, each joint named, its limits dashed in its
colour, the events of the path (:mod:`reconkin.path_events`) as vertical lines by kind
and the poses not reached in red, against the pose index (pose 1 the first, as the
command line's text and JSON count).

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.path import follow
>>> from reconkin.pictures.figures import agg_figure
>>> m = reconkin.load("five-axis-head-head")
>>> Q = np.linspace([0, 0, -100, 0.1, 0.2], [50, 20, -80, 0.3, 0.4], 5)
>>> r = follow(m, m.fkine_batch(Q), task="tool-axis")
>>> fig = path_figure(m, r, agg_figure())
>>> [ax.get_ylabel() for ax in fig.axes]
['condition number', 'σ_min', 'R joints [deg]', 'T joints [mm]']
"""

from __future__ import annotations

import os

import numpy as np

from ..model import MachineModel as Machine
from ..path_events import KINDS
from ..errors import MachineError
from ..support.display import figure_text, one_line
from ..support.files import atomic_write
from .figures import agg_figure, check_output, pyplot

__all__ = ["joint_name", "path_figure", "write_path_figure", "save_path_figure",
           "EVENT_STYLES"]

#: How each kind of event (:data:`reconkin.path_events.KINDS`) is drawn: colour and
#: line style of its vertical lines.
EVENT_STYLES = {
    "branch-change": ("black", "-"),
    "rewind": ("0.45", "--"),
    "limit": ("goldenrod", ":"),
    "singular-crossing": ("magenta", "-."),
    "fast-swing": ("teal", (0, (1, 1))),
}
#: Colour of the lines at the poses not reached.
UNREACHED = "red"


def joint_name(machine: Machine, i: int) -> str:
    """The name of joint ``i`` (0-based) in figures: its
    :attr:`~reconkin.model.MachineModel.joint_names` entry (``q1`` … ``qn`` by
    default)."""
    return machine.joint_names[i]


def _vertical_lines(ax, x: np.ndarray, colour: str, style, label: str, gid: str) -> None:
    """One line across ``ax`` at each x (one collection, not counted in the limits)."""
    from matplotlib.collections import LineCollection
    segments = [((v, 0.0), (v, 1.0)) for v in x]
    ax.add_collection(LineCollection(segments, colors=colour, linestyles=style,
                                     linewidths=1.0, alpha=0.7, label=label, gid=gid,
                                     transform=ax.get_xaxis_transform()), autolim=False)


def _marks(ax, result, pose_base: int) -> None:
    """The poses not reached and the events, on ``ax``."""
    missed = np.flatnonzero(~result.reached)
    if len(missed):
        _vertical_lines(ax, missed + pose_base, UNREACHED, "-", "not reached", "unreached")
    for kind in KINDS:
        poses = [e.pose for e in result.events if e.kind == kind]
        if poses:
            colour, style = EVENT_STYLES[kind]
            _vertical_lines(ax, np.asarray(poses) + pose_base, colour, style, kind,
                            f"event:{kind}")


def _joints(ax, machine: Machine, q: np.ndarray, x: np.ndarray, which: np.ndarray,
            scale, names=None) -> None:
    """Joints ``which`` of ``q`` (N, n) against ``x`` and their finite limits, in the
    units ``scale`` gives (degrees or the length unit), each named in the legend
    (``names[i]``, by default :func:`joint_name`)."""
    from matplotlib.lines import Line2D
    if names is None:
        names = machine.joint_names
    limits = machine.limits
    limited = False
    for i in which:
        colour = f"C{i % 10}"
        ax.plot(x, scale(q[:, i]), color=colour, label=names[i])
        for end, value in zip(("lower", "upper"), limits[i]):
            if np.isfinite(value):
                ax.axhline(scale(value), color=colour, linestyle="--", linewidth=0.8,
                           gid=f"limit:{names[i]}:{end}")
                limited = True
    handles, _ = ax.get_legend_handles_labels()
    if limited:
        handles.append(Line2D([], [], color="0.4", linestyle="--", label="limits"))
    ax.legend(handles=handles, fontsize="small", loc="upper left",
              bbox_to_anchor=(1.01, 1.0), ncol=1 + len(handles) // 12)


def _from(ax, bottom: float, values: np.ndarray, room: float) -> None:
    """The y axis from ``bottom`` to ``room`` × the largest finite value (so that a
    nearly constant curve is not drawn on the frame, nor its rounding noise magnified)."""
    finite = values[np.isfinite(values)]
    if len(finite) and finite.max() > bottom:
        ax.set_ylim(bottom, float(finite.max()) * room)


def _unit(machine: Machine) -> str:
    """The machine's length unit as drawn (``length`` when it has none)."""
    return (figure_text(machine.length_unit, 20) if machine.length_unit.strip()
            else "length")


def _groups(machine: Machine, words: tuple[str, str] = ("R joints", "T joints")
            ) -> list[tuple[np.ndarray, object, str]]:
    """The joint panels: (the joints, their scale to the drawn unit, the axis label),
    R joints in degrees, then T joints in the length unit, each where there is one;
    ``words`` name the two kinds in the labels."""
    rot = np.array([j.is_rotational for j in machine.joints], dtype=bool)
    groups = [(np.flatnonzero(rot), np.degrees, f"{words[0]} [deg]"),
              (np.flatnonzero(~rot), lambda v: v, f"{words[1]} [{_unit(machine)}]")]
    return [g for g in groups if len(g[0])]


def _size(machine: Machine) -> tuple[float, float]:
    return (9.0, 2.2 * (2 + len(_groups(machine))) + 1.0)


def path_figure(machine: Machine, result, fig=None, *, pose_base: int = 1):
    """Draw the path ``result`` of ``machine`` (:func:`reconkin.path.follow`).

    Panels, on one pose axis: the condition number (log scale, from 1) and σ_min (from
    0) of the scaled task Jacobian; the R joints in degrees; the T joints in the
    machine's length unit (``length`` when it has none); each joint named in its
    panel's legend (:func:`joint_name`) and its finite limits dashed in its colour. On
    every panel, the events of the path as vertical lines, one style per kind
    (:data:`EVENT_STYLES`, keyed on the first panel), and the poses not reached as red
    lines.

    Parameters
    ----------
    machine : Machine
    result : PathResult
        What :func:`reconkin.path.follow` returned for ``machine``.
    fig : matplotlib Figure, optional
        Drawn into (a new pyplot figure by default).
    pose_base : int, default 1
        The index of the first pose on the x axis (1, as the command line counts).

    Returns
    -------
    matplotlib Figure

    Raises
    ------
    MachineError
        When ``result`` has joint values of another number of joints.
    """
    if result.q.ndim != 2 or result.q.shape[1] != machine.n:
        raise MachineError(f"{one_line(machine.name, 60)}: the path has joint values of "
                           f"shape {result.q.shape}, expected (N, {machine.n})")
    if fig is None:
        fig = pyplot().figure(figsize=_size(machine))
    groups = _groups(machine)
    axes = fig.subplots(2 + len(groups), 1, sharex=True, squeeze=False)[:, 0]
    x = np.arange(len(result.reached)) + pose_base
    axes[0].semilogy(x, np.where(np.isfinite(result.condition), result.condition, np.nan))
    _from(axes[0], 1.0, result.condition, 2.0)    # a condition number is at least 1
    axes[0].set_ylabel("condition number")
    axes[1].plot(x, result.sigma_min)
    _from(axes[1], 0.0, result.sigma_min, 1.08)
    axes[1].set_ylabel("σ_min")
    for ax, (which, scale, label) in zip(axes[2:], groups):
        _joints(ax, machine, result.q, x, which, scale)
        ax.set_ylabel(label)
    for ax in axes:
        _marks(ax, result, pose_base)
    if axes[0].collections:
        axes[0].legend(handles=list(axes[0].collections), fontsize="small",
                       loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel(f"pose ({pose_base} = first)")
    fig.suptitle(f"{figure_text(machine.name)}: {result.task} path, {result.plan} plan, "
                 f"{len(result.events)} event(s)")
    fig.set_layout_engine("constrained")
    return fig


def write_path_figure(machine: Machine, result, name: str | os.PathLike, *,
                      pose_base: int = 1, dpi: int = 100) -> None:
    """Write :func:`path_figure` to the file ``name``, in the format its ending names
    (directly: :func:`save_path_figure` checks the name and writes atomically)."""
    fig = path_figure(machine, result, agg_figure(_size(machine), dpi), pose_base=pose_base)
    fig.savefig(name, format=os.path.splitext(os.fspath(name))[1].lstrip(".").lower())


def save_path_figure(machine: Machine, result, path: str | os.PathLike, *,
                     pose_base: int = 1, option: str = "-o", dpi: int = 100) -> None:
    """Write :func:`path_figure` to ``path`` atomically, in the format its ending names;
    a path that cannot be written, or whose ending is no image format, is refused
    first in one :class:`~reconkin.MachineError` line naming ``option``."""
    check_output(path, option=option)
    atomic_write(path, lambda name: write_path_figure(machine, result, name,
                                                      pose_base=pose_base, dpi=dpi),
                 option=option)
