"""URDF import, second half: the standard DH table of a chain of URDF joints.

The construction and its snapping of nearly exact values are described in
:mod:`reconkin.interop.urdf`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import MachineError
from ..frames import rotation_to_rpy
from ..machine import Machine
from ..model import Joint, Placement
from ._common import SI_SCALE, clean
from .urdf_read import UrdfJoint

__all__ = ["dh_from_chain", "ROUNDING_ANGLE", "TIP_SINE", "LENGTH_TOL"]

#: The least ``angle_tol`` used (rad): differences of rounding only.
ROUNDING_ANGLE = 1e-12
#: Frame n goes on the tip's z axis when it makes at least this sine with the last joint
#: axis (or is parallel to it), else on a parallel of the last axis through the tip
#: origin: a common normal of nearly parallel axes lies far away and costs digits.
TIP_SINE = 0.05
#: Lengths below this fraction of the chain's size are 0 (rounding).
LENGTH_TOL = 1e-12


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _sign_towards(x: np.ndarray, x_prev: np.ndarray) -> np.ndarray:
    """``±x``, the one closer to ``x_prev`` (the smaller θ offset)."""
    return -x if float(x @ x_prev) < 0 else x


def _snap_angle(angle: float, tol: float) -> float:
    """``angle`` (rad), or the multiple of π/2 within ``tol`` of it."""
    k = round(angle / (math.pi / 2))
    exact = math.pi / 2 * k + 0.0
    return exact if abs(angle - exact) <= tol else angle


def _snapped(joint: UrdfJoint, tol: float) -> UrdfJoint:
    """``joint`` with every origin rpy angle within ``tol`` of a multiple of π/2 made
    that multiple and every component of its unit axis within ``tol`` of 0 made 0."""
    small = (np.abs(joint.axis) <= tol) & (joint.axis != 0)
    rpy = tuple(_snap_angle(v, tol) for v in joint.rpy)
    if rpy == joint.rpy and not small.any():
        return joint
    return replace(joint, rpy=rpy, axis=_unit(np.where(small, 0.0, joint.axis))
                   if small.any() else joint.axis)


def _snap_axis(z: np.ndarray, w: np.ndarray, tol: float) -> "tuple[np.ndarray, bool]":
    """The unit direction ``w`` made exactly parallel (±z) or perpendicular to the unit
    ``z`` when it is within ``tol`` (rad) of it, and whether it is parallel."""
    cos = float(z @ w)
    if float(np.linalg.norm(np.cross(z, w))) <= tol:
        return (z if cos > 0 else -z), True
    if abs(cos) <= tol:
        return _unit(w - cos * z), False
    return w, False


def _next_frame(o: np.ndarray, x: np.ndarray, z: np.ndarray, p: np.ndarray,
                w: np.ndarray, size: float, tol: float):
    """DH frame on the axis ``(p, w)`` after the frame ``(o, x, z)``, ``w`` snapped by
    :func:`_snap_axis`, and the row ``(θ, d, a, α)`` between the two:
    ``(o', x', w', (θ, d, a, α))``."""
    w, parallel = _snap_axis(z, w, tol)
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


def _frame(o: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 2] = x, z
    T[:3, 1] = np.cross(z, x)
    T[:3, 3] = o
    return T


def _placement(T: np.ndarray, scale: float, size: float, angle_unit: str
               ) -> "Placement | None":
    xyz = [_length(v, scale, size) for v in T[:3, 3]]
    rpy = [clean(v, 1e-15) for v in rotation_to_rpy(T[:3, :3])]
    if angle_unit == "deg":
        rpy = [_degrees(v) for v in rpy]
    placement = Placement(xyz=tuple(xyz), rpy=tuple(rpy))
    return None if placement.is_identity else placement


def _length(value: float, scale: float, size: float) -> float:
    """A length of the chain (metres) in the machine's unit, with the rounding noise
    of the conversion removed: 0 below ``LENGTH_TOL · size``, else the nearest number
    of 12 significant digits when it is within ``1e-14 · size`` (20.299999999999983 mm
    is 20.3 mm)."""
    value = clean(value, LENGTH_TOL * size) / scale
    short = float(f"{value:.12g}")
    return short if abs(short - value) * scale <= 1e-14 * size else value


def _degrees(angle: float) -> float:
    """``angle`` (rad) in degrees, rounding noise (< 1e-11°) around an integer removed."""
    value = math.degrees(angle)
    nearest = round(value)
    return float(nearest) if abs(value - nearest) < 1e-11 else value


def dh_from_chain(joints: list[UrdfJoint], *, name: str, source: str, length_unit: str,
                  angle_unit: str, angle_tol: float) -> Machine:
    """The standard DH machine of a chain of URDF joints (the module docstring), the
    joints snapped by :func:`_snapped` and consecutive axes by :func:`_snap_axis` within
    ``angle_tol`` (rad, at least :data:`ROUNDING_ANGLE`)."""
    tol = max(angle_tol, ROUNDING_ANGLE)
    joints = [_snapped(j, tol) for j in joints]
    scale = SI_SCALE[length_unit]
    P = np.eye(4)
    axes, moving = [], []
    for joint in joints:
        P = P @ joint.origin
        if joint.moving:
            axes.append((P[:3, 3].copy(), P[:3, :3] @ joint.axis))
            moving.append(joint)
    if not moving:
        raise MachineError("no revolute, continuous or prismatic joint between base_link "
                           "and tip_link")
    tip = P
    size = 1.0 + max(float(np.abs(j.origin[:3, 3]).sum()) for j in joints)
    p1, z0 = axes[0]
    o = p1 - float(p1 @ z0) * z0               # on the first axis, nearest the base origin
    x = np.array([1.0, 0, 0]) - z0[0] * z0
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0, 1.0, 0]) - z0[1] * z0
    x, z = _unit(x), _unit(z0)
    base = _frame(o, x, z)
    rows = []
    last = axes[-1][1]
    tip_z = tip[:3, 2]
    sine = float(np.linalg.norm(np.cross(last, tip_z)))
    if tol < sine < TIP_SINE:
        tip_z = last        # frame n on a parallel of the last axis, not far away
    targets = axes[1:] + [(tip[:3, 3], tip_z)]
    for joint, (p, w) in zip(moving, targets):
        o, x, z, row = _next_frame(o, x, z, p, _unit(w), size, tol)
        rows.append((joint, row))
    tool = np.linalg.solve(_frame(o, x, z), tip)
    out = []
    for joint, (theta, d, a, alpha) in rows:
        rot = joint.kind != "prismatic"
        angles = [clean(theta, 1e-15), clean(alpha, 1e-15)]
        if angle_unit == "deg":
            angles = [_degrees(v) for v in angles]
        qlim = joint.limits
        if qlim is not None:
            qlim = (tuple(_degrees(v) for v in qlim) if rot and angle_unit == "deg"
                    else qlim if rot else tuple(v / scale for v in qlim))
        out.append(Joint("R" if rot else "T", theta=angles[0],
                         d=_length(d, scale, size), a=_length(a, scale, size),
                         alpha=angles[1],
                         angle_unit=angle_unit, qlim=qlim))
    return Machine(name=name, joints=tuple(out), source=source, length_unit=length_unit,
                   angle_unit=angle_unit, base=_placement(base, scale, size, angle_unit),
                   tool=_placement(tool, scale, size, angle_unit))
