"""reconkin against an independent implementation: the Robotics Toolbox for Python.

The Robotics Toolbox (``roboticstoolbox-python``, the ``rtb`` extra) is skipped cleanly
when it is not installed. Its ``DHRobot`` of ``RevoluteDH``/``PrismaticDH`` links uses the
same standard DH link transform as reconkin, ``A = Rz(θ)·Tz(d)·Tx(a)·Rx(α)``, with the
joint variable added to θ (R joint, table θ as the offset) or to d (T joint, table d as
the offset). The robot is built from the machine's table as written (the angles
converted from its ``angle_unit`` here, not by reconkin), and compared at random poses:

* ``fkine`` (4×4) against ``Machine.fkine``;
* ``jacob0`` (rows ``(v, ω)``, base frame) against ``Machine.jacobian(q)``;
* ``jacobe`` (rows ``(v, ω)``, end-effector frame) against
  ``Machine.jacobian(q, frame="end-effector")``;

both Jacobian methods of reconkin, to 1e-9 relative to the largest entry (at least 1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import reconkin
from reconkin import Joint, Machine, gkm

rtb = pytest.importorskip("roboticstoolbox")

from strategies import machine_and_q  # noqa: E402

TOL = 1e-9
METHODS = ("vector", "newton-euler")


def rel_err(A: np.ndarray, B: np.ndarray) -> float:
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    assert A.shape == B.shape, (A.shape, B.shape)
    return float(np.abs(A - B).max() / max(1.0, np.abs(B).max()))


def to_rad(value: float, unit: str) -> float:
    return math.radians(value) if unit == "deg" else float(value)


def dh_robot(m: Machine):
    """The machine's standard DH table as a Robotics Toolbox ``DHRobot``."""
    links = []
    for j in m.joints:
        theta, alpha = to_rad(j.theta, m.angle_unit), to_rad(j.alpha, m.angle_unit)
        if j.type == "R":
            links.append(rtb.RevoluteDH(d=j.d, a=j.a, alpha=alpha, offset=theta))
        else:
            links.append(rtb.PrismaticDH(theta=theta, a=j.a, alpha=alpha, offset=j.d))
    return rtb.DHRobot(links, name=m.name)


def differences(m: Machine, q: np.ndarray) -> dict:
    """Relative differences between reconkin and the Robotics Toolbox at q."""
    robot = dh_robot(m)
    out = {"fkine": rel_err(m.fkine(q), robot.fkine(q).A)}
    J0, Je = robot.jacob0(q), robot.jacobe(q)
    for method in METHODS:
        out[f"jacob0 {method}"] = rel_err(m.jacobian(q, method=method, frame="base"), J0)
        out[f"jacobe {method}"] = rel_err(
            m.jacobian(q, method=method, frame="end-effector"), Je)
    return out


def random_q(m: Machine, rng: np.random.Generator, length: float = 1000.0) -> np.ndarray:
    return np.array([rng.uniform(-np.pi, np.pi) if j.type == "R" else rng.uniform(-length, length)
                     for j in m.joints])


def assert_agree(m: Machine, q: np.ndarray) -> None:
    diff = differences(m, q)
    assert len(diff) == 1 + 2 * len(METHODS)
    bad = {k: v for k, v in diff.items() if not v <= TOL}
    assert not bad, f"{m.name} at q={q.tolist()}: {bad}"


@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b"])
@pytest.mark.parametrize("seed", range(5))
def test_builtin_machines_agree_with_rtb(name, seed):
    m = reconkin.load(name)
    assert_agree(m, random_q(m, np.random.default_rng(seed)))


def test_pa10_home_pose_in_rtb():
    """The table is read the same way by both: at q = 0 the PA10 points straight up."""
    T = dh_robot(reconkin.load("pa10-6c")).fkine(np.zeros(6)).A
    np.testing.assert_allclose(T[:3, 3], [0, 0, 1317], atol=1e-9)


@given(machine_and_q())
def test_random_machines_agree_with_rtb(mq):
    m, q = mq
    assert_agree(m, q)


@st.composite
def radian_machines(draw):
    """Random machines written in radians (the strategies module writes degrees)."""
    n = draw(st.integers(1, 7))
    angle = st.floats(-math.pi, math.pi, allow_nan=False)
    length = st.floats(-500, 500, allow_nan=False)
    js = [Joint(draw(st.sampled_from("RT")), theta=draw(angle), d=draw(length),
                a=draw(length), alpha=draw(angle), angle_unit="rad") for _ in range(n)]
    m = Machine("random-rad", js, length_unit="m", angle_unit="rad")
    return m, random_q(m, np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1))), 300)


@given(radian_machines())
def test_random_radian_machines_agree_with_rtb(mq):
    m, q = mq
    assert_agree(m, q)


@settings(max_examples=20)
@given(st.sampled_from(gkm.configurations()), st.integers(0, 2 ** 32 - 1))
def test_gkm_structures_agree_with_rtb(c, seed):
    rng = np.random.default_rng(seed)
    g = gkm.Geometry(tuple(rng.uniform(-180, 180, 6).round(2)),
                     tuple(rng.uniform(-500, 500, 6).round(2)),
                     tuple(rng.uniform(-500, 500, 6).round(2)))
    m = gkm.specialise(c, g)
    assert_agree(m, random_q(m, rng, 300))


def test_the_comparison_sees_a_wrong_table():
    """The check is not vacuous: a robot with one twist changed by 1e-6 rad is caught."""
    m = reconkin.load("pa10-6c")
    q = random_q(m, np.random.default_rng(0))
    j = m.joints[1]
    bent = Machine(m.name, [*m.joints[:1], Joint(j.type, j.theta, j.d, j.a,
                                                 j.alpha + math.degrees(1e-6), "deg"),
                            *m.joints[2:]], angle_unit="deg")
    robot = dh_robot(bent)
    assert rel_err(m.fkine(q), robot.fkine(q).A) > TOL
    assert rel_err(m.jacobian(q), robot.jacob0(q)) > TOL


def test_builtin_puma560_is_the_toolbox_model():
    """The built-in PUMA 560 is the Robotics Toolbox's own Puma560 (m there, mm here),
    its limits included."""
    m, r = reconkin.load("puma560"), rtb.models.DH.Puma560()
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, 6)
        T = r.fkine(q).A
        T[:3, 3] *= 1000.0
        J = r.jacob0(q)
        J[:3] *= 1000.0
        assert rel_err(m.fkine(q), T) < TOL
        assert rel_err(m.jacobian(q), J) < TOL
    np.testing.assert_allclose(m.limits, np.array([L.qlim for L in r.links]), rtol=1e-12)
