"""The workspace of a machine: tool points reachable within the joint limits, coloured
by a measure of the scaled Jacobian, drawn in 3D and in three sections, and written
to a picture atomically.

Examples
--------
>>> import reconkin
>>> Q, P, w = workspace_points(reconkin.load("pa10-6c"), 50)
>>> P.shape
(50, 3)
"""

from __future__ import annotations

import os

import numpy as np

from ..support import memory
from ..support.display import figure_text
from ..errors import MachineError
from .figures import agg_figure, check_output, equal_limits, extent, pyplot, save_figure
from ..model import MachineModel as Machine, short_repr

__all__ = ["workspace_points", "draw_workspace", "save_workspace", "WORKSPACE_MEASURES",
           "MAX_SAMPLES", "SAMPLE_BYTES"]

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


def workspace_points(machine: Machine, samples: int = 5000, *, seed: int = 0,
                     measure: str = "manipulability", length: float | None = None,
                     task: str | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random tool points of ``machine`` within its joint limits and a measure at each:
    ``(Q (N, n), points (N, 3), values (N,))``.

    Joints with limits are drawn uniformly within them; the others as
    :func:`reconkin.poses.sample_poses` draws them (R in [−π, π], T within ± the
    table's largest length). The points are the tool positions (``base · ⁰Tₙ ·
    tool``, world frame, reference backend: no code generated); ``values`` the
    measure of :data:`WORKSPACE_MEASURES` from the singular values of the scaled
    Jacobian (:func:`reconkin.singularity.measures.singular_values`, characteristic
    length ``length``): of the pose Jacobian by default, of the task Jacobian of the
    tool point with ``task`` (``"pose"``, ``"position"``, ``"tool-axis"``: e.g. the
    five rows of a five-axis machine's tool-axis task, which leaves the turn about
    the tool axis free).

    Examples
    --------
    >>> import reconkin
    >>> Q, P, w = workspace_points(reconkin.load("pa10-6c"), 50)
    >>> Q.shape, P.shape, w.shape, bool((w >= 0).all())
    ((50, 6), (50, 3), (50,), True)
    """
    from ..poses import sample_poses
    from ..singularity.measures import singular_values
    from ..tasks import check_task
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not (
            1 <= samples <= MAX_SAMPLES):
        raise MachineError(f"samples must be an integer from 1 to {MAX_SAMPLES}, got "
                           f"{samples!r}")
    if measure not in WORKSPACE_MEASURES:
        raise MachineError(f"measure must be one of {', '.join(WORKSPACE_MEASURES)}, got "
                           f"{measure!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise MachineError(f"seed must be an integer of at least 0, got {short_repr(seed)}")
    if task is not None:
        check_task(task)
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
        s = singular_values(machine, Q, length=length, task=task, backend="reference")
        values = WORKSPACE_MEASURES[measure](s)
    return Q, P, values


def draw_workspace(machine: Machine, points: np.ndarray, values: np.ndarray, fig=None, *,
                   measure: str = "manipulability", section: float = 0.05,
                   task: str | None = None):
    """Draw the workspace: a 3D scatter of ``points`` (N, 3) coloured by ``values``
    (N,), and three sections through the points' centre (the planes xy, xz, yz): the
    points within ± ``section`` × the extent of each plane coloured, all points
    projected in light grey behind them (the envelope); the colour bar names
    ``measure`` and the ``task`` whose Jacobian it is of (none: the pose Jacobian).
    Returns the figure.
    """
    import matplotlib.cm as cm
    from matplotlib.colors import Normalize
    if fig is None:
        fig = pyplot().figure(figsize=(10, 9))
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
    equal_limits(ax, points)
    for k, name in enumerate("xyz"):
        getattr(ax, f"set_{name}label")(f"{name}{unit}")
    ax.set_title("tool points", fontsize=9)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    half = extent(points) * section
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
                 shrink=0.6, label=f"{measure} (scaled "
                                   f"{'' if task is None else task + ' '}Jacobian)")
    fig.suptitle(f"{figure_text(machine.name)}: workspace, {len(points)} random poses "
                 f"within the joint limits", fontsize=10)
    return fig


def save_workspace(machine: Machine, path: str | os.PathLike, samples: int = 5000, *,
                   seed: int = 0, measure: str = "manipulability",
                   length: float | None = None, task: str | None = None,
                   option: str = "-o", dpi: int = 90) -> int:
    """Write the workspace picture (:func:`workspace_points`, :func:`draw_workspace`)
    to ``path`` atomically; returns the number of points drawn (the finite ones)."""
    check_output(path, option=option)
    _, P, values = workspace_points(machine, samples, seed=seed, measure=measure,
                                    length=length, task=task)
    keep = np.isfinite(P).all(axis=1)
    if not keep.any():
        raise MachineError(f"{machine.name}: no finite tool point in {samples} samples")
    fig = agg_figure(figsize=(10, 9), dpi=dpi)
    draw_workspace(machine, P[keep], values[keep], fig, measure=measure, task=task)
    save_figure(fig, path, option)
    return int(keep.sum())
