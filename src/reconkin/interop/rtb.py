"""The Robotics Toolbox for Python (``roboticstoolbox-python``, the ``rtb`` extra).

:func:`to_rtb` builds a ``DHRobot``: a standard machine of ``RevoluteDH`` and
``PrismaticDH`` links, a modified one (:attr:`~reconkin.Machine.convention`
``"modified"``) of ``RevoluteMDH`` and ``PrismaticMDH`` links from its table as
written. The table value of the joint variable is the link's ``offset`` (θ for an R
joint, d for a T joint), limits become ``qlim`` (radians, the machine's length unit),
the base and tool placements ``base`` and ``tool``. Lengths stay in the machine's
length unit (the Toolbox has none; its own models are in metres).

:func:`from_rtb` reads such a robot back (a ``DHRobot``, either convention; links
with ``flip`` are refused).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MachineError
from ..frames import rotation_to_rpy
from ..machine import Machine
from ..model import Joint, Placement
from ._common import clean, peer_joint, placements, require

__all__ = ["to_rtb", "from_rtb"]


def _rtb():
    return require("roboticstoolbox", "rtb", "the Robotics Toolbox interchange")


def _qlim(joint: Joint):
    return None if joint.qlim is None else list(joint.limits)


def to_rtb(machine: Machine):
    """A ``roboticstoolbox.DHRobot`` with the same tool pose and Jacobians as
    ``machine`` at every q (``fkine``, ``jacob0`` = ``machine.jacobian(q)``,
    ``jacobe`` = ``frame="end-effector"``).

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> robot = m.to_rtb()                         # doctest: +SKIP
    >>> np.allclose(robot.fkine([0.1] * 6).A, m.fkine([0.1] * 6))   # doctest: +SKIP
    True
    """
    rtb = _rtb()
    from spatialmath import SE3
    if not isinstance(machine, Machine):
        raise MachineError(f"to_rtb: expected a Machine, got {type(machine).__name__}")
    base, tool = placements(machine)
    modified = machine.convention == "modified"
    if modified:
        rows = machine.modified.joints
        base = np.eye(4) if machine.modified.base is None else placements(
            type(machine)(machine.name, machine.joints, angle_unit=machine.angle_unit,
                    base=machine.modified.base))[0]
    else:
        rows = machine.joints
    links = []
    for i, joint in enumerate(rows, start=1):
        name = peer_joint(joint, i, "toolbox", "to_rtb")       # e.g. RevoluteDH
        link = getattr(rtb, name[:-2] + "MDH" if modified else name)
        theta, alpha, d = joint.theta_rad, joint.alpha_rad, float(joint.d)
        fixed = {"d": d, "offset": theta} if joint.is_rotational else {"theta": theta,
                                                                       "offset": d}
        links.append(link(a=float(joint.a), alpha=alpha, qlim=_qlim(joint), **fixed))
    return rtb.DHRobot(links, name=machine.name, base=SE3(base, check=False),
                       tool=SE3(tool, check=False))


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
    rtb = _rtb()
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
