"""The Jacobian in an intermediate DH frame k (Khalil and Renaud), computed in frame k
directly: the base-frame Jacobian rotated by ^0R_k, the same determinant, both methods,
numeric and symbolic, fewer operations in the middle of the chain."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings

import reconkin
from reconkin.errors import MachineError
from reconkin.transforms import fkine_all
from strategies import machine_and_q


@settings(max_examples=40, deadline=None)
@given(machine_and_q())
def test_frame_k_is_the_base_jacobian_seen_from_frame_k(mq):
    m, q = mq
    J0 = m.jacobian(q, backend="reference")
    T = fkine_all(m, q)
    scale = 1.0 + np.abs(J0).max()
    for k in range(m.n + 1):
        Jk = m.jacobian(q, frame=k)
        R = T[k][:3, :3]
        expected = np.vstack([R.T @ J0[:3], R.T @ J0[3:]])
        assert np.abs(Jk - expected).max() <= 1e-9 * scale
        Jne = m.jacobian(q, frame=k, method="newton-euler")
        assert np.abs(Jne - Jk).max() <= 1e-9 * scale
        if m.n == 6:
            d0, dk = np.linalg.det(J0), np.linalg.det(Jk)
            assert abs(dk - d0) <= 1e-9 * max(1.0, abs(d0), scale ** 6)


def test_ends_and_batches():
    m = reconkin.load("pa10-6c")
    q = np.array([0.3, -0.4, 1.1, 0.2, 0.9, -0.5])
    assert np.array_equal(m.jacobian(q, frame=0), m.jacobian(q, backend="reference"))
    assert np.allclose(m.jacobian(q, frame=6), m.jacobian(q, frame="end-effector"),
                       rtol=0, atol=1e-9)
    Q = np.random.default_rng(3).uniform(-2, 2, (7, 6))
    Jb = m.jacobian_batch(Q, frame=3)
    assert np.abs(Jb - np.array([m.jacobian(x, frame=3) for x in Q])).max() <= 1e-9


def test_symbolic_frame_k_is_smaller_in_the_middle_and_equal_at_points():
    m = reconkin.load("pa10-6c")
    ops = [sp.count_ops(m.symbolic_jacobian(frame=k)) for k in range(m.n + 1)]
    assert min(ops[1:-1]) < ops[0] and min(ops[1:-1]) < ops[-1]
    qs = sp.symbols("q1:7", real=True)
    J3 = m.symbolic_jacobian(frame=3)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.uniform(-2, 2, 6)
        by_name = {str(s): s for s in J3.free_symbols}
        values = {by_name[str(s)]: float(x) for s, x in zip(qs, q) if str(s) in by_name}
        got = np.array(J3.subs(values).evalf(), dtype=float)
        assert np.abs(got - m.jacobian(q, frame=3)).max() <= 1e-9 * 1000


@pytest.mark.parametrize("frame", [7, -1, True, 2.5, "frame-3", None])
def test_bad_frames(frame):
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match="frame"):
        m.jacobian(np.zeros(6), frame=frame)


def test_frame_k_with_a_tool_is_refused():
    m = reconkin.load("five-axis-head-head")
    with pytest.raises(MachineError, match="DH frame k"):
        m.jacobian(np.zeros(m.n), frame=2)
