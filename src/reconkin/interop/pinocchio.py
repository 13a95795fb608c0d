"""Pinocchio (PyPI ``pin``, the ``pinocchio`` extra): a model of a machine.

:func:`to_pinocchio` builds the model directly, without a file: one ``JointModelRZ``
(R) or ``JointModelPZ`` (T) per row, each placed in its parent joint's frame by the
previous row's fixed part ``A_{i−1}(0)`` (the base placement for joint 1) and named
as the machine's joint (``joint<i>`` for a joint without a name), and an
operational frame ``tool`` at ``A_n(0) · tool``. Lengths stay in the machine's unit
(Pinocchio has none); no inertias (kinematics only). Then
``pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)`` is
``machine.jacobian(q)`` (rows v, ω, world axes, at the tool point) and
``data.oMf[fid]`` is ``machine.fkine(q)``. A URDF of the machine
(:func:`reconkin.interop.urdf.to_urdf`, in metres) can also be read by
``pin.buildModelFromXML``; its tool frame is named ``tool``.
"""

from __future__ import annotations

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine, real_numbers
from ._common import fixed_parts, peer_joint, peer_joint_names, placements, require

__all__ = ["to_pinocchio", "configuration"]


def to_pinocchio(machine: Machine, tool_name: str = "tool"):
    """``(model, frame_id)``: a ``pinocchio.Model`` of the machine and the id of its
    tool frame.

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> import pinocchio as pin                    # doctest: +SKIP
    >>> m = reconkin.load("pa10-6c")
    >>> model, fid = m.to_pinocchio()              # doctest: +SKIP
    >>> data = model.createData()                  # doctest: +SKIP
    >>> pin.framesForwardKinematics(model, data, np.full(6, 0.1))  # doctest: +SKIP
    >>> np.allclose(data.oMf[fid].homogeneous, m.fkine([0.1] * 6))  # doctest: +SKIP
    True
    """
    pin = require("pinocchio", "pinocchio", "the Pinocchio interchange")
    if not isinstance(machine, Machine):
        raise MachineError(f"to_pinocchio: expected a Machine, got "
                           f"{type(machine).__name__}")

    def se3(T: np.ndarray):
        return pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))

    base, tool = placements(machine)
    model = pin.Model()
    model.name = machine.name
    parent, placement = 0, base
    names = peer_joint_names(machine, {"universe"}, "to_pinocchio")
    for i, (joint, F) in enumerate(zip(machine.joints, fixed_parts(machine)), start=1):
        jmodel = getattr(pin, "JointModel" + peer_joint(joint, i, "pinocchio",
                                                        "to_pinocchio"))()
        kwargs = {}
        if joint.qlim is not None:
            lo, hi = joint.limits
            kwargs = dict(max_effort=np.zeros(1), max_velocity=np.zeros(1),
                          min_config=np.array([lo]), max_config=np.array([hi]))
        parent = model.addJoint(parent, jmodel, se3(placement), names[i - 1],
                                **kwargs)
        placement = F
    fid = model.addFrame(pin.Frame(tool_name, parent, se3(placement @ tool),
                                   pin.FrameType.OP_FRAME))
    return model, fid


def configuration(model, q) -> np.ndarray:
    """The Pinocchio configuration of ``model`` for the joint values ``q`` (one per
    joint): as they are, except for the joints of ``nq = 2`` that Pinocchio's URDF
    parser makes of ``continuous`` joints, which take ``(cos q_i, sin q_i)``.

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> import pinocchio as pin                    # doctest: +SKIP
    >>> model = pin.buildModelFromXML(reconkin.load("pa10-6c").to_urdf())  # doctest: +SKIP
    >>> configuration(model, np.zeros(6)).shape    # doctest: +SKIP
    (12,)
    """
    q = real_numbers(q, "q").astype(float).reshape(-1)
    joints = list(model.joints)[1:]
    if len(joints) != q.size:
        raise MachineError(f"the model has {len(joints)} joints, got {q.size} values")
    out = []
    for joint, value in zip(joints, q):
        out += [np.cos(value), np.sin(value)] if joint.nq == 2 else [value]
    return np.array(out)
