"""The compiled closed form (reconkin.ik.closed_compiled) against the NumPy one: the
same candidates, the same nearest solution, its residuals by its own forward
kinematics against reconkin's; without a compiler or a build, the NumPy solve."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import reconkin
from reconkin.errors import BuildError
from reconkin.ik import closed_compiled, closed_form
from reconkin.native.compiler import available

pytestmark = pytest.mark.skipif(not available(), reason="no C compiler")

CASES = [("puma560", "pose"), ("pa10-6c", "pose"), ("cnc-fig1b", "pose"),
         ("five-axis-head-head", "tool-axis"), ("five-axis-table-table", "tool-axis")]


def _targets(m, count=40, seed=0):
    rng = np.random.default_rng(seed)
    lim = np.where(np.isfinite(m.limits), m.limits, np.sign(m.limits) * np.pi)
    return m.fkine_batch(rng.uniform(lim[:, 0], lim[:, 1], (count, m.n)))


def _rows(Q, ok):
    """The valid candidates of one target as a sorted array (R joints mod 2π)."""
    X = np.round(np.remainder(Q[ok] + np.pi, 2 * np.pi), 6)
    return X[np.lexsort(X.T[::-1])]


@pytest.mark.parametrize("name, task", CASES)
def test_the_compiled_candidates_are_the_numpy_ones(name, task):
    m = reconkin.load(name)
    cf = closed_form.closed_form(m, task)
    Ts = _targets(m)
    Qc, okc, frc = closed_form.solve(m, cf, Ts, backend="c")
    Qn, okn, frn = closed_form.solve(m, cf, Ts, backend="numpy")
    np.testing.assert_array_equal(frc, frn)
    for i in range(len(Ts)):
        a, b = _rows(Qc[i], okc[i]), _rows(Qn[i], okn[i])
        assert a.shape == b.shape and np.allclose(a, b, atol=1e-6), (name, i)


@pytest.mark.parametrize("name, task", CASES)
def test_the_compiled_residuals_are_the_forward_kinematics(name, task):
    m = reconkin.load(name)
    cf = closed_form.closed_form(m, task)
    Ts = _targets(m, 10, seed=1)
    Q, ok, _, res = closed_form.verified(m, cf, Ts, 1e-6, 1e-6, backend="c")
    assert ok.any(axis=1).all()
    F = m.fkine_batch(Q[ok], backend="reference")
    T = np.repeat(Ts, ok.sum(axis=1), axis=0)
    pos = np.linalg.norm(F[:, :3, 3] - T[:, :3, 3], axis=1)
    assert np.allclose(res[ok][:, 0], pos, atol=1e-9)
    bad = np.array(Q)
    bad[..., -1] += 0.1                                      # a wrong last joint
    F = m.fkine_batch(bad[ok], backend="reference")
    assert (np.linalg.norm(F[:, :3, 3] - T[:, :3, 3], axis=1) > 1e-6).any() or \
        task == "pose"                           # the pose task sees it in the angle


@pytest.mark.parametrize("name, task", CASES)
def test_the_nearest_solution_is_the_same_either_way(name, task, monkeypatch):
    m = reconkin.load(name)
    Ts = _targets(m, 12, seed=2)
    rng = np.random.default_rng(3)
    starts = [m.ikine_all(T, task=task).q for T in Ts]
    compiled = [m.ikine(T, task=task, q0=S[rng.integers(len(S))] if len(S) else None)
                for T, S in zip(Ts, starts)]
    monkeypatch.setattr(closed_compiled, "_usable", lambda required: False)
    rng = np.random.default_rng(3)
    plain = [m.ikine(T, task=task, q0=S[rng.integers(len(S))] if len(S) else None)
             for T, S in zip(Ts, starts)]
    for a, b in zip(compiled, plain):
        assert a.success == b.success and a.reason == b.reason
        assert np.allclose(a.q, b.q, atol=1e-7)


def test_ikine_from_each_solution_returns_it():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sols = m.ikine_all(T)
    assert len(sols.q) == 8
    for q in sols.q:
        s = m.ikine(T, q0=q)
        assert s.success and s.reason == "closed form" and s.iterations == 0
        np.testing.assert_allclose(s.q, q, atol=1e-9)


def test_a_failed_build_warns_once_and_the_numpy_solve_answers(monkeypatch):
    m = reconkin.load("pa10-6c")
    cf = closed_form.closed_form(m, "pose")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])[None]

    def broken():
        raise BuildError("the compiler failed: planted")
    monkeypatch.setattr(closed_compiled, "library", broken)
    monkeypatch.setattr(closed_compiled, "_STATE", {})
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        a = closed_form.solve(m, cf, T)
        b = closed_form.solve(m, cf, T)
    assert [str(w.message) for w in seen] == [
        "reconkin: no compiled closed form (the compiler failed: planted); the NumPy "
        "solve runs instead"]
    np.testing.assert_array_equal(a[1], b[1])
    assert a[1].sum() == 8
    with pytest.raises(BuildError, match="planted"):
        closed_form.solve(m, cf, T, backend="c")


def test_eight_threads_get_the_serial_answers():
    """The compiled closed form from 8 threads at once (a fresh machine: its block and
    closed form made by whichever thread comes first): every answer the serial one."""
    import dataclasses
    import threading
    m = reconkin.load("pa10-6c")
    Ts = _targets(m, 64, seed=9)
    serial = m.ikine_all_batch(Ts)
    fresh = dataclasses.replace(m, name="threads")           # a compiled state of its own
    barrier, out = threading.Barrier(8), [None] * 8

    def work(k):
        barrier.wait()
        out[k] = [fresh.ikine_all_batch(Ts), [fresh.ikine(T) for T in Ts[k::8]]]
    threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k, (batch, singles) in enumerate(out):
        np.testing.assert_array_equal(batch.count, serial.count)
        np.testing.assert_allclose(np.nan_to_num(batch.q), np.nan_to_num(serial.q), atol=1e-12)
        for T, s in zip(Ts[k::8], singles):
            assert s.success and s.reason == "closed form"
            assert np.abs(m.fkine(s.q) - T).max() < 1e-6
