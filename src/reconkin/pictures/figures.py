"""What the pictures share: matplotlib without a display, equal scales on 3D axes,
the image formats, and figures written atomically (:mod:`reconkin.support.files`).

matplotlib is imported on first use; without a display (and outside a notebook) the
non-interactive Agg backend is chosen.

Examples
--------
>>> import numpy as np
>>> extent(np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 0.5]]))
2.0
"""

from __future__ import annotations

import os
import sys

import numpy as np

from ..support.files import atomic_write, check_writable

__all__ = ["pyplot", "agg_figure", "extent", "equal_limits", "image_suffixes",
           "check_output", "save_figure", "ANIMATION_SUFFIX"]

#: The file-name ending of an animation.
ANIMATION_SUFFIX = ".gif"


def pyplot():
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


def agg_figure(figsize=(7, 6.5), dpi: int = 100):
    """A matplotlib Figure with an Agg canvas, outside pyplot (nothing to close)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def extent(points: np.ndarray) -> float:
    """The extent of ``points`` (largest side of their bounding box), at least 1e-9."""
    span = np.ptp(points, axis=0).max() if len(points) else 0.0
    return float(span) if span > 1e-9 else 1.0


def equal_limits(ax, points: np.ndarray, margin: float = 0.08) -> None:
    """Equal scales on the three axes: the same range, centred on the points' box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    half = max(float((hi - lo).max()) / 2 * (1 + margin), 1e-9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def image_suffixes() -> tuple[str, ...]:
    """The file-name endings matplotlib writes (``.png``, ``.svg``, ``.pdf``, ...)."""
    from ..singularity.plots import image_suffixes as suffixes
    return suffixes()


def check_output(path: str | os.PathLike, animation: bool = False,
                 option: str = "-o") -> None:
    """Refuse, before any work, an output that cannot be written or whose ending is
    not an image format (``.gif`` for an animation): MachineError naming ``option``."""
    check_writable(path, (ANIMATION_SUFFIX,) if animation else image_suffixes(),
                   option=option)


def save_figure(fig, path: str | os.PathLike, option: str = "-o") -> None:
    """Write ``fig`` to ``path`` atomically, in the format its ending names."""
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower()
    atomic_write(path, lambda name: fig.savefig(name, format=fmt), option=option)
