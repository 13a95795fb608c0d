"""The compiled inverse-kinematics solver against the Python iteration and the reference
kinematics: the same steps, the same answers, no code from the machine."""

from __future__ import annotations

import dataclasses
import zlib

import numpy as np
import pytest

import reconkin
from reconkin import gkm
from reconkin.errors import MachineError
from reconkin.ik import compiled, ikine, ikine_batch, solver as S
from reconkin.tasks import task_of

pytestmark = pytest.mark.skipif(not compiled.available(), reason="no C compiler")

BUILTINS = ["pa10-6c", "cnc-fig1b", "puma560", "five-axis-head-head",
            "five-axis-table-table"]


def _placed():
    """A machine with a base, a tool, T joints and limits (all run-time inputs)."""
    m = gkm.concrete_machine("T90.R90.T0.R-90.R90.R90", "pa10-modules")
    text = reconkin.dumps(m).replace("[[joints]]", "[base]\nxyz = [10, -20, 30]\n"
                                     "rpy = [5, -10, 20]\n\n[tool]\nxyz = [3, 4, 120]\n"
                                     "rpy = [0, 30, 0]\n\n[[joints]]", 1)
    return reconkin.loads(text)


def _machines():
    return [reconkin.load(n) for n in BUILTINS] + [_placed()]


@pytest.mark.parametrize("m", _machines(), ids=BUILTINS + ["placed"])
def test_generated_kinematics_equal_the_reference(m):
    ctx = S.context(m)
    Q = np.clip(np.random.default_rng(3).uniform(-2, 2, (50, m.n)), ctx.lo, ctx.hi)
    T, J = ctx.compiled.pose_jacobian(Q)
    T_ref = m.fkine_batch(Q, backend="reference")
    J_ref = m.jacobian_batch(Q, backend="reference", task="pose")
    scale = max(1.0, float(np.abs(T_ref).max()))
    assert np.abs(T - T_ref).max() <= 1e-12 * scale
    assert np.abs(J - J_ref).max() <= 1e-12 * scale


@pytest.mark.parametrize("m", _machines(), ids=BUILTINS + ["placed"])
@pytest.mark.parametrize("task", ["pose", "position", "tool-axis"])
def test_compiled_attempts_take_the_python_steps(m, task):
    """Every attempt: the same success and iteration count as the Python iteration
    (allowing one in 60 to part at a decision within rounding), joint values equal to
    rounding where the steps were the same."""
    rng = np.random.default_rng(zlib.crc32(f"{m.name} {task}".encode()))  # every run alike
    ctx = S.context(m)
    tol = 1e-6 * ctx.L
    same = 0
    cases = 60
    for _ in range(cases):
        qt = np.clip(rng.uniform(-2, 2, m.n), ctx.lo, ctx.hi)
        T = m.fkine(qt)
        q0 = np.clip(qt + rng.normal(0, 0.7, m.n), ctx.lo, ctx.hi).tolist()
        a = S._attempt(ctx, T, q0, task_of(task), tol, 1e-6, 100)
        b = ctx.compiled.attempt(q0, T, task, tol, 1e-6, 100)
        assert b[1] == a[1] or abs(b[5] - a[5]) <= 1e-9 * max(a[5], 1e-30) + 1e-20
        if (a[1], a[2]) == (b[1], b[2]):
            same += 1
            if a[1] and task != "position":      # unique solution near the start
                # both stop once within tol of the target: the last steps may differ in
                # rounding by up to about tol over the smallest singular value
                assert np.abs((np.array(a[0]) - b[0]) / ctx.col_scale).max() <= 1e-6
            assert abs(a[3] - b[3]) <= 10 * tol
    assert same >= cases - 1


def test_half_turn_and_antiparallel_branches():
    """The error rows' special branches (a half turn for the pose, opposite tool axes)
    give the Python iteration's first step."""
    m = reconkin.load("pa10-6c")
    ctx = S.context(m)
    q0 = [0.3, 0.5, 1.0, 0.2, 0.7, 0.1]
    T0 = m.fkine(q0)
    flip = np.diag([-1.0, 1.0, -1.0, 1.0])                  # a half turn about y
    for task, T in (("pose", T0 @ flip), ("tool-axis", T0 @ flip)):
        a = S._attempt(ctx, T, list(q0), task_of(task), 1e-6 * ctx.L, 1e-6, 1)
        b = ctx.compiled.attempt(list(q0), T, task, 1e-6 * ctx.L, 1e-6, 1)
        assert a[2] == b[2] == 1
        assert np.abs(np.array(a[0]) - b[0]).max() <= 1e-9
        assert b[4] == pytest.approx(a[4], abs=1e-9)        # the π-angle residual


@pytest.mark.parametrize("task", ["pose", "tool-axis"])
def test_ikine_backends_agree_and_verify(task):
    m = reconkin.load("five-axis-head-head")
    rng = np.random.default_rng(7)
    lim = m.limits
    L = S.context(m).L
    for _ in range(20):
        q = rng.uniform(np.maximum(lim[:, 0], -2), np.minimum(lim[:, 1], 2))
        T = m.fkine(q)
        a, b = ikine(m, T, task=task, backend="reference"), ikine(m, T, task=task,
                                                                  backend="c")
        assert a.success == b.success
        if b.success:
            F = m.fkine(b.q)
            assert np.abs(F[:3, 3] - T[:3, 3]).max() <= 2e-6 * L
            assert np.abs(F[:3, 2] - T[:3, 2]).max() <= 1e-5


def test_batch_backends_agree():
    m = reconkin.load("pa10-6c")
    Q = np.random.default_rng(5).uniform(-1.5, 1.5, (300, 6))
    Ts = m.fkine_batch(Q, backend="reference")
    c = ikine_batch(m, Ts, backend="c")
    r = ikine_batch(m, Ts, backend="numpy")
    assert c.success.mean() >= 0.99 and r.success.mean() >= 0.99
    F = m.fkine_batch(c.q[c.success], backend="reference")
    assert np.abs(F - Ts[c.success]).max() <= 1e-5 * 1000


def test_source_depends_on_the_number_of_joints_only():
    """Machine text never reaches the C: two machines with 6 joints share one source,
    and a hostile name changes nothing."""
    m = reconkin.load("pa10-6c")
    evil = dataclasses.replace(m, name='x"; system("touch /tmp/pwned"); /*')
    assert S.context(evil).compiled.lib is S.context(m).compiled.lib
    src = compiled.source(6)
    assert src == compiled.source(6) and src != compiled.source(5)
    assert "pwned" not in src and src.isascii()


def test_backend_c_without_compiler_is_refused(monkeypatch):
    m = reconkin.load("cnc-fig1b")
    monkeypatch.setattr(compiled, "available", lambda: False)
    T = m.fkine([100.0, 200.0, 300.0, 0.1, 0.2, 0.3])
    assert ikine(m, T, method="numeric").success      # auto: the Python iteration
    monkeypatch.setattr(compiled, "library", _no_library)
    fresh = dataclasses.replace(m, name="not solved before")   # a state of its own
    with pytest.raises(MachineError, match="compiler"):
        ikine(fresh, T, backend="c", method="numeric")


def _no_library(n):
    raise MachineError("backend 'c' needs a C compiler: gcc (or cc) is not found")


def test_unknown_backend_is_refused():
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match="backend"):
        ikine(m, m.fkine([0.0] * 6), backend="fortran")
