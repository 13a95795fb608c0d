"""How far a DH machine recovered from a URDF chain is from the chain itself.

The chain's own forward kinematics (each joint's origin, then its rotation about or
translation along its axis: no DH) and the machine's are compared at q = 0 and at
:data:`SAMPLES` joint vectors drawn with a fixed seed within the joint limits (R
joints without limits in [−π, π], T joints without limits within ± the chain's
length). Compared are the pose of the tip link (the machine's tool) and the poses of
the links moved by the joints before the last (each through its fixed transform from
the machine's DH frame at q = 0). The residual is the largest position difference
(metres) and the largest orientation difference (radians) over them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MachineError
from ..frames import rotation_log, skew
from ..model import MachineModel as Machine, short_repr
from ..transforms import fkine_all
from ._common import SI_SCALE, placements

__all__ = ["UrdfResidual", "residual", "SAMPLES", "MIN_REACH", "SEED"]

#: Random joint vectors compared (q = 0 is compared too).
SAMPLES = 48
#: The least reach (m) that positions are measured against.
MIN_REACH = 1e-3
#: The seed of the random joint vectors (the residual of a file is always the same).
SEED = 0


@dataclass(frozen=True)
class UrdfResidual:
    """The residual of a machine recovered from a URDF file.

    Attributes
    ----------
    position : float
        The largest position difference (m) between a link of the file and the machine.
    angle : float
        The largest orientation difference (rad).
    link : str
        The URDF link whose difference, relative to the tolerance, is largest.
    reach : float
        The chain's reach (m): the sum of its joint origins' lengths and T joints'
        largest travels (at least :data:`MIN_REACH`); positions are allowed
        ``residual_tol · reach``.
    samples : int
        The number of joint vectors compared.
    """

    position: float
    angle: float
    link: str
    reach: float
    samples: int

    def __str__(self) -> str:
        return (f"residual {self.position:.1e} m, {self.angle:.1e} rad over "
                f"{self.samples} joint vectors")


def _motion(joint, q: float) -> np.ndarray:
    """The joint's motion by ``q`` (rad or m) about or along its unit axis, 4×4."""
    T = np.eye(4)
    if joint.kind == "prismatic":
        T[:3, 3] = q * joint.axis
    else:
        K = skew(joint.axis)
        T[:3, :3] += math.sin(q) * K + (1.0 - math.cos(q)) * (K @ K)
    return T


def _segments(joints) -> list:
    """The chain as ``[(F_1, joint_1), ..., (F_n, joint_n), (F_tip, None)]``: each
    moving joint with the product of the origins since the previous one (its own
    included), and the fixed transform from the last to the tip link."""
    out, F = [], np.eye(4)
    for joint in joints:
        F = F @ joint.origin
        if joint.moving:
            out.append((F, joint))
            F = np.eye(4)
    return out + [(F, None)]


def _file_frames(segments, q: np.ndarray) -> list[np.ndarray]:
    """The file's poses, at ``q`` (SI), of the child link of every moving joint and of
    the tip link (the last entry)."""
    T, out = np.eye(4), []
    for (F, joint), value in zip(segments[:-1], q):
        T = T @ F @ _motion(joint, value)
        out.append(T)
    return out + [T @ segments[-1][0]]


def _machine_frames(machine: Machine, q: np.ndarray) -> list[np.ndarray]:
    """The machine's world poses (lengths in metres) of DH frames 1..n at ``q`` (SI)
    and of the tool (the last entry)."""
    scale = SI_SCALE[machine.length_unit]
    rot = np.array([j.is_rotational for j in machine.joints])
    T = fkine_all(machine, np.where(rot, q, q / scale))
    T[:, :3, 3] *= scale
    base, tool = placements(machine, scale)
    frames = list(base @ T[1:])
    return frames + [frames[-1] @ tool]


def _samples(moving, length: float) -> np.ndarray:
    """q = 0 and :data:`SAMPLES` random joint vectors (SI, seed :data:`SEED`) within the
    limits (an R joint whose limits span more than a turn, or none, within [−π, π]; a
    T joint without limits within ±``length``)."""
    spans = [(-length, length) if j.kind == "prismatic" else (-math.pi, math.pi)
             for j in moving]
    for k, j in enumerate(moving):
        if j.limits is not None and (j.kind == "prismatic"
                                     or j.limits[1] - j.limits[0] <= 2 * math.pi):
            spans[k] = j.limits
    lo, hi = np.array(spans).T
    random = np.random.default_rng(SEED).uniform(lo, hi, (SAMPLES, len(moving)))
    return np.vstack([np.zeros(len(moving)), random])


def _differences(machine: Machine, joints, qs: np.ndarray
                 ) -> "tuple[np.ndarray, np.ndarray]":
    """The largest position (m) and orientation (rad) differences over ``qs`` (the
    first row 0) of the links moved by the joints before the last, each placed on its
    DH frame by its transform at q = 0, and of the tip link (the last entries)."""
    segments = _segments(joints)
    fixed = None
    position = angle = 0.0
    for q in qs:
        file, ours = _file_frames(segments, q), _machine_frames(machine, q)
        file, ours = file[:-2] + file[-1:], ours[:-2] + ours[-1:]   # frame n: the tool
        if fixed is None:
            fixed = [np.linalg.solve(M, F) for M, F in zip(ours[:-1], file[:-1])]
        ours = [M @ C for M, C in zip(ours[:-1], fixed)] + ours[-1:]
        position = np.maximum(position, [np.linalg.norm(M[:3, 3] - F[:3, 3])
                                         for M, F in zip(ours, file)])
        angle = np.maximum(angle, [np.linalg.norm(rotation_log(M[:3, :3].T @ F[:3, :3]))
                                   for M, F in zip(ours, file)])
    return position, angle


def residual(machine: Machine, joints, tol: float) -> UrdfResidual:
    """The residual of ``machine`` recovered from the URDF ``joints`` (their values as
    written), or MachineError naming the first link beyond ``tol``.

    Parameters
    ----------
    machine : Machine
        The recovered machine (a row per moving joint, same order).
    joints : list of UrdfJoint
        The chain from the base link to the tip link.
    tol : float
        Positions may differ by ``tol · reach``, orientations by ``tol`` rad.
    """
    moving = [j for j in joints if j.moving]
    length = max(sum(float(np.linalg.norm(j.xyz)) for j in joints), MIN_REACH)
    qs = _samples(moving, length)
    reach = length + sum(float(np.abs(qs[:, k]).max())
                         for k, j in enumerate(moving) if j.kind == "prismatic")
    names = [j.child for j in moving[:-1]] + [joints[-1].child]
    position, angle = _differences(machine, joints, qs)
    relative = np.maximum(position / reach, angle)
    over = np.flatnonzero(relative > tol)
    if over.size:
        k = int(over[0])
        raise MachineError(
            f"the DH table recovered differs from the file: at link {short_repr(names[k])} "
            f"the poses differ by up to {position[k]:.2g} m and {angle[k]:.2g} rad over "
            f"{len(qs)} joint vectors, beyond residual_tol={tol:g} ({tol * reach:.2g} m, "
            f"{tol:g} rad): it is not a model of the file")
    k = int(np.argmax(relative))
    return UrdfResidual(float(position.max()), float(angle.max()), names[k], reach, len(qs))
