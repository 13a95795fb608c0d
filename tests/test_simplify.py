"""Exact simplification: identities, angle sums of parallel axes, and the random check."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, strategies as st

import reconkin
import reconkin.symbolic.engines
import reconkin.poses
from reconkin import gkm
from reconkin.symbolic import simplify
from reconkin.symbolic.simplify import SimplificationError, check_equal, trig_simplify
from tests.strategies import machine_and_q, right_angles

q1, q2, q3 = sp.symbols("q1:4", real=True)


def test_pythagoras_and_angle_sums():
    assert trig_simplify(sp.sin(q1) ** 2 + sp.cos(q1) ** 2, [q1]) == 1
    e = sp.cos(q2) * sp.cos(q3) - sp.sin(q2) * sp.sin(q3)
    assert trig_simplify(e, {1: q2, 2: q3}, [(1, 2, 1)]) == sp.cos(q2 + q3)
    e = sp.cos(q2) * sp.cos(q3) + sp.sin(q2) * sp.sin(q3)        # twist 180°: difference
    assert trig_simplify(e, {1: q2, 2: q3}, [(1, 2, -1)]) == sp.cos(q2 - q3)


def test_parallel_axes_found():
    assert simplify.parallel_axis_sums(reconkin.load("cnc-fig1b")) == []
    m = gkm.specialise("R90.R180.R0.R90.R90.R0", gkm.Geometry((0,) * 6, (0,) * 6, (1,) * 6))
    assert simplify.parallel_axis_sums(m) == [(1, 2, -1), (2, 3, 1)]


@given(machine_and_q(max_joints=4, twist=right_angles), st.sampled_from(
    [("vector", "base"), ("newton-euler", "end-effector")]))
def test_simplified_jacobian_matches_numeric(mq, mf):
    m, q = mq
    J = simplify.simplify_machine_jacobian(m, m.symbolic_jacobian(*mf))
    num = np.array(sp.lambdify(reconkin.transforms.joint_symbols(m.n), J)(*q),
                   dtype=float).reshape(6, m.n)
    ref = m.jacobian(q, *mf)
    np.testing.assert_allclose(num, ref, atol=1e-8 * (1 + abs(ref).max()))


def test_wrong_simplification_raises():
    sample = lambda n, rng: {q1: rng.uniform(-3, 3, n)}  # noqa: E731
    with pytest.raises(SimplificationError):
        check_equal([sp.sin(q1) ** 2], [sp.cos(q1) ** 2], sample)
    assert check_equal([sp.sin(q1) ** 2], [1 - sp.cos(q1) ** 2], sample) < 1e-12


def test_a_nan_or_an_infinity_is_a_difference():
    sample = lambda n, rng: {q1: rng.uniform(1, 3, n)}  # noqa: E731
    with pytest.raises(SimplificationError):
        check_equal([q1], [q1 + sp.nan], sample)
    with pytest.raises(SimplificationError):
        check_equal([q1], [q1 + sp.oo], sample)
    assert check_equal([sp.tan(q1)], [sp.sin(q1) / sp.cos(q1)], sample) < 1e-12


def test_check_equal_draws_from_a_given_generator():
    seen = []

    def sample(n, rng):
        seen.append(rng)
        return {q1: rng.uniform(-3, 3, n)}
    rng = np.random.default_rng(1)
    check_equal([q1], [q1], sample, rng=rng)
    assert seen == [rng]


def test_machine_points_are_the_pose_sampler_s():
    m = reconkin.load("cnc-fig1b")
    values = simplify.machine_sampler(m)(5, np.random.default_rng(3))
    Q = reconkin.poses.sample_poses(m, 5, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(np.array([values[q] for q in
                                            reconkin.transforms.joint_symbols(6)]).T, Q)


def test_a_wrong_identity_is_caught_in_the_library(monkeypatch):
    eng, S = reconkin.symbolic.engines.get_engine("sympy"), gkm.gkm_symbols()
    rules = gkm.gkm_identities(S, eng)
    rules[S.Kc[1]] = eng.number(0)              # false: Kc2 may be ±1
    raw, _ = gkm.derive("vector")
    with pytest.raises(SimplificationError):
        simplify.simplify_unified(raw, rules, eng, gkm.sampler())


@pytest.mark.parametrize("method", ["vector", "newton-euler"])
def test_pa10_simplified_size(method):
    m = reconkin.load("pa10-6c")
    raw = m.symbolic_jacobian(method, gkm.METHOD_FRAME[method])
    J = simplify.simplify_machine_jacobian(m, raw)
    ops = sum(sp.count_ops(e) for e in J)
    assert ops <= 400 < sum(sp.count_ops(e) for e in raw)
