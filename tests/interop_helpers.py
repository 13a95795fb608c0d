"""Shared by the interchange tests: random machines with frames, SI conversion, errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import strategies as st

from reconkin import Machine
from reconkin.model import Placement

from strategies import angles_deg, lengths, machines

#: Twists of random machines for the URDF round trip: any angle but those within 1° of
#: 0 or 180° other than these exact values (the common normal of nearly parallel axes
#: lies far away and costs digits: see reconkin.interop.urdf).
urdf_twists = angles_deg.filter(lambda a: a in (0, 180, -180)
                                or 1 <= abs(a) <= 179) | st.sampled_from([0, 180, 90])

TOL = 1e-12


def rel_err(A, B) -> float:
    """``max |A − B|`` relative to the largest entry of B (at least 1)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    assert A.shape == B.shape, (A.shape, B.shape)
    return float(np.abs(A - B).max() / max(1.0, np.abs(B).max()))


@st.composite
def placements(draw):
    return Placement(xyz=tuple(draw(lengths) for _ in range(3)),
                     rpy=tuple(draw(angles_deg) for _ in range(3)))


@st.composite
def framed_machines(draw, max_joints=7, twist=urdf_twists) -> Machine:
    """A random machine (R/T mixed, degrees, mm) with or without base and tool frames."""
    m = draw(machines(max_joints=max_joints, twist=twist))
    base = draw(st.none() | placements())
    tool = draw(st.none() | placements())
    return replace(m, base=base, tool=tool)


def random_q(m: Machine, rng: np.random.Generator, length: float = 300.0) -> np.ndarray:
    return np.array([rng.uniform(-np.pi, np.pi) if j.is_rotational
                     else rng.uniform(-length, length) for j in m.joints])


def si_pose_jacobian(m: Machine, q: np.ndarray, scale: float):
    """reconkin's tool pose and world Jacobian at q, lengths multiplied by ``scale``
    (the URDF's metres): positions and the linear rows of R columns scale; a T
    column's linear rows are dimensionless."""
    T = m.fkine(q).copy()
    T[:3, 3] *= scale
    J = m.jacobian(q).copy()
    rot = np.array([j.is_rotational for j in m.joints])
    J[:3, rot] *= scale
    return T, J


def si_q(m: Machine, q: np.ndarray, scale: float) -> np.ndarray:
    return np.where([j.is_rotational for j in m.joints], q, q * scale)


def assert_same_machine(a: Machine, b: Machine, rng: np.random.Generator, poses: int = 3
                        ) -> None:
    """Same tool pose and world and tool-frame Jacobians at random q (1e-12)."""
    assert a.types == b.types
    for _ in range(poses):
        q = random_q(a, rng)
        assert rel_err(b.fkine(q), a.fkine(q)) < TOL
        for frame in ("base", "end-effector"):
            assert rel_err(b.jacobian(q, frame=frame), a.jacobian(q, frame=frame)) < TOL
