"""A task is one object: a task defined here (the tool axis' direction alone, 2 rows)
gives Jacobian rows equal to finite differences of the forward kinematics, and the
inverse kinematics (Python and compiled) reaches its targets, checked by the forward
kinematics; an unknown task name is still one clear error."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import reconkin
from reconkin import tasks
from reconkin.errors import MachineError
from reconkin.frames import rotation_between_of
from reconkin.ik import compiled, ikine, ikine_batch
from test_ik_compiled import _placed


def _axis_error(alg, R, p, Rt, pt):
    w = rotation_between_of(alg, (R[2], R[5], R[8]), (Rt[2], Rt[5], Rt[8]))
    return (w[0] * R[1] + w[1] * R[4] + w[2] * R[7],
            -(w[0] * R[0] + w[1] * R[3] + w[2] * R[6]))


AXIS = tasks.Task(
    "axis", size=2, lengths=0,
    jacobian=lambda R, v, w: (w[0] * R[1] + w[1] * R[4] + w[2] * R[7],
                              -(w[0] * R[0] + w[1] * R[3] + w[2] * R[6])),
    tool_jacobian=lambda v, w: (w[0], w[1]), error=_axis_error,
    to_tool=lambda R, e: (-e[1], e[0]), seed_position=(),
    seed_orientation=lambda R: (R[2], R[5], R[8]), seed_weight=2.0, uses_rotation=True,
    needs=2)


@pytest.fixture
def axis(monkeypatch):
    monkeypatch.setitem(tasks.REGISTRY, AXIS.name, AXIS)
    return AXIS.name


def _q(m, rng):
    lim = m.limits
    return rng.uniform(np.maximum(lim[:, 0], -1.5), np.minimum(lim[:, 1], 1.5))


def test_the_rows_are_the_tool_axis_rate(axis):
    """Base frame: (x_t · ż_t, y_t · ż_t); tool frame: (ω_tx, ω_ty) with
    Rᵀ ż_t = (ω_ty, −ω_tx, 0); ż_t by central differences."""
    m = _placed()
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        q = _q(m, rng)
        R = m.fkine(q)[:3, :3]
        dz = np.array([(m.fkine(q + h * e)[:3, 2] - m.fkine(q - h * e)[:3, 2]) / (2 * h)
                       for e in np.eye(m.n)]).T
        J = m.jacobian(q, task=axis)
        assert J.shape == (2, m.n)
        assert np.abs(J - R[:, :2].T @ dz).max() <= 1e-6
        local = R.T @ dz
        Je = m.jacobian(q, task=axis, frame="end-effector")
        assert np.abs(Je - np.stack([-local[1], local[0]])).max() <= 1e-6
        Jb = m.jacobian_batch(q[None], task=axis, backend="reference")
        assert np.abs(Jb[0] - J).max() <= 1e-12


def test_the_error_is_the_angle_between_the_axes(axis):
    m = _placed()
    rng = np.random.default_rng(5)
    T, Tt = m.fkine(_q(m, rng)), m.fkine(_q(m, rng))
    e = tasks.task_error(T, Tt, axis)
    angle = np.arccos(np.clip(T[:3, 2] @ Tt[:3, 2], -1, 1))
    assert np.linalg.norm(e) == pytest.approx(angle, rel=1e-9)
    assert np.allclose(tasks.task_error_batch(T[None], Tt[None], axis)[0], e, atol=1e-12)
    assert np.linalg.norm(tasks.task_error(T, Tt, axis, "end-effector")) == \
        pytest.approx(angle, rel=1e-9)


BACKENDS = ["reference", "c"] if compiled.available() else ["reference"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_ikine_reaches_the_axis_of_the_targets(axis, backend):
    """The targets' tool axes are reached (forward kinematics), their positions and
    spins are free: the solutions are not the joint values the targets came from."""
    m = _placed()
    rng = np.random.default_rng(6)
    Q = np.array([_q(m, rng) for _ in range(12)])
    Ts = m.fkine_batch(Q, backend="reference")
    for T in Ts[:4]:
        sol = ikine(m, T, task=axis, backend=backend)
        assert sol.success, sol.reason
        assert np.abs(m.fkine(sol.q)[:3, 2] - T[:3, 2]).max() <= 1e-5
    b = ikine_batch(m, Ts, task=axis, backend=backend)
    assert b.success.all()
    F = m.fkine_batch(b.q, backend="reference")
    assert np.abs(F[:, :3, 2] - Ts[:, :3, 2]).max() <= 1e-5
    assert np.abs(F[:, :3, 3] - Ts[:, :3, 3]).max() > 1.0     # the position is free


def test_an_unknown_task_is_one_line(axis):
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError) as err:
        ikine(m, m.fkine([0.1] * 6), task="no-such-task")
    assert str(err.value) == ("unknown task 'no-such-task': expected one of pose, "
                              "position, tool-axis, axis")
    with pytest.raises(MachineError, match="exists already"):
        tasks.register(AXIS)


@pytest.mark.skipif(not compiled.available(), reason="no C compiler")
def test_a_task_registered_after_the_solver_was_made_is_solved_right(monkeypatch):
    """The compiled solver of a machine made before a task was registered is built
    again for it, and the task's code goes to the library that knows it (never a
    false success from another task's error)."""
    m = dataclasses.replace(_placed(), name="solver made first")
    rng = np.random.default_rng(8)
    T = m.fkine(_q(m, rng))
    assert ikine(m, T, backend="c").success                  # the solver, standard tasks
    monkeypatch.setitem(tasks.REGISTRY, AXIS.name, AXIS)
    sol = ikine(m, T, task=AXIS.name, backend="c")
    assert sol.success
    assert np.abs(m.fkine(sol.q)[:3, 2] - T[:3, 2]).max() <= 1e-5
