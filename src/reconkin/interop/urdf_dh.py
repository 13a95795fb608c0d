"""URDF import, second half: the standard DH table of a chain of URDF joints.

The construction and its snapping of nearly exact values are described in
:mod:`reconkin.interop.urdf`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..axis_lines import (LENGTH_TOL, degrees as _degrees, frame_matrix as _frame,
                          length as _length, next_frame as _next_frame,
                          placement as _placement, unit as _unit)
from ..errors import MachineError
from ..machine import Machine
from ..model import Joint
from ._common import SI_SCALE, clean
from .urdf_read import UrdfJoint

__all__ = ["dh_from_chain", "ROUNDING_ANGLE", "TIP_SINE", "LENGTH_TOL"]

#: The least ``angle_tol`` used (rad): differences of rounding only.
ROUNDING_ANGLE = 1e-12
#: Frame n goes on the tip's z axis when it makes at least this sine with the last joint
#: axis (or is parallel to it), else on a parallel of the last axis through the tip
#: origin: a common normal of nearly parallel axes lies far away and costs digits.
TIP_SINE = 0.05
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


def dh_from_chain(joints: list[UrdfJoint], *, name: str, source: str, length_unit: str,
                  angle_unit: str, angle_tol: float) -> Machine:
    """The standard DH machine of a chain of URDF joints (the module docstring), the
    joints snapped by :func:`_snapped` and consecutive axes by :func:`reconkin.axis_lines.snap_axis` within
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
