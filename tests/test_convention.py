"""Modified DH tables: the conversion to and from the standard convention, against an
independent product of Craig's link transforms and the Robotics Toolbox's MDH classes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reconkin
from reconkin import Machine
from reconkin.convention import to_convention
from reconkin.errors import MachineError
from reconkin.model import Joint, Placement
from test_jacobian import fd_jacobian

from_modified = Machine.from_modified


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _t(x, y, z):
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def _place(p, unit):
    if p is None:
        return np.eye(4)
    k = math.pi / 180 if unit == "deg" else 1.0
    r, pi, y = (float(v) * k for v in p.rpy)
    R = _rz(y) @ (np.array([[math.cos(pi), 0, math.sin(pi), 0], [0, 1, 0, 0],
                            [-math.sin(pi), 0, math.cos(pi), 0], [0, 0, 0, 1.0]])) @ _rx(r)
    return _t(*(float(v) for v in p.xyz)) @ R


def craig_fk(rows, q, unit, base=None, tool=None):
    """Π Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i), written out here, not from reconkin."""
    k = math.pi / 180 if unit == "deg" else 1.0
    T = _place(base, unit)
    for row, qi in zip(rows, q):
        th = row.theta * k + (qi if row.type == "R" else 0.0)
        d = row.d + (qi if row.type == "T" else 0.0)
        T = T @ _rx(row.alpha * k) @ _t(row.a, 0, 0) @ _rz(th) @ _t(0, 0, d)
    return T @ _place(tool, unit)


rows_strategy = st.lists(
    st.tuples(st.sampled_from("RT"), st.floats(-180, 180), st.floats(-500, 500),
              st.floats(-500, 500), st.sampled_from([0, 90, -90, 180, 30, -45.5])),
    min_size=1, max_size=7)
placement_strategy = st.one_of(
    st.none(), st.builds(lambda x, r: Placement(xyz=x, rpy=r),
                         st.tuples(*[st.floats(-300, 300)] * 3),
                         st.tuples(*[st.floats(-180, 180)] * 3)))


def _machine(rows, base, tool):
    joints = [Joint(t, theta=th, d=d, a=a, alpha=al, angle_unit="deg")
              for t, th, d, a, al in rows]
    return from_modified("random MDH", joints, length_unit="mm", angle_unit="deg",
                         base=base, tool=tool)


@settings(max_examples=60, deadline=None)
@given(rows_strategy, placement_strategy, placement_strategy, st.integers(0, 2**32 - 1))
def test_modified_fk_equals_craigs_product(rows, base, tool, seed):
    m = _machine(rows, base, tool)
    assert m.convention == "modified"
    q = np.random.default_rng(seed).uniform(-2, 2, m.n)
    ref = craig_fk(m.modified.joints, q, "deg", base, tool)
    scale = 1 + np.abs(ref).max()
    assert np.abs(m.fkine(q) - ref).max() <= 1e-9 * scale
    # the round trips: the file, and the other convention
    assert reconkin.loads(reconkin.dumps(m)) == m
    s = to_convention(m, "standard")
    assert s.convention == "standard" and np.abs(s.fkine(q) - ref).max() <= 1e-9 * scale
    back = to_convention(s, "modified")
    assert np.abs(back.fkine(q) - ref).max() <= 1e-9 * scale
    assert np.abs(back.jacobian(q) - m.jacobian(q)).max() <= 1e-9 * scale


def test_jacobians_of_a_modified_machine():
    """Both methods, the kernels and finite differences agree on a modified table."""
    rows = [Joint("R", 0, 300, 0, 0, "deg"), Joint("T", 90, 50, 0, -90, "deg"),
            Joint("R", 10, 0, 400, 0, "deg"), Joint("R", 0, 350, 25, -90, "deg"),
            Joint("R", 0, 0, 0, 90, "deg"), Joint("R", 0, 80, 0, -90, "deg")]
    m = from_modified("mdh", rows, length_unit="mm", angle_unit="deg",
                      tool=Placement(xyz=(0, 0, 120)))
    q = np.array([0.3, 120.0, -0.7, 0.2, 0.9, -0.4])
    J = m.jacobian(q)
    assert np.abs(J - fd_jacobian(m, q, h=1e-6)).max() <= 1e-5 * np.abs(J).max()
    assert np.abs(m.jacobian(q, method="newton-euler") - J).max() <= 1e-9 * np.abs(J).max()
    Q = np.array([q, q * 0.5])
    Jb = m.jacobian_batch(Q, backend="reference")
    assert np.abs(Jb[0] - J).max() <= 1e-9 * np.abs(J).max()
    T = m.fkine(q)
    sol = m.ikine(T, q0=q + 0.05)
    assert sol.success and np.abs(m.fkine(sol.q) - T).max() <= 1e-5 * 1000


def test_standard_to_modified_moves_the_last_link_into_the_tool():
    m = reconkin.load("five-axis-head-head")
    mdh = to_convention(m, "modified")
    q = np.random.default_rng(1).uniform(-1, 1, m.n)
    assert np.abs(mdh.fkine(q) - m.fkine(q)).max() <= 1e-9 * 1000
    assert mdh.modified.joints[0].a == 0 and mdh.modified.joints[0].alpha == 0
    assert [j.alpha for j in mdh.modified.joints[1:]] == [j.alpha for j in m.joints[:-1]]
    assert reconkin.loads(reconkin.dumps(mdh)) == mdh
    assert to_convention(m, "standard") is m


def test_singular_conditions_do_not_depend_on_the_convention():
    from reconkin.singularity import singular_conditions
    m = reconkin.load("pa10-6c")
    a = singular_conditions(m)
    b = singular_conditions(to_convention(m, "modified"))
    assert sorted(map(str, a.factors)) == sorted(map(str, b.factors))


def test_bad_convention():
    text = reconkin.dumps(reconkin.load("pa10-6c")).replace(
        'angle_unit = "deg"', 'angle_unit = "deg"\nconvention = "craig"')
    with pytest.raises(MachineError, match=r":5: 'convention' must be 'standard' or "
                                           r"'modified', got 'craig'"):
        reconkin.loads(text, "m.toml")
    with pytest.raises(MachineError, match="convention"):
        to_convention(reconkin.load("pa10-6c"), "Craig")


def test_against_the_robotics_toolbox_mdh_classes():
    rtb = pytest.importorskip("roboticstoolbox")
    sm = pytest.importorskip("spatialmath")
    rng = np.random.default_rng(11)
    for _ in range(20):
        n = int(rng.integers(2, 7))
        types = rng.choice(["R", "T"], n)
        alphas = rng.choice([0, 90, -90, 180, 37.0], n)
        rows = [Joint(t, theta=float(rng.uniform(-90, 90)), d=float(rng.uniform(-300, 300)),
                      a=float(rng.uniform(-300, 300)), alpha=float(al), angle_unit="deg")
                for t, al in zip(types, alphas)]
        m = from_modified("mdh", rows, length_unit="mm", angle_unit="deg")
        links = []
        for r in rows:
            al, th = math.radians(r.alpha), math.radians(r.theta)
            if r.type == "R":
                links.append(rtb.RevoluteMDH(d=r.d, a=r.a, alpha=al, offset=th))
            else:
                links.append(rtb.PrismaticMDH(theta=th, a=r.a, alpha=al, offset=r.d))
        robot = rtb.DHRobot(links)
        for _ in range(5):
            q = rng.uniform(-1.5, 1.5, n)
            ref_T = np.asarray(robot.fkine(q).A)
            ref_J = np.asarray(robot.jacob0(q))
            scale = 1 + np.abs(ref_T).max()
            assert np.abs(m.fkine(q) - ref_T).max() <= 1e-12 * scale
            assert np.abs(m.jacobian(q) - ref_J).max() <= 1e-12 * scale
    del sm
