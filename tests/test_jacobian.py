"""The two Jacobian methods against each other, finite differences, and symbolics."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings

import reconkin
from reconkin.transforms import geometry_symbols, joint_symbols
from strategies import machine_and_q


def rel_err(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.abs(A - B).max() / max(1.0, np.abs(B).max()))


def diag_rr(R: np.ndarray) -> np.ndarray:
    D = np.zeros((6, 6))
    D[:3, :3] = D[3:, 3:] = R
    return D


def fd_jacobian(m: reconkin.Machine, q: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """Central finite differences of fkine: linear rows from the position, angular
    rows from the rotation (vee of dR·Rᵀ)."""
    J = np.zeros((6, m.n))
    for i in range(m.n):
        dq = np.zeros(m.n)
        dq[i] = h
        Tp, Tm = m.fkine(q + dq), m.fkine(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ m.fkine(q)[:3, :3].T
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


@given(machine_and_q())
def test_vector_base_equals_rotated_newton_euler(mq):
    m, q = mq
    Jv = m.jacobian(q, method="vector", frame="base")
    Jne = m.jacobian(q, method="newton-euler", frame="end-effector")
    R = m.fkine(q)[:3, :3]
    assert rel_err(Jv, diag_rr(R) @ Jne) < 1e-12


@given(machine_and_q())
def test_both_frames_of_both_methods_agree(mq):
    m, q = mq
    for frame in ("base", "end-effector"):
        Jv = m.jacobian(q, method="vector", frame=frame)
        Jn = m.jacobian(q, method="newton-euler", frame=frame)
        assert rel_err(Jv, Jn) < 1e-12


@given(machine_and_q())
def test_vector_jacobian_equals_finite_differences(mq):
    m, q = mq
    # central differences: truncation ~h²·|p|, rounding ~eps·|p|/h (lengths up to ~3000 mm)
    assert rel_err(m.jacobian(q), fd_jacobian(m, q)) < 1e-6


@settings(max_examples=8)
@given(machine_and_q(max_joints=4))
def test_numeric_equals_symbolic(mq):
    m, q = mq
    qs = joint_symbols(m.n)
    at = dict(zip(qs, q))
    for method, frame in (("vector", "base"), ("newton-euler", "end-effector")):
        J = m.symbolic_jacobian(method=method, frame=frame)
        Js = np.array(J.evalf(subs=at), dtype=float)
        assert rel_err(m.jacobian(q, method=method, frame=frame), Js) < 1e-12


@settings(max_examples=8)
@given(machine_and_q(max_joints=4))
def test_symbolic_geometry_evaluates_to_the_machine(mq):
    m, q = mq
    at = dict(zip(joint_symbols(m.n), q))
    for i, j in enumerate(m.joints, start=1):
        g = geometry_symbols(i)
        at.update({g["theta"]: j.theta_rad, g["d"]: j.d, g["a"]: j.a,
                   g["Ks"]: np.sin(j.alpha_rad), g["Kc"]: np.cos(j.alpha_rad)})
    J = m.symbolic_jacobian(method="newton-euler", frame="base", geometry="symbolic")
    names = list(at)
    f = sp.lambdify(names, J.tolist(), modules="math")
    assert rel_err(m.jacobian(q), np.array(f(*at.values()), dtype=float)) < 1e-12


def pa10_det(q):
    """DESIGN.md / issue: det J of the PA10-6C with the paper's table (mm), up to a sign
    (the sign of a determinant is a convention of the order of rows and columns)."""
    return 450 * 480 * np.sin(q[2]) * np.sin(q[4]) * (450 * np.sin(q[1])
                                                      + 480 * np.sin(q[1] + q[2]))


def assert_equal_up_to_one_sign(values, refs, rel=1e-9):
    """values = s · refs for one sign s = ±1 shared by every point (not a sign per
    point: that would be |values| = |refs|, a weaker property)."""
    values, refs = np.asarray(values, dtype=float), np.asarray(refs, dtype=float)
    assert values.size >= 2 and values.shape == refs.shape
    k = np.abs(refs).argmax()
    sign = np.sign(values[k] / refs[k])
    np.testing.assert_allclose(values, sign * refs, rtol=rel, atol=rel * np.abs(refs).max())


def test_pa10_determinant():
    m = reconkin.load("pa10-6c")
    rng = np.random.default_rng(0)
    Q = rng.uniform(-np.pi, np.pi, (8, 6))
    dets = [np.linalg.det(m.jacobian(q, method=method, frame=frame))
            for method in ("vector", "newton-euler") for frame in ("base", "end-effector")
            for q in Q]
    assert_equal_up_to_one_sign(dets, [pa10_det(q) for q in Q] * 4)


def test_cnc_determinant():
    """CNC machine of Fig. 1b (T,T,T,R,R,R): det J = ±sin q5 (DESIGN.md), one sign at
    every pose and for both methods and frames, and det J = 0 at q5 = 0."""
    m = reconkin.load("cnc-fig1b")
    rng = np.random.default_rng(0)
    Q = np.concatenate([rng.uniform(-1000, 1000, (8, 3)), rng.uniform(-np.pi, np.pi, (8, 3))],
                       axis=1)
    dets = [np.linalg.det(m.jacobian(q, method=method, frame=frame))
            for method in ("vector", "newton-euler") for frame in ("base", "end-effector")
            for q in Q]
    assert_equal_up_to_one_sign(dets, list(np.sin(Q[:, 4])) * 4)
    q = Q[0].copy()
    q[4] = 0.0
    assert abs(np.linalg.det(m.jacobian(q))) < 1e-12


def test_pa10_symbolic_determinant_at_a_point():
    m = reconkin.load("pa10-6c")
    J = m.symbolic_jacobian()
    q = np.array([0.3, -0.7, 1.1, 0.2, -0.4, 0.9])
    Jn = np.array(J.evalf(subs=dict(zip(joint_symbols(6), q))), dtype=float)
    assert np.linalg.det(Jn) == pytest.approx(np.linalg.det(m.jacobian(q)), rel=1e-12)
    assert abs(np.linalg.det(Jn)) == pytest.approx(abs(pa10_det(q)), rel=1e-9)


def test_translational_column_is_axis_and_zero():
    m = reconkin.load("cnc-fig1b")
    J = m.jacobian([10.0, -20.0, 30.0, 0.1, 0.2, 0.3])
    T = m.fkine_all([10.0, -20.0, 30.0, 0.1, 0.2, 0.3])
    for i in range(3):
        assert np.allclose(J[:3, i], T[i][:3, 2]) and np.allclose(J[3:, i], 0)


def test_fkine_all_starts_at_identity_and_ends_at_fkine():
    m = reconkin.load("pa10-6c")
    q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    T = m.fkine_all(q)
    assert T.shape == (7, 4, 4)
    assert np.array_equal(T[0], np.eye(4))
    assert np.allclose(T[-1], m.fkine(q))


def test_pa10_home_pose():
    """At q = 0 the PA10-6C of Fig. 1a points straight up: z = 317 + 450 + 480 + 70."""
    T = reconkin.load("pa10-6c").fkine(np.zeros(6))
    assert np.allclose(T[:3, 3], [0, 0, 1317])
    assert np.allclose(T[:3, :3], np.eye(3))


def test_symbolic_fkine_matches_numeric():
    m = reconkin.load("cnc-fig1b")
    q = np.array([100.0, -50.0, 25.0, 0.4, -0.3, 1.2])
    T = m.symbolic_fkine()[-1]
    Ts = np.array(T.evalf(subs=dict(zip(joint_symbols(6), q))), dtype=float)
    assert rel_err(Ts, m.fkine(q)) < 1e-12


def test_exact_angles_of_a_degree_table():
    J = reconkin.load("pa10-6c").symbolic_jacobian()
    assert not J.atoms(sp.Float), "degree tables must give exact symbolic Jacobians"
