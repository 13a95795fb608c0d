"""What the interchange modules share: the optional peers, a machine's fixed frames.

A standard DH row ``A_i(q) = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`` with the joint
variable added to θ (R) or d (T) splits into the joint's motion about or along
``z_{i−1}`` followed by a fixed transform: ``A_i(q) = M(q) · F_i`` with ``M(q) = Rz(q)``
or ``Tz(q)`` and ``F_i = A_i(0)`` (``Rz`` and ``Tz`` commute). Every peer model is
built from that split: the base placement, then per joint its motion and ``F_i``,
then the tool placement.
"""

from __future__ import annotations

import importlib
import math
from types import ModuleType

import numpy as np

from ..algebra import FLOAT
from ..errors import MachineError
from ..compiled_state import compiled
from ..kinematics import link_transform
from ..model import Joint, MachineModel as Machine

__all__ = ["require", "peer_joint", "peer_joint_names", "fixed_parts", "placements",
           "SI_SCALE", "si_scale", "clean"]

#: Metres per unit of the length units a URDF can be written from.
SI_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}


def require(module: str, extra: str, what: str) -> ModuleType:
    """``import module``, or a one-line MachineError naming the extra to install."""
    try:
        return importlib.import_module(module)
    except Exception as exc:             # ImportError, or a broken binary wheel
        raise MachineError(f"{what} needs the {module!r} package ({type(exc).__name__}: "
                           f"{exc}); install it with: pip install 'reconkin[{extra}]'"
                           ) from None


#: The peers a joint type names its joint in (:class:`reconkin.joint_types.JointType`).
PEERS = {"urdf": "URDF", "pinocchio": "Pinocchio", "toolbox": "Robotics Toolbox"}


def peer_joint(joint: Joint, i: int, peer: str, what: str) -> str:
    """The name of joint ``i``'s type in ``peer`` (a key of :data:`PEERS`: ``"revolute"``
    for an R joint in a URDF), or a one-line MachineError naming ``what``."""
    name = getattr(joint.kind, peer)
    if name is None:
        raise MachineError(f"{what}: joint {i}: type {joint.type!r} ({joint.kind.name}) "
                           f"has no {PEERS[peer]} joint")
    return name


def peer_joint_names(machine: Machine, reserved: "set[str]", what: str) -> list[str]:
    """The names of the machine's joints in a peer model: the name a joint was given
    (:attr:`~reconkin.model.Joint.name`), else ``joint<i>``; a one-line MachineError
    naming ``what`` when a given name is one the peer model holds already (another
    joint's ``joint<k>``, or one of ``reserved``, e.g. the fixed joints of a URDF)."""
    names = [j.name or f"joint{i}" for i, j in enumerate(machine.joints, start=1)]
    for i, (joint, name) in enumerate(zip(machine.joints, names), start=1):
        if joint.name and (name in reserved or names.count(name) > 1):
            raise MachineError(f"{what}: joint {i}: name {name!r} is also the name of "
                               f"another joint of the exported model; rename the joint")
    return names


def si_scale(length_unit: str, what: str) -> float:
    """Metres per ``length_unit`` (:data:`SI_SCALE`), else MachineError naming ``what``."""
    scale = SI_SCALE.get(length_unit)
    if scale is None:
        raise MachineError(f"{what}: length unit {length_unit!r} cannot be converted to "
                           f"metres; use one of {', '.join(SI_SCALE)} (set the machine's "
                           f"length_unit)")
    return scale


def _trig(angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return (0.0 if abs(c) < 1e-15 else c), (0.0 if abs(s) < 1e-15 else s)


def fixed_parts(machine: Machine, scale: float = 1.0) -> list[np.ndarray]:
    """``F_i = A_i(0)`` of every row (4×4; eq. 1, :func:`reconkin.kinematics.link_transform`),
    lengths multiplied by ``scale``."""
    out = []
    for r in machine.dh:
        F = np.eye(4)
        F[:3, :] = np.reshape(link_transform((*_trig(r.theta), r.d * scale, r.a * scale,
                                              r.sa, r.ca), FLOAT), (3, 4))
        out.append(F + 0.0)
    return out


def placements(machine: Machine, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The base and tool placements as 4×4 arrays (identity when absent), lengths
    multiplied by ``scale``."""
    out = []
    for T in compiled(machine).frames:
        T = np.eye(4) if T is None else np.array(T, dtype=float)
        T[:3, 3] *= scale
        out.append(T)
    return out[0], out[1]


def clean(value: float, tol: float = 1e-13) -> float:
    """``value`` with rounding noise below ``tol`` made 0 (and -0.0 made 0.0)."""
    return 0.0 if abs(value) < tol else float(value)
