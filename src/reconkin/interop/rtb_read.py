"""Reading a Robotics Toolbox for Python robot (the ``rtb`` extra) as a machine.

:func:`from_rtb` reads a ``DHRobot`` (either convention; links with ``flip`` are
refused): the inverse of :func:`reconkin.interop.rtb.to_rtb`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MachineError
from ..frames import rotation_to_rpy
from ..machine import Machine
from ..model import Joint, Placement
from ._common import clean
from .rtb import rtb_module

__all__ = ["from_rtb"]


def _placement(T, angle_unit: str) -> "Placement | None":
    T = np.asarray(getattr(T, "A", T), dtype=float)
    if np.allclose(T, np.eye(4), rtol=0, atol=1e-15):
        return None
    rpy = [clean(v, 1e-15) for v in rotation_to_rpy(T[:3, :3])]
    if angle_unit == "deg":
        rpy = [math.degrees(v) for v in rpy]
    return Placement(xyz=tuple(float(v) for v in T[:3, 3]), rpy=tuple(rpy))


def from_rtb(robot, *, length_unit: str = "m", angle_unit: str = "rad",
             name: "str | None" = None) -> Machine:
    """The machine of a Robotics Toolbox ``DHRobot`` (standard or modified DH).

    Parameters
    ----------
    robot : roboticstoolbox.DHRobot
    length_unit : str
        The label of the robot's lengths (the Toolbox's models are in metres); values
        are not rescaled.
    angle_unit : {"rad", "deg"}
        Unit of the machine's table (the Toolbox's radians converted).
    name : str, optional
        Default the robot's name.

    Raises
    ------
    MachineError
        Not a DHRobot, or a link with ``flip`` (the joint variable negated, which a DH
        table cannot hold).
    """
    rtb = rtb_module()
    if not isinstance(robot, rtb.DHRobot):
        raise MachineError(f"from_rtb: expected a roboticstoolbox DHRobot, got "
                           f"{type(robot).__name__} (export an ERobot to URDF and use "
                           f"from_urdf)")
    if angle_unit not in ("rad", "deg"):
        raise MachineError(f"from_rtb: angle_unit must be 'rad' or 'deg', got {angle_unit!r}")

    def angle(x: float) -> float:
        x = clean(float(x), 1e-15)
        return math.degrees(x) if angle_unit == "deg" else x

    joints = []
    for i, link in enumerate(robot.links, start=1):
        if link.isflip:
            raise MachineError(f"from_rtb: link {i} has flip=True (q negated); a DH "
                               f"table cannot hold it")
        qlim = None if link.qlim is None else tuple(float(v) for v in link.qlim)
        if link.isrevolute:
            qlim = qlim if qlim is None or angle_unit == "rad" else tuple(
                math.degrees(v) for v in qlim)
            joints.append(Joint("R", theta=angle(link.offset + link.theta),
                                d=float(link.d), a=float(link.a), alpha=angle(link.alpha),
                                angle_unit=angle_unit, qlim=qlim))
        else:
            joints.append(Joint("T", theta=angle(link.theta), d=float(link.offset + link.d),
                                a=float(link.a), alpha=angle(link.alpha),
                                angle_unit=angle_unit, qlim=qlim))
    title = name if name is not None else (robot.name or "Robotics Toolbox robot")
    base, tool = _placement(robot.base, angle_unit), _placement(robot.tool, angle_unit)
    source = f"Robotics Toolbox model {robot.name}" + (
        f" ({robot.manufacturer})" if getattr(robot, "manufacturer", "") else "")
    if robot.mdh:
        return Machine.from_modified(title, joints, source=source, length_unit=length_unit,
                                     angle_unit=angle_unit, base=base, tool=tool)
    return Machine(title, tuple(joints), source=source, length_unit=length_unit,
                   angle_unit=angle_unit, base=base, tool=tool)
