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
the scaled Jacobian) atomically: the file appears complete, or not at all
(:mod:`reconkin.files`).

matplotlib is imported on first use; without a display (and outside a notebook) the
non-interactive Agg backend is chosen.

Examples
--------
>>> import reconkin
>>> from reconkin.drawing import draw
>>> m = reconkin.load("cnc-fig1b")
>>> ax = draw(m, [100, 50, 200, 0.3, 0.4, 0])
>>> spans = [hi - lo for lo, hi in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
>>> bool(max(spans) - min(spans) < 1e-9 * max(spans))        # one scale on all axes
True
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

import numpy as np

from . import memory
from .display import figure_text
from .errors import MachineError
from .files import atomic_write, check_writable
from .frames import placement_matrix
from .model import MachineModel as Machine, real_numbers, short_repr

__all__ = ["draw", "world_frames", "joint_frames", "save_picture", "save_animation",
           "save_workspace", "workspace_points", "draw_workspace", "ANIMATION_SUFFIX",
           "MAX_FRAMES", "WORKSPACE_MEASURES", "MAX_SAMPLES"]

#: Most frames of an animation: a longer path is drawn at evenly spaced poses.
MAX_FRAMES = 120
#: The file-name ending of an animation.
ANIMATION_SUFFIX = ".gif"
#: Most tool points of a workspace picture.
MAX_SAMPLES = 200_000
#: Peak bytes of a workspace per sample and joint (at least 6 joints counted): measured
#: for the PA10-6C, about 740 B a sample at 2·10^5 samples with the picture, with a
#: margin.
SAMPLE_BYTES = 170
#: Measures a workspace can be coloured by, from the singular values s (descending)
#: of the scaled Jacobian (:mod:`reconkin.singularity.measures`).
WORKSPACE_MEASURES = {
    "manipulability": lambda s: np.prod(s, axis=1),
    "sigma-min": lambda s: s[:, -1],
    "inverse-condition": lambda s: np.where(s[:, 0] > 0, s[:, -1] / np.where(
        s[:, 0] > 0, s[:, 0], 1.0), 0.0),
}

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


def _size(points: np.ndarray) -> float:
    """The extent of ``points`` (largest side of their bounding box), at least 1e-9."""
    span = np.ptp(points, axis=0).max() if len(points) else 0.0
    return float(span) if span > 1e-9 else 1.0


def _equal_limits(ax, points: np.ndarray, margin: float = 0.08) -> None:
    """Equal scales on the three axes: the same range, centred on the points' box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    half = max(float((hi - lo).max()) / 2 * (1 + margin), 1e-9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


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

def _pyplot():
    """matplotlib.pyplot, with the Agg backend chosen first when there is no display
    and no notebook (a backend the user chose is kept)."""
    if "matplotlib.pyplot" not in sys.modules and "ipykernel" not in sys.modules:
        headless = sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if headless and not os.environ.get("MPLBACKEND"):
            import matplotlib
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _figure(figsize=(7, 6.5), dpi: int = 100):
    """A matplotlib Figure with an Agg canvas, outside pyplot (nothing to close)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _new_axes():
    plt = _pyplot()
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
    extent = _size(np.vstack([links, frames[-2:, :3, 3]]))
    r = extent * 0.04 if joint_size is None else float(joint_size)
    s = extent * 0.12 if frame_size is None else float(frame_size)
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
    _equal_limits(ax, np.vstack(points) if limits is None else np.asarray(limits))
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

def image_suffixes() -> tuple[str, ...]:
    """The file-name endings matplotlib writes (``.png``, ``.svg``, ``.pdf``, ...)."""
    from .singularity.plots import image_suffixes as suffixes
    return suffixes()


def check_output(path: str | os.PathLike, animation: bool = False,
                 option: str = "-o") -> None:
    """Refuse, before any work, an output that cannot be written or whose ending is
    not an image format (``.gif`` for an animation): MachineError naming ``option``."""
    check_writable(path, (ANIMATION_SUFFIX,) if animation else image_suffixes(),
                   option=option)


def _save_figure(fig, path: str | os.PathLike, option: str = "-o") -> None:
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower()
    atomic_write(path, lambda name: fig.savefig(name, format=fmt), option=option)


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
    fig = _figure(dpi=dpi)
    draw(machine, q, fig.add_subplot(projection="3d"), path=tool_path, **options)
    _save_figure(fig, path, option)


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
    size = _size(limits)
    fig = _figure(dpi=dpi)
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


# --- workspace -----------------------------------------------------------------------------

def workspace_points(machine: Machine, samples: int = 5000, *, seed: int = 0,
                     measure: str = "manipulability", length: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random tool points of ``machine`` within its joint limits and a measure at each:
    ``(Q (N, n), points (N, 3), values (N,))``.

    Joints with limits are drawn uniformly within them; the others as
    :func:`reconkin.poses.sample_poses` draws them (R in [−π, π], T within ± the
    table's largest length). The points are the tool positions (``base · ⁰Tₙ ·
    tool``, world frame, reference backend: no code generated); ``values`` the
    measure of :data:`WORKSPACE_MEASURES` from the singular values of the scaled
    Jacobian (:func:`reconkin.singularity.measures.singular_values`, characteristic
    length ``length``).

    Examples
    --------
    >>> import reconkin
    >>> Q, P, w = workspace_points(reconkin.load("pa10-6c"), 50)
    >>> Q.shape, P.shape, w.shape, bool((w >= 0).all())
    ((50, 6), (50, 3), (50,), True)
    """
    from .poses import sample_poses
    from .singularity.measures import singular_values
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not (
            1 <= samples <= MAX_SAMPLES):
        raise MachineError(f"samples must be an integer from 1 to {MAX_SAMPLES}, got "
                           f"{samples!r}")
    if measure not in WORKSPACE_MEASURES:
        raise MachineError(f"measure must be one of {', '.join(WORKSPACE_MEASURES)}, got "
                           f"{measure!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise MachineError(f"seed must be an integer of at least 0, got {short_repr(seed)}")
    memory.require(int(samples) * max(machine.n, 6) * SAMPLE_BYTES,
                   f"a workspace of {int(samples):,} samples")
    rng = np.random.default_rng(seed)
    Q = sample_poses(machine, int(samples), rng=rng)
    lim = machine.limits
    limited = np.isfinite(lim).all(axis=1)
    if limited.any():
        Q[:, limited] = rng.uniform(lim[limited, 0], lim[limited, 1],
                                    (int(samples), int(limited.sum())))
    with np.errstate(all="ignore"):
        P = machine.fkine_batch(Q, backend="reference")[:, :3, 3]
        s = singular_values(machine, Q, length=length, backend="reference")
        values = WORKSPACE_MEASURES[measure](s)
    return Q, P, values


def draw_workspace(machine: Machine, points: np.ndarray, values: np.ndarray, fig=None, *,
                   measure: str = "manipulability", section: float = 0.05):
    """Draw the workspace: a 3D scatter of ``points`` (N, 3) coloured by ``values``
    (N,), and three sections through the points' centre (the planes xy, xz, yz): the
    points within ± ``section`` × the extent of each plane coloured, all points
    projected in light grey behind them (the envelope). Returns the figure.
    """
    import matplotlib.cm as cm
    from matplotlib.colors import Normalize
    if fig is None:
        fig = _pyplot().figure(figsize=(10, 9))
    finite = np.isfinite(values)
    lo, hi = ((float(values[finite].min()), float(values[finite].max())) if finite.any()
              else (0.0, 1.0))
    norm = Normalize(lo, hi if hi > lo else lo + 1.0)
    colours = np.where(finite, values, lo)
    order = np.argsort(colours)                # the best values drawn last, on top
    P, c = points[order], colours[order]
    unit = f" [{figure_text(machine.length_unit, 20)}]" if machine.length_unit.strip() else ""
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ax.scatter(P[:, 0], P[:, 1], P[:, 2], c=c, cmap="viridis", norm=norm, s=2,
               depthshade=False)
    _equal_limits(ax, points)
    for k, name in enumerate("xyz"):
        getattr(ax, f"set_{name}label")(f"{name}{unit}")
    ax.set_title("tool points", fontsize=9)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    half = _size(points) * section
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2)), start=2):
        other = 3 - i - j
        near = np.abs(P[:, other] - centre[other]) <= half
        a = fig.add_subplot(2, 2, k)
        a.scatter(points[:, i], points[:, j], s=1, color="0.85", rasterized=True)
        a.scatter(P[near, i], P[near, j], c=c[near], cmap="viridis", norm=norm, s=3,
                  rasterized=True)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel(f"{'xyz'[i]}{unit}")
        a.set_ylabel(f"{'xyz'[j]}{unit}")
        a.set_title(f"section {'xyz'[i]}{'xyz'[j]} at {'xyz'[other]} = "
                    f"{centre[other]:.4g} (±{half:.3g})", fontsize=9)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=fig.axes,
                 shrink=0.6, label=f"{measure} (scaled Jacobian)")
    fig.suptitle(f"{figure_text(machine.name)}: workspace, {len(points)} random poses "
                 f"within the joint limits", fontsize=10)
    return fig


def save_workspace(machine: Machine, path: str | os.PathLike, samples: int = 5000, *,
                   seed: int = 0, measure: str = "manipulability",
                   length: float | None = None, option: str = "-o", dpi: int = 90
                   ) -> int:
    """Write the workspace picture (:func:`workspace_points`, :func:`draw_workspace`)
    to ``path`` atomically; returns the number of points drawn (the finite ones)."""
    check_output(path, option=option)
    _, P, values = workspace_points(machine, samples, seed=seed, measure=measure,
                                    length=length)
    keep = np.isfinite(P).all(axis=1)
    if not keep.any():
        raise MachineError(f"{machine.name}: no finite tool point in {samples} samples")
    fig = _figure(figsize=(10, 9), dpi=dpi)
    draw_workspace(machine, P[keep], values[keep], fig, measure=measure)
    _save_figure(fig, path, option)
    return int(keep.sum())
