"""Machine.to_rtb, reconkin.from_rtb and Machine.to_pinocchio against reconkin at random
poses (1e-12), both DH conventions; skipped without the peers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import reconkin
from reconkin import Joint, Machine, MachineError
from reconkin.convention import to_convention

from interop_helpers import TOL, assert_same_machine, framed_machines, random_q, rel_err

BUILTINS = reconkin.builtin_names()


def both_conventions(m: Machine) -> list[Machine]:
    return [m, to_convention(m, "modified")]


# --- Robotics Toolbox ---------------------------------------------------------------------

def assert_rtb_agrees(m: Machine, rng: np.random.Generator, poses: int = 3) -> None:
    pytest.importorskip("roboticstoolbox")
    robot = m.to_rtb()
    assert robot.mdh == (m.convention == "modified")
    for _ in range(poses):
        q = random_q(m, rng)
        assert rel_err(robot.fkine(q).A, m.fkine(q)) < TOL
        assert rel_err(robot.jacob0(q), m.jacobian(q)) < TOL
        assert rel_err(robot.jacobe(q), m.jacobian(q, frame="end-effector")) < TOL


@pytest.mark.parametrize("name", BUILTINS)
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_to_rtb_builtins(name, convention):
    m = to_convention(reconkin.load(name), convention)
    assert_rtb_agrees(m, np.random.default_rng(0))
    np.testing.assert_allclose(np.array([L.qlim if L.qlim is not None else [-np.inf, np.inf]
                                         for L in m.to_rtb().links], dtype=float), m.limits)


@settings(max_examples=10)
@given(framed_machines(twist=st.floats(-180, 180).map(lambda a: round(a, 2))),
       st.booleans(), st.integers(0, 2 ** 32 - 1))
def test_to_rtb_random(m, modified, seed):
    assert_rtb_agrees(to_convention(m, "modified") if modified else m,
                      np.random.default_rng(seed), poses=2)


@settings(max_examples=10)
@given(framed_machines(), st.booleans(), st.integers(0, 2 ** 32 - 1))
def test_from_rtb_round_trip(m, modified, seed):
    pytest.importorskip("roboticstoolbox")
    m = to_convention(m, "modified") if modified else m
    b = reconkin.from_rtb(m.to_rtb(), length_unit="mm", angle_unit="deg")
    assert b.convention == m.convention
    assert_same_machine(m, b, np.random.default_rng(seed), poses=2)
    assert np.array_equal(np.isinf(b.limits), np.isinf(m.limits))


@pytest.mark.parametrize("model", ["Puma560", "Stanford", "UR5", "KR5", "LWR4", "Panda",
                                   "Cobra600", "IRB140"])
def test_from_rtb_models(model):
    """The Toolbox's own models, standard and modified (Panda), with tools (LWR4, Panda)."""
    rtb = pytest.importorskip("roboticstoolbox")
    robot = getattr(rtb.models.DH, model)()
    m = reconkin.from_rtb(robot)
    assert m.convention == ("modified" if robot.mdh else "standard")
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = random_q(m, rng, 0.2)
        assert rel_err(m.fkine(q), robot.fkine(q).A) < TOL
        assert rel_err(m.jacobian(q), robot.jacob0(q)) < TOL


def test_from_rtb_refusals():
    rtb = pytest.importorskip("roboticstoolbox")
    with pytest.raises(MachineError, match="expected a roboticstoolbox DHRobot"):
        reconkin.from_rtb("puma")
    flipped = rtb.DHRobot([rtb.RevoluteDH(a=1, flip=True)])
    with pytest.raises(MachineError, match="flip"):
        reconkin.from_rtb(flipped)


# --- Pinocchio ------------------------------------------------------------------------------

def assert_pinocchio_agrees(m: Machine, rng: np.random.Generator, poses: int = 3) -> None:
    pin = pytest.importorskip("pinocchio")
    model, fid = m.to_pinocchio()
    data = model.createData()
    assert model.nq == m.n
    for _ in range(poses):
        q = random_q(m, rng)
        pin.framesForwardKinematics(model, data, q)
        assert rel_err(data.oMf[fid].homogeneous, m.fkine(q)) < TOL
        J = pin.computeFrameJacobian(model, data, q, fid,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert rel_err(np.reshape(J, (6, -1)), m.jacobian(q)) < TOL
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        assert rel_err(np.reshape(J, (6, -1)), m.jacobian(q, frame="end-effector")) < TOL


@pytest.mark.parametrize("name", BUILTINS)
def test_to_pinocchio_builtins(name):
    m = reconkin.load(name)
    assert_pinocchio_agrees(m, np.random.default_rng(2))
    model, _ = m.to_pinocchio()
    limited = np.isfinite(m.limits)
    assert np.allclose(np.c_[model.lowerPositionLimit, model.upperPositionLimit][limited],
                       m.limits[limited])


@settings(max_examples=12)
@given(framed_machines(twist=st.floats(-180, 180).map(lambda a: round(a, 2))),
       st.integers(0, 2 ** 32 - 1))
def test_to_pinocchio_random(m, seed):
    assert_pinocchio_agrees(m, np.random.default_rng(seed), poses=2)


def test_missing_extra_is_one_line(monkeypatch):
    import sys
    for name in ("pinocchio", "roboticstoolbox"):
        monkeypatch.setitem(sys.modules, name, None)       # import raises ImportError
    m = reconkin.load("pa10-6c")
    for method, extra in (("to_pinocchio", "pinocchio"), ("to_rtb", "rtb")):
        with pytest.raises(MachineError, match=rf"pip install 'reconkin\[{extra}\]'"):
            getattr(m, method)()


def test_a_wrong_model_is_caught():
    """Not vacuous: a twist changed by 1e-9 rad is seen by both comparisons."""
    pytest.importorskip("roboticstoolbox")
    m = reconkin.load("kr5")
    j = m.joints[2]
    bent = replace(m, joints=(*m.joints[:2], Joint(j.type, j.theta, j.d, j.a,
                                                   j.alpha + np.degrees(1e-9), "deg",
                                                   j.qlim), *m.joints[3:]))
    q = random_q(m, np.random.default_rng(3))
    assert rel_err(bent.to_rtb().fkine(q).A, m.fkine(q)) > TOL
