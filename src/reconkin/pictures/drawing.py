"""Pictures of a machine: the chain in 3D at a pose, an animation along a path, and
its workspace.

:func:`draw` draws the machine at ``q`` on a matplotlib 3D axes: the links as lines
through the origins of the DH frames (each link in two legs, along the joint axis
and along the common normal: the d and a of its row), rotational joints as
cylinders around their axis and translational joints as boxes with an arrow along
theirs, every joint axis as a dashed line, and the base and tool frames as
red/green/blue (x/y/z) triads. The axes have equal scales, so that angles and
lengths look as they are. Everything is in the world frame, ``base · ⁰Tᵢ``, in the
machine's length unit.

:func:`save_picture`, :func:`save_animation` and :func:`save_workspace` write a
picture (PNG, SVG, PDF, ...), a GIF of the machine following joint values, and the
workspace (tool points reachable within the joint limits, coloured by a measure of
the scaled Jacobian; :mod:`reconkin.pictures.workspace`, whose names are importable here too)
atomically: the file appears complete, or not at all (:mod:`reconkin.support.files`).

matplotlib is imported on first use; without a display (and outside a notebook) the
non-interactive Agg backend is chosen (:mod:`reconkin.pictures.figures`).

Examples
--------
>>> import reconkin
>>> from reconkin.pictures.drawing import draw
>>> m = reconkin.load("cnc-fig1b")
>>> ax = draw(m, [100, 50, 200, 0.3, 0.4, 0])
>>> spans = [hi - lo for lo, hi in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
>>> bool(max(spans) - min(spans) < 1e-9 * max(spans))        # one scale on all axes
True
"""

from __future__ import annotations

import os
from typing import Callable, Sequence

import numpy as np

from ..support.display import figure_text
from ..errors import MachineError
from .figures import (ANIMATION_SUFFIX, agg_figure, check_output, equal_limits, extent,
                      pyplot, save_figure)
from ..support.files import atomic_write
from ..frames import placement_matrix
from ..model import MachineModel as Machine, real_numbers
from .workspace import (MAX_SAMPLES, WORKSPACE_MEASURES, draw_workspace,
                        save_workspace, workspace_points)

__all__ = ["draw", "world_frames", "joint_frames", "save_picture", "save_animation",
           "save_workspace", "workspace_points", "draw_workspace", "ANIMATION_SUFFIX",
           "MAX_FRAMES", "WORKSPACE_MEASURES", "MAX_SAMPLES"]

#: Most frames of an animation: a longer path is drawn at evenly spaced poses.
MAX_FRAMES = 120
_R_COLOUR = "#3b6fb6"       # rotational joints
_T_COLOUR = "#e08a1e"       # translational joints
_LINK_COLOUR = "0.25"
_TRIAD = ("#d62728", "#2ca02c", "#1f77b4")     # x, y, z


# --- geometry ---------------------------------------------------------------------------

def _placements(machine: Machine) -> tuple[np.ndarray, np.ndarray]:
    """``(base, tool)`` as 4×4 arrays (identity when absent)."""
    out = []
    for placement in (machine.base, machine.tool):
        out.append(np.eye(4) if placement is None else
                   placement_matrix(placement.xyz, placement.rpy_rad(machine.angle_unit)))
    return out[0], out[1]


def world_frames(machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """The frames of the chain in the world at ``q``, shape ``(n + 3, 4, 4)``: the
    DH frames ``base · ⁰Tᵢ`` for i = 0..n, then the world frame (identity), then the
    tool frame ``base · ⁰Tₙ · tool`` (:meth:`Machine.fkine`).

    Examples
    --------
    >>> import reconkin
    >>> F = world_frames(reconkin.load("pa10-6c"), [0] * 6)
    >>> F.shape, F[-1][:3, 3].round(6).tolist()
    ((9, 4, 4), [0.0, 0.0, 1317.0])
    """
    base, tool = _placements(machine)
    T = base @ machine.fkine_all(q)                  # (n + 1, 4, 4)
    return np.concatenate([T, np.eye(4)[None], (T[-1] @ tool)[None]])


def joint_frames(machine: Machine, frames: np.ndarray) -> np.ndarray:
    """The frame whose z axis is each joint's axis, through a point of it, shape
    ``(n, 4, 4)``, from :func:`world_frames`: frame i − 1 for joint i
    (``A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` moves along and about z_{i−1}). A machine
    described by a modified (Craig) table has the same joints in its equivalent
    standard table, which the kinematics use."""
    return frames[:machine.n]


def _link_points(machine: Machine, frames: np.ndarray) -> np.ndarray:
    """The polyline of the links, shape ``(2n + 2, 3)``: frame 0's origin, then per
    link the corner between its two legs, ``o_{i−1} + d_i·z_{i−1}`` (the projection
    of ``o_i − o_{i−1}`` on z_{i−1}), and the next origin; then the tool point."""
    points = [frames[0][:3, 3]]
    for i in range(1, machine.n + 1):
        o0, o1 = frames[i - 1][:3, 3], frames[i][:3, 3]
        z = frames[i - 1][:3, 2]
        points += [o0 + np.dot(o1 - o0, z) * z, o1]
    points.append(frames[-1][:3, 3])
    return np.array(points)


# --- glyphs ------------------------------------------------------------------------------

def _cylinder(ax, F: np.ndarray, radius: float, height: float, colour: str) -> None:
    """A cylinder of the given radius and height around the z axis of ``F``, centred
    on its origin."""
    t = np.linspace(0, 2 * np.pi, 24)
    h = np.array([-height / 2, height / 2])
    T, H = np.meshgrid(t, h)
    local = np.stack([radius * np.cos(T), radius * np.sin(T), H], axis=-1)   # (2, 24, 3)
    world = local @ F[:3, :3].T + F[:3, 3]
    ax.plot_surface(world[..., 0], world[..., 1], world[..., 2], color=colour,
                    alpha=0.85, linewidth=0, shade=True, gid="joint R")
    for k in range(2):
        ax.plot(world[k, :, 0], world[k, :, 1], world[k, :, 2], color="0.1", lw=0.6)


def _box(ax, F: np.ndarray, half: float, length: float, colour: str) -> None:
    """A box of square section ``2·half`` and ``length`` along the z axis of ``F``,
    centred on its origin, and an arrow along +z (the joint's positive direction)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    c = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * half
    z0, z1 = -length / 2, length / 2
    corners = np.array([[x, y, z] for z in (z0, z1) for x, y in c])          # (8, 3)
    world = corners @ F[:3, :3].T + F[:3, 3]
    faces = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6],
             [3, 0, 4, 7]]
    ax.add_collection3d(Poly3DCollection([world[f] for f in faces], facecolor=colour,
                                         edgecolor="0.1", linewidths=0.6, alpha=0.85,
                                         gid="joint T"))
    tip, z = F[:3, 3], F[:3, 2]
    start = tip + z * z1
    ax.quiver(*start, *(z * length * 0.6), color=colour, arrow_length_ratio=0.35, lw=2)


def _triad(ax, F: np.ndarray, size: float, label: str) -> None:
    """The x, y, z axes of ``F`` as red, green, blue arrows of length ``size``."""
    o = F[:3, 3]
    for k in range(3):
        ax.quiver(*o, *(F[:3, k] * size), color=_TRIAD[k], arrow_length_ratio=0.2, lw=1.8)
    ax.text(*(o - (F[:3, 0] + F[:3, 1] + F[:3, 2]) * size * 0.3), label, fontsize=8,
            color="0.15", ha="center")


# --- the machine ----------------------------------------------------------------------------

def _new_axes():
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6.5))
    return fig.add_subplot(projection="3d")


def draw(machine: Machine, q: Sequence[float] | np.ndarray, ax=None, *,
         path: np.ndarray | None = None, joint_size: float | None = None,
         frame_size: float | None = None, limits: np.ndarray | None = None,
         title: str | None = None, labels: bool = True):
    """Draw ``machine`` at the joint values ``q`` on a 3D axes, in the world frame.

    Links are drawn through the origins of the DH frames (along z by d, then along x
    by a for a standard table); rotational joints as blue cylinders around their
    axis, translational ones as orange boxes with an arrow along theirs (the joint's
    positive direction); every joint axis as a dashed line; the base (frame 0 in the
    world) and the tool frame as x/y/z = red/green/blue triads. The three axes get
    the same scale (:meth:`~mpl_toolkits.mplot3d.axes3d.Axes3D.set_box_aspect` and
    equal ranges).

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
        Joint values: rad for R joints, the length unit for T joints.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        Where to draw; default a new figure (pyplot: it shows in a notebook).
    path : array_like, shape (N, 3), optional
        Tool points to draw as a line (a path, world frame).
    joint_size : float, optional
        Radius of the joint glyphs, in the length unit; default 4 % of the machine's
        extent at ``q``.
    frame_size : float, optional
        Length of the triads' arrows; default 12 % of the extent.
    limits : array_like, shape (M, 3), optional
        Points the axes' range must hold (an animation keeps one range); default
        the machine's points and ``path``.
    title : str, optional
        Default: the machine's name.
    labels : bool
        Number the joints (``1``, ``2``, ...) next to their glyphs.

    Returns
    -------
    Axes3D
        The axes drawn on.

    Raises
    ------
    MachineError
        ``q`` of the wrong shape or not finite; a ``path`` not of shape ``(N, 3)``.
    """
    q = machine.check_q(q)
    frames = world_frames(machine, q)
    axes = joint_frames(machine, frames)
    links = _link_points(machine, frames)
    size = extent(np.vstack([links, frames[-2:, :3, 3]]))
    r = size * 0.04 if joint_size is None else float(joint_size)
    s = size * 0.12 if frame_size is None else float(frame_size)
    if ax is None:
        ax = _new_axes()
    ax.plot(links[:, 0], links[:, 1], links[:, 2], color=_LINK_COLOUR, lw=3,
            solid_capstyle="round", zorder=1)
    for i, (joint, F) in enumerate(zip(machine.joints, axes), start=1):
        a0, a1 = F[:3, 3] - F[:3, 2] * 4 * r, F[:3, 3] + F[:3, 2] * 4 * r
        ax.plot(*np.transpose([a0, a1]), color="0.15", lw=1.0, ls="--")
        if joint.is_rotational:
            _cylinder(ax, F, r, 2.2 * r, _R_COLOUR)
        else:
            _box(ax, F, 0.8 * r, 2.6 * r, _T_COLOUR)
        if labels:
            ax.text(*(F[:3, 3] + F[:3, 0] * 1.6 * r + F[:3, 1] * 1.6 * r), str(i),
                    fontsize=8, color="0.1")
    _triad(ax, frames[0], s, "base")
    _triad(ax, frames[-1], s, "tool")
    tips = [F[:3, 3] + F[:3, :3].T * s for F in (frames[0], frames[-1])]   # the triads
    ends = [F[:3, 3] + k * 4 * r * F[:3, 2] for F in axes for k in (-1, 1)]   # axes
    points = [links, frames[-2:, :3, 3], links + r, links - r, *tips, np.array(ends)]
    if path is not None:
        P = _check_points(path)
        ax.plot(P[:, 0], P[:, 1], P[:, 2], color="#9467bd", lw=1.5, label="path")
        points.append(P)
    equal_limits(ax, np.vstack(points) if limits is None else np.asarray(limits))
    unit = f" [{figure_text(machine.length_unit, 20)}]" if machine.length_unit.strip() else ""
    ax.set_xlabel(f"x{unit}")
    ax.set_ylabel(f"y{unit}")
    ax.set_zlabel(f"z{unit}")
    ax.set_title(figure_text(machine.name if title is None else title), fontsize=10)
    return ax


def _check_points(path) -> np.ndarray:
    """``path`` as a finite float array of shape ``(N, 3)``, or MachineError."""
    P = real_numbers(path, "path", "tool points").astype(float, copy=False)
    if P.ndim != 2 or P.shape[1] != 3 or not len(P) or not np.isfinite(P).all():
        raise MachineError(f"path must be a finite array of shape (N, 3), got shape "
                           f"{P.shape}")
    return P


# --- files -----------------------------------------------------------------------------------

def save_picture(machine: Machine, q, path: str | os.PathLike, *,
                 tool_path: np.ndarray | None = None, option: str = "-o",
                 dpi: int = 100, **options) -> None:
    """Write the picture of :func:`draw` to ``path`` (its ending names the format),
    atomically; ``tool_path`` (N, 3) is drawn as a line.

    Raises
    ------
    MachineError
        A path that cannot be written or an ending matplotlib does not write
        (checked before drawing); bad ``q``.
    """
    check_output(path, option=option)
    fig = agg_figure(dpi=dpi)
    draw(machine, q, fig.add_subplot(projection="3d"), path=tool_path, **options)
    save_figure(fig, path, option)


def frame_indices(count: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """At most ``max_frames`` evenly spaced indices of ``count`` poses, the first and
    the last included.

    Examples
    --------
    >>> frame_indices(5, 3).tolist(), frame_indices(2, 10).tolist()
    ([0, 2, 4], [0, 1])
    """
    if count <= max_frames:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, max_frames)).astype(int))


def save_animation(machine: Machine, Q: np.ndarray, path: str | os.PathLike, *,
                   tool_path: np.ndarray | None = None, fps: int = 10,
                   max_frames: int = MAX_FRAMES, option: str = "-o", dpi: int = 80,
                   progress: Callable[[], None] | None = None) -> int:
    """Write a GIF of ``machine`` moving through the joint values ``Q`` (N, n), with
    matplotlib's Pillow writer, atomically; returns the number of frames.

    At most ``max_frames`` poses are drawn (evenly spaced, :func:`frame_indices`),
    all on one range of the axes; ``tool_path`` (N, 3) is drawn in every frame.
    ``progress`` is called once per frame written.

    Raises
    ------
    MachineError
        A path that does not end in ``.gif`` or cannot be written; ``Q`` not of
        shape ``(N, n)`` with N ≥ 1; ``fps`` or ``max_frames`` below 1.
    """
    from matplotlib.animation import PillowWriter
    check_output(path, animation=True, option=option)
    for value, what in ((fps, "fps"), (max_frames, "max_frames")):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise MachineError(f"{what} must be a positive integer, got {value!r}")
    Q = real_numbers(Q, f"{machine.name}: Q").astype(float, copy=False)
    if Q.ndim != 2 or Q.shape[1] != machine.n or not len(Q):
        raise MachineError(f"{machine.name}: joint values must have shape (N, {machine.n}), "
                           f"got {Q.shape}")
    picked = Q[frame_indices(len(Q), max_frames)]
    every = [world_frames(machine, q) for q in picked]
    limits = np.vstack([_link_points(machine, F) for F in every]
                       + ([] if tool_path is None else [_check_points(tool_path)]))
    size = extent(limits)
    fig = agg_figure(dpi=dpi)
    ax = fig.add_subplot(projection="3d")

    def write(name: str) -> None:
        writer = PillowWriter(fps=fps)
        with writer.saving(fig, name, dpi):
            for q in picked:
                ax.cla()
                draw(machine, q, ax, path=tool_path, limits=limits,
                     joint_size=size * 0.03, frame_size=size * 0.1)
                writer.grab_frame()
                if progress is not None:
                    progress()
    atomic_write(path, write, option=option)
    return len(picked)
