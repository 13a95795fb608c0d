"""The Robotics Toolbox for Python (``roboticstoolbox-python``, the ``rtb`` extra).

:func:`to_rtb` builds a ``DHRobot``: a standard machine of ``RevoluteDH`` and
``PrismaticDH`` links, a modified one (:attr:`~reconkin.Machine.convention`
``"modified"``) of ``RevoluteMDH`` and ``PrismaticMDH`` links from its table as
written. The table value of the joint variable is the link's ``offset`` (θ for an R
joint, d for a T joint), limits become ``qlim`` (radians, the machine's length unit),
the base and tool placements ``base`` and ``tool``. Lengths stay in the machine's
length unit (the Toolbox has none; its own models are in metres).

:func:`reconkin.interop.rtb_read.from_rtb` reads such a robot back.
"""

from __future__ import annotations


import numpy as np

from ..errors import MachineError
from ..model import Joint, MachineModel as Machine
from ._common import peer_joint, placements, require

__all__ = ["to_rtb"]


def rtb_module():
    """The ``roboticstoolbox`` module (MachineError naming the ``rtb`` extra when it
    is not installed)."""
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
    rtb = rtb_module()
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
