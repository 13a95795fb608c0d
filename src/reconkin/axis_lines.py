"""Standard DH frames on joint axes given as lines: the classic construction.

``z_{i−1}`` is the axis of joint i at q = 0, ``x_i`` the common normal of consecutive
axes (for parallel axes the one through the previous origin, d_i = 0; for collinear
axes the previous x, a_i = d_i = 0), each ``x_i`` the one of ``±x_i`` closer to
``x_{i−1}`` (the smaller θ offset). Used by the URDF import
(:mod:`reconkin.interop.urdf_dh`) and the machine tools described by their axes
(:mod:`reconkin.machining.machine_tool`). NumPy only.

Examples
--------
>>> import numpy as np
>>> o, x, z = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
>>> o1, x1, z1, row = next_frame(o, x, z, np.array([0, 0, 5.0]), np.array([0, 1.0, 0]),
...                              size=10.0, tol=1e-12)
>>> [round(math.degrees(row[0])), float(row[1]), float(row[2]), round(math.degrees(row[3]))]
[0, 5.0, 0.0, -90]
"""

from __future__ import annotations

import math

import numpy as np

from .frames import rotation_to_rpy
from .model import Placement

__all__ = ["next_frame", "frame_matrix", "unit", "snap_axis", "degrees", "length",
           "placement", "LENGTH_TOL"]

#: Lengths below this fraction of the chain's size are 0 (rounding).
LENGTH_TOL = 1e-12


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` divided by its norm."""
    return v / np.linalg.norm(v)


def _sign_towards(x: np.ndarray, x_prev: np.ndarray) -> np.ndarray:
    """``±x``, the one closer to ``x_prev`` (the smaller θ offset)."""
    return -x if float(x @ x_prev) < 0 else x


def snap_axis(z: np.ndarray, w: np.ndarray, tol: float) -> "tuple[np.ndarray, bool]":
    """The unit direction ``w`` made exactly parallel (±z) or perpendicular to the unit
    ``z`` when it is within ``tol`` (rad) of it, and whether it is parallel."""
    cos = float(z @ w)
    if float(np.linalg.norm(np.cross(z, w))) <= tol:
        return (z if cos > 0 else -z), True
    if abs(cos) <= tol:
        return unit(w - cos * z), False
    return w, False


def next_frame(o: np.ndarray, x: np.ndarray, z: np.ndarray, p: np.ndarray,
               w: np.ndarray, size: float, tol: float):
    """DH frame on the axis ``(p, w)`` (a point, a unit direction) after the frame
    ``(o, x, z)``, ``w`` snapped by :func:`snap_axis` within ``tol`` (rad), and the row
    ``(θ, d, a, α)`` (radians, lengths) between the two: ``(o', x', w', (θ, d, a, α))``.
    ``size`` is the chain's size: parallel axes nearer than ``LENGTH_TOL · size`` are
    collinear."""
    w, parallel = snap_axis(z, w, tol)
    r = p - o
    if not parallel:                                    # skew or intersecting axes
        c = np.cross(z, w)
        s = float(np.linalg.norm(c))
        # feet of the common normal, o + t z and p + u w, in the form that loses the
        # fewest digits for nearly parallel axes (an error of ε|r|/s, not ε|r|/s²)
        t = float(np.cross(r, w) @ c) / (s * s)
        u = float(np.cross(r, z) @ c) / (s * s)
        foot, o_next = o + t * z, p + u * w
        x_next = _sign_towards(c / s, x)
        d = t
    else:                                               # parallel or collinear
        perp = r - float(r @ z) * z
        dist = float(np.linalg.norm(perp))
        if dist > LENGTH_TOL * size:
            x_next = _sign_towards(perp / dist, x)
            o_next = p - float(r @ w) * w
        else:
            x_next, o_next = x, o
        foot, d = o, 0.0
    a = float((o_next - foot) @ x_next)
    theta = math.atan2(float(np.cross(x, x_next) @ z), float(x @ x_next))
    alpha = math.atan2(float(np.cross(z, w) @ x_next), float(z @ w))
    return o_next, x_next, w, (theta, d, a, alpha)


def frame_matrix(o: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The 4×4 frame with origin ``o`` and unit axes ``x``, ``z × x``, ``z``."""
    T = np.eye(4)
    T[:3, 0], T[:3, 2] = x, z
    T[:3, 1] = np.cross(z, x)
    T[:3, 3] = o
    return T


def degrees(angle: float) -> float:
    """``angle`` (rad) in degrees, rounding noise (< 1e-11°) around an integer removed."""
    value = math.degrees(angle)
    nearest = round(value)
    return float(nearest) if abs(value - nearest) < 1e-11 else value


def _clean(value: float, tol: float) -> float:
    """``value`` with rounding noise below ``tol`` made 0 (and -0.0 made 0.0)."""
    return 0.0 if abs(value) < tol else float(value)


def length(value: float, scale: float, size: float) -> float:
    """A length of a chain of size ``size`` (in the unit of the construction) in the
    machine's unit (``value / scale``), with the rounding noise of the construction
    removed: 0 below ``LENGTH_TOL · size``, else the nearest number of 12 significant
    digits when it is within ``1e-14 · size`` (20.299999999999983 mm is 20.3 mm)."""
    value = _clean(value, LENGTH_TOL * size) / scale
    short = float(f"{value:.12g}")
    return short if abs(short - value) * scale <= 1e-14 * size else value


def placement(T: np.ndarray, scale: float, size: float, angle_unit: str
              ) -> "Placement | None":
    """The 4×4 frame ``T`` as a Placement (lengths by :func:`length`, rpy in
    ``angle_unit``, by :func:`degrees` for degrees); None for the identity."""
    xyz = [length(v, scale, size) for v in T[:3, 3]]
    rpy = [_clean(v, 1e-15) for v in rotation_to_rpy(T[:3, :3])]
    if angle_unit == "deg":
        rpy = [degrees(v) for v in rpy]
    result = Placement(xyz=tuple(xyz), rpy=tuple(rpy))
    return None if result.is_identity else result
