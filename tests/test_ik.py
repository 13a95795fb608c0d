"""Inverse kinematics (reconkin.ik): solutions checked with fkine, independently of the
solver; reachable targets found, unreachable ones never a success; bad inputs refused."""

from __future__ import annotations

import numpy as np
import pytest

import reconkin
from reconkin.errors import MachineError
from reconkin.frames import pose_from_xyzrpy
from reconkin.ik import DEFAULT_SEEDS, ORTHONORMAL_TOL, ikine, ikine_batch
from reconkin.ik.seeds import TABLE_SEED
from reconkin.poses import sample_poses
from reconkin.singularity.measures import characteristic_length


def _random_q(m, count, seed):
    """q uniform within the limits, R joints without limits in ±π, T joints in ±L."""
    Q = sample_poses(m, count, seed=seed)
    lim = m.limits
    rng = np.random.default_rng(seed + 100)
    finite = np.isfinite(lim).all(axis=1)
    Q[:, finite] = rng.uniform(lim[finite, 0], lim[finite, 1], (count, int(finite.sum())))
    return Q


def _angle(Ra, Rb):
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return float(np.arccos(np.clip(c, -1, 1)))


def _check(m, sol_q, T, task, L):
    """fkine(q) against T, recomputed here (not the solver's residual)."""
    F = m.fkine(sol_q)
    assert np.linalg.norm(F[:3, 3] - T[:3, 3]) <= 1e-6 * L * 1.0001
    if task == "pose":
        assert _angle(F[:3, :3], T[:3, :3]) <= 2e-6
    elif task == "tool-axis":
        assert np.arccos(np.clip(F[:3, 2] @ T[:3, 2], -1, 1)) <= 2e-6
    lim = m.limits
    assert np.all(sol_q >= lim[:, 0]) and np.all(sol_q <= lim[:, 1])


@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b", "five-axis-head-head"])
@pytest.mark.parametrize("task", ["pose", "position", "tool-axis"])
def test_random_reachable_targets(name, task):
    m = reconkin.load(name)
    if m.n < 6 and task == "pose":
        pytest.skip("a 5-axis machine cannot reach every pose")
    L = characteristic_length(m)
    Q = _random_q(m, 30, seed=3)
    Ts = m.fkine_batch(Q)
    found = 0
    for T in Ts:
        sol = ikine(m, T, task=task)
        if sol.success:
            found += 1
            _check(m, sol.q, T, task, L)
            assert sol.reason in ("converged", "closed form")
    assert found == len(Ts)
    batch = ikine_batch(m, Ts, task=task)
    assert batch.success.all()
    for q, T in zip(batch.q, Ts):
        _check(m, q, T, task, L)


@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b"])
def test_unreachable_is_never_success(name):
    m = reconkin.load(name)
    L = characteristic_length(m)
    rng = np.random.default_rng(5)
    d = rng.normal(size=(10, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    # beyond any point of the arm: farther than the sum of all lengths, T strokes included
    far = 3 * (L + sum(abs(j.d) for j in m.joints) + 5 * L)
    Ts = np.array([pose_from_xyzrpy(*(far * v)) for v in d])
    if m.types.startswith("TTT"):      # slides without limits reach any position:
        m = _with_limits(m)           # give them strokes of ± L
    for task in ("pose", "position"):
        batch = ikine_batch(m, Ts, task=task, restarts=2)
        assert not batch.success.any()
        assert (batch.residual_position > 1e-6 * L).all()
        sol = ikine(m, Ts[0], task=task, restarts=2)
        assert not sol.success and sol.residual.position > 0 and "not reached" in sol.reason


def _with_limits(m):
    import dataclasses
    L = characteristic_length(m)
    joints = tuple(dataclasses.replace(j, qlim=(-L, L)) if not j.is_rotational else j
                   for j in m.joints)
    return dataclasses.replace(m, joints=joints)


def test_limits_respected_and_singular_start():
    m = reconkin.load("five-axis-head-head")
    lim = m.limits
    Q = _random_q(m, 10, seed=9)
    for q, T in zip(Q, m.fkine_batch(Q)):
        sol = ikine(m, T, q0=lim[:, 1] + 1.0, task="tool-axis")   # q0 clipped into limits
        assert sol.success
        assert np.all(sol.q >= lim[:, 0]) and np.all(sol.q <= lim[:, 1])
    pa = reconkin.load("pa10-6c")                  # q = 0 is singular (elbow, wrist)
    T = pa.fkine([0.2, 0.3, 0.9, 0.1, 0.4, 0.2])
    sol = ikine(pa, T, q0=np.zeros(6))
    assert sol.success


def test_singular_target_stable():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.2, 0.0, 0.1, 0.0, 0.2])        # elbow and wrist singular
    sol = ikine(m, T)
    assert np.isfinite(sol.q).all()
    assert sol.residual.position < 1e-3 * characteristic_length(m)


def test_seed_of_the_random_restarts():
    """``seed`` draws the random restarts: the same seed, the same result; another
    seed, other restarts (here a far target, the best of four attempts, is another
    pose of least error); no effect without random restarts (none, or restarts
    taken from the seed table)."""
    m = reconkin.load("pa10-6c")
    T = pose_from_xyzrpy(5000.0, 0, 0)
    a, b = ikine(m, T, restarts=3, seeds=0, seed=7), ikine(m, T, restarts=3, seeds=0, seed=7)
    assert np.array_equal(a.q, b.q) and a.iterations == b.iterations
    other = ikine(m, T, restarts=3, seeds=0, seed=8)
    assert np.abs(other.q - a.q).max() > 0.1
    for options in (dict(restarts=0, seeds=0), dict(restarts=3)):
        x, y = ikine(m, T, seed=7, **options), ikine(m, T, seed=8, **options)
        assert np.array_equal(x.q, y.q) and x.iterations == y.iterations, options


def _one_line(exc):
    return "\n" not in str(exc.value)


@pytest.mark.parametrize("T, message", [
    (np.eye(3), "shape"),
    ([[1, 2], [3, 4]], "shape"),
    (np.full((4, 4), np.nan), "finite"),
    (np.diag([1.0, 1.0, 1.0, 2.0]), "last row"),
    (np.diag([1.0, 1.0, 1.0 + 10 * ORTHONORMAL_TOL, 1.0]), "orthonormal"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "orthonormal"),
    ("pose", "pose entries must be real numbers"),
])
def test_bad_targets(T, message):
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match=message) as exc:
        ikine(m, T)
    assert _one_line(exc)


def test_bad_options():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.1] * 6)
    for kwargs, message in [({"q0": [0.0] * 5}, "joint values"), ({"q0": [np.inf] * 6}, "finite"),
                            ({"task": "orient"}, "task"), ({"tol_angle": 0}, "tol_angle"),
                            ({"max_iterations": 0}, "max_iterations"),
                            ({"restarts": -1}, "restarts")]:
        with pytest.raises(MachineError, match=message) as exc:
            ikine(m, T, **kwargs)
        assert _one_line(exc)
    with pytest.raises(MachineError, match="shape"):
        ikine_batch(m, T)
    with pytest.raises(MachineError, match=r"Ts\[1\]"):
        ikine_batch(m, np.stack([T, np.zeros((4, 4))]))
    # a rotation within the stated tolerance is accepted
    R = T.copy()
    R[:3, :3] *= 1 + ORTHONORMAL_TOL / 10
    assert ikine(m, R).residual.position < 1e-3


def test_cli_exit_statuses(capsys):
    import json
    from reconkin.cli import main
    assert main(["ik", "pa10-6c", "--pose", "300,200,900,0.1,0.2,0.3", "--task", "position",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"machine", "task", "q", "success", "residual", "iterations"} <= set(out)
    assert out["success"] is True
    assert main(["ik", "pa10-6c", "--pose", "9000,0,0,0,0,0", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["success"] is False
    assert main(["ik", "pa10-6c", "--pose", "1,2,3"]) == 2
    assert main(["ik", "pa10-6c", "--pose", "300,200,900,0,0,0", "--task", "bogus"]) == 2
    assert main(["ik", "pa10-6c", "--pose", "300,200,900,0,0,0", "--q0", "0,0"]) == 2
    err = capsys.readouterr().err
    assert all(line.startswith("reconkin") for line in err.strip().splitlines())
    assert main(["ik", "cnc-fig1b", "--pose", "100,200,-300,10,20,30", "--degrees"]) == 0


def test_rtb_ik_lm_agrees():
    rtb = pytest.importorskip("roboticstoolbox")
    m = reconkin.load("pa10-6c")
    robot = rtb.DHRobot([rtb.RevoluteDH(d=j.d / 1000, a=j.a / 1000, alpha=j.alpha_rad,
                                        offset=j.theta_rad) for j in m.joints])
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    T = m.fkine(q)
    Tm = T.copy()
    Tm[:3, 3] /= 1000
    sol = robot.ik_LM(Tm)
    ours = ikine(m, T)
    assert ours.success
    assert np.allclose(m.fkine(ours.q), T, rtol=0, atol=1e-6 * 1000)    # ours: tight
    if sol.success:      # the toolbox's own tolerance is looser (about 1e-4 here)
        F = robot.fkine(sol.q).A
        assert np.allclose(F, Tm, rtol=0, atol=1e-3)


def test_machine_methods():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sol = m.ikine(T)
    assert sol.success
    _check(m, sol.q, T, "pose", characteristic_length(m))
    Q = _random_q(m, 5, seed=21)
    r = m.ikine_batch(m.fkine_batch(Q), task="position", backend="numpy")
    assert r.success.all() and r.q.shape == (5, 6)


@pytest.mark.parametrize("name", ["five-axis-head-head", "five-axis-table-table"])
def test_five_axis_tool_axis(name):
    """Random reachable targets: the tool point and the tool axis reached (recomputed
    here with fkine), q within the limits, single and batch."""
    m = reconkin.load(name)
    L = characteristic_length(m)
    Q = _random_q(m, 40, seed=11)
    Ts = m.fkine_batch(Q)
    lim = m.limits
    for T in Ts:
        sol = m.ikine(T, task="tool-axis")
        assert sol.success
        F = m.fkine(sol.q)
        assert np.linalg.norm(F[:3, 3] - T[:3, 3]) <= 1e-6 * L * 1.0001
        assert np.arccos(np.clip(F[:3, 2] @ T[:3, 2], -1, 1)) <= 2e-6
        assert np.all(sol.q >= lim[:, 0]) and np.all(sol.q <= lim[:, 1])
    for backend in ("numpy", "auto"):
        batch = m.ikine_batch(Ts, task="tool-axis", backend=backend)
        assert batch.success.all()
        F = m.fkine_batch(batch.q)
        assert (np.linalg.norm(F[:, :3, 3] - Ts[:, :3, 3], axis=1) <= 1e-6 * L * 1.0001).all()
        assert (np.einsum("ni,ni->n", F[:, :3, 2], Ts[:, :3, 2]) >= np.cos(2e-6)).all()


def test_task_error_batch_matches_single():
    from reconkin.tasks import task_error, task_error_batch
    m = reconkin.load("puma560")
    Q = _random_q(m, 6, seed=2)
    T, Tt = m.fkine_batch(Q), m.fkine_batch(Q[::-1])
    Tt[0] = T[0]                                   # zero error
    Tt[1, :3, :3] = T[1, :3, :3] @ np.diag([1.0, -1.0, -1.0])   # a half turn
    for task in ("pose", "position", "tool-axis"):
        E = task_error_batch(T, Tt, task)
        for k in range(len(T)):
            assert np.allclose(E[k], task_error(T[k], Tt[k], task), atol=1e-12)


def _seed_table(m, K):
    """The documented seed table, drawn here: K joint vectors uniform within the limits
    (every joint of the PUMA 560 has limits) from ``default_rng(TABLE_SEED)``."""
    lim = m.limits
    assert np.isfinite(lim).all()
    return np.random.default_rng(TABLE_SEED).uniform(lim[:, 0], lim[:, 1], (K, m.n))


def _nearest(F, T, L):
    """The index of the seed (tool poses F) nearest to T by the documented distance of
    ``"pose"``, ``|p − p*|²/L² + 3 − tr(R*ᵀR)``, and its gap to the next nearest."""
    d2 = (np.linalg.norm(F[:, :3, 3] - T[:3, 3], axis=1) / L) ** 2 \
        + 3 - np.einsum("kij,ij->k", F[:, :3, :3], T[:3, :3])
    first, second = np.argsort(d2)[:2]
    return int(first), d2[second] - d2[first]


def test_seed_table_default_start():
    """Without q0 the first attempt starts from a seed of a fixed table: reproducible,
    also for a fresh machine object; seeds=0 the zero start; every success checked
    here with fkine (puma560: joint limits, many targets whose one feasible
    configuration the solver must find)."""
    m = reconkin.load("puma560")
    L = characteristic_length(m)
    Q = _random_q(m, 60, seed=31)
    Ts = m.fkine_batch(Q)
    a = [ikine(m, T) for T in Ts]
    b = [ikine(m, T) for T in Ts]
    assert all(np.array_equal(x.q, y.q) and x.iterations == y.iterations for x, y in zip(a, b))
    assert sum(s.success for s in a) >= 59
    for s, T in zip(a, Ts):
        if s.success:
            _check(m, s.q, T, "pose", L)
    fresh = reconkin.load("puma560")                 # the same table: a fixed seed
    for k in range(5):
        c = ikine(fresh, Ts[k])
        assert np.array_equal(c.q, a[k].q) and c.iterations == a[k].iterations
    # seeds=0: the zero start (clipped) of before
    lim = m.limits
    z = ikine(m, Ts[0], seeds=0, restarts=0)
    ref = ikine(m, Ts[0], q0=np.clip(np.zeros(6), lim[:, 0], lim[:, 1]), seeds=0, restarts=0)
    assert np.array_equal(z.q, ref.q)
    batch = ikine_batch(m, Ts)
    assert batch.success.sum() >= 59
    for q, ok, T in zip(batch.q, batch.success, Ts):
        if ok:
            _check(m, q, T, "pose", L)
    small = ikine_batch(m, Ts[:10], seeds=256, task="position")
    assert small.success.all()
    for q, T in zip(small.q, Ts[:10]):
        _check(m, q, T, "position", L)
    with pytest.raises(MachineError, match="seeds"):
        ikine(m, Ts[0], seeds=-1)
    with pytest.raises(MachineError, match="seeds"):
        ikine_batch(m, Ts, seeds=1.5)


def test_the_first_attempt_starts_at_the_nearest_seed():
    """Against the documented table drawn here: a target at a seed's pose is reached
    in 0 iterations, at its joint values; any target gives the result of starting
    at the nearest seed by the documented distance; ``seeds=K`` is the table of the
    first K seeds; a batch looks among the first 1024."""
    m = reconkin.load("puma560")
    L = characteristic_length(m)
    Ts = m.fkine_batch(_random_q(m, 20, seed=31))
    table = _seed_table(m, DEFAULT_SEEDS)
    for k, sizes in ((5, (DEFAULT_SEEDS, 256)), (3000, (DEFAULT_SEEDS,))):
        for K in sizes:                             # seed k is in the table of K seeds
            s = ikine(m, m.fkine(table[k]), restarts=0, seeds=K, wrap=False,
                      method="numeric")
            assert s.success and s.iterations == 0 and np.array_equal(s.q, table[k]), K
    s = ikine(m, m.fkine(table[3000]), restarts=0, seeds=256,   # not among the first 256
              method="numeric")
    assert s.iterations > 0
    batch = ikine_batch(m, np.array([m.fkine(table[5]), m.fkine(table[3000])]), restarts=0)
    assert list(batch.iterations > 0) == [False, True]   # the first 1024 seeds in a batch
    checked = 0
    F = np.array([m.fkine(q) for q in table])
    for T in Ts:
        k, gap = _nearest(F, T, L)
        if gap < 1e-4:                              # a near tie: float32 ranking may differ
            continue
        start = ikine(m, T, restarts=0, method="numeric")
        ref = ikine(m, T, q0=table[k], restarts=0, method="numeric")
        assert np.allclose(start.q, ref.q, rtol=0, atol=1e-9)
        assert start.iterations == ref.iterations
        checked += 1
    assert checked >= 15
