"""The closed-form inverse kinematics (reconkin.ik.closed_form, reconkin.ik.subproblems)
against references computed here: the subproblems against equations built in the
test, every full-rank structure of a sample of the CNC-R GKM (rank decided here from
the Jacobian), the Robotics Toolbox's forward kinematics and its analytic PUMA 560
solver, independent plain-rotation models of the two five-axis machines, machines of
three joints built here, and base and tool placements."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import reconkin
from five_axis_models import head_head, table_table
from reconkin.errors import MachineError
from reconkin.gkm import concrete_machine, configurations
from reconkin.ik.closed_form import closed_form, why_not
from reconkin.ik.subproblems import cos_sin, poly_roots, trig_roots, two_rotations
from reconkin.model import Joint, Placement
from reconkin.singularity.measures import characteristic_length

TWO_PI = 2 * np.pi


# --- helpers (written for these tests) -------------------------------------------

def _rot(m) -> np.ndarray:
    return np.array([j.is_rotational for j in m.joints])


def _sample(m, count, rng) -> np.ndarray:
    """Configurations uniform within the limits (R joints without limits in ±π)."""
    lim = np.where(np.isfinite(m.limits), m.limits, np.sign(m.limits) * np.pi)
    return rng.uniform(lim[:, 0], lim[:, 1], (count, m.n))


def _away(m, task, count, rng, least=0.05) -> np.ndarray:
    """``count`` configurations within the limits whose σ_min of the scaled task
    Jacobian is above ``least``."""
    Q = _sample(m, 10 * count, rng)
    Q = Q[m.singular_values(Q, task=task)[:, -1] > least][:count]
    assert len(Q) == count, f"{m.name}: too few configurations away from singularities"
    return Q


def _angle(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The angle between rotations (…, 3, 3), robust near 0: ‖A − B‖_F = 2√2 sin(θ/2)."""
    d = np.linalg.norm(A - B, axis=(-2, -1)) / (2 * math.sqrt(2))
    return 2 * np.arcsin(np.clip(d, 0.0, 1.0))


def _reaches(F, T, task, L, tol_angle=1e-6) -> np.ndarray:
    """Poses F (…, 4, 4) reproduce the target T: position within 1e-6 L, and the
    rotation (pose) or the tool axis (tool-axis) within ``tol_angle``."""
    ok = np.linalg.norm(F[..., :3, 3] - T[..., :3, 3], axis=-1) <= 1e-6 * L
    if task == "pose":
        return ok & (_angle(F[..., :3, :3], T[..., :3, :3]) <= tol_angle)
    if task == "tool-axis":
        return ok & (np.linalg.norm(F[..., :3, 2] - T[..., :3, 2], axis=-1) <= tol_angle)
    return ok


def _distance(m, A, B, wraps=True) -> np.ndarray:
    """Largest joint difference (A rows × B rows): R joints modulo 2π (with
    ``wraps``, not those whose range spans more than a turn: each turn is a
    solution), T joints in units of L."""
    d = np.abs(A[:, None] - B[None])
    rot = _rot(m)
    if wraps:
        span = m.limits[:, 1] - m.limits[:, 0]
        rot = rot & ~(np.isfinite(span) & (span > TWO_PI + 1e-9))
    d[..., rot] = np.abs(np.remainder(d[..., rot] + np.pi, TWO_PI) - np.pi)
    d[..., ~rot] /= characteristic_length(m)
    return d.max(axis=-1, initial=0.0)


def _within_limits(m, S) -> bool:
    lim = m.limits
    return bool(((S >= lim[:, 0] - 1e-12) & (S <= lim[:, 1] + 1e-12)).all())


def _no_duplicates(m, S) -> bool:
    d = _distance(m, S, S)
    np.fill_diagonal(d, np.inf)
    return bool(d.min(initial=np.inf) > 1e-3)


def _check_solutions(m, task, Q, Ts, r) -> list:
    """What is wrong with the batch result ``r`` for targets ``Ts`` made from ``Q``."""
    L = characteristic_length(m)
    wrong = []
    for i in range(len(Q)):
        S = r.q[i, :r.count[i]]
        if not _reaches(m.fkine_batch(S, backend="reference"), Ts[i], task, L).all():
            wrong.append(f"target {i}: a solution does not reach it")
        if not _within_limits(m, S):
            wrong.append(f"target {i}: a solution outside the limits")
        if not _no_duplicates(m, S):
            wrong.append(f"target {i}: duplicate solutions")
        if not (_distance(m, S, Q[i:i + 1]).min(initial=np.inf) < 1e-6):
            wrong.append(f"target {i}: generating configuration {Q[i].tolist()} missing")
    return wrong


# --- 1. subproblems ----------------------------------------------------------------

def test_cos_sin_two_solutions():
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(2, 50))
    C = np.hypot(A, B) * rng.uniform(-0.99, 0.99, 50)
    th, ok, free = cos_sin(A, B, C)
    assert th.shape == (50, 2) and ok.all() and not free.any()
    assert np.abs(A[:, None] * np.cos(th) + B[:, None] * np.sin(th) - C[:, None]).max() < 1e-12
    gap = np.abs(np.remainder(th[:, 0] - th[:, 1] + np.pi, TWO_PI) - np.pi)
    assert gap.min() > 1e-3                                # two distinct solutions


def test_cos_sin_tangent_none_and_degenerate():
    # tangent: C = r, one solution (twice), at atan2(B, A); also a rounding above r
    th, ok, free = cos_sin(np.array([3.0, 3.0]), np.array([4.0, 4.0]),
                           np.array([5.0, 5.0 * (1 + 1e-12)]))
    assert ok.all() and not free.any()
    np.testing.assert_allclose(th, math.atan2(4, 3), atol=1e-5)
    # none: |C| > r
    th, ok, free = cos_sin(np.array([1.0, 0.3]), np.array([0.0, -0.4]), np.array([1.01, -0.6]))
    assert not ok.any() and not free.any()
    # degenerate A = B = 0: free when C = 0 (first slot only, θ = 0), else none
    th, ok, free = cos_sin(np.zeros(2), np.zeros(2), np.array([0.0, 0.5]))
    assert free.tolist() == [True, False]
    assert ok.tolist() == [[True, False], [False, False]] and th[0, 0] == 0.0
    # the scale of the terms sets what degenerate means
    th, ok, free = cos_sin(np.array([1e-7]), np.array([1e-7]), np.array([1e-7]), scale=1e3)
    assert free.tolist() == [True] and ok[0].tolist() == [True, False]
    th, ok, free = cos_sin(np.array([1e-7]), np.array([1e-7]), np.array([1e-7]))
    assert not free[0] and ok[0].all()                     # scale 1: a real circle


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_two_rotations_against_built_rotations():
    rng = np.random.default_rng(2)
    for _ in range(40):
        P1 = _random_rotation(rng)
        ta, tb = rng.uniform(-np.pi, np.pi, 2)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        v = _rz(ta) @ P1 @ _rz(tb) @ u                 # P1ᵀ Rz(−θa) v = Rz(θb) u
        A, B, ok, free = two_rotations(P1, v[None], u)
        assert ok[0].all() and not free[0]
        for a, b in zip(A[0], B[0]):
            np.testing.assert_allclose(P1.T @ _rz(-a) @ v, _rz(b) @ u, atol=1e-9)
        d = np.abs(np.remainder(np.stack([A[0] - ta, B[0] - tb]) + np.pi, TWO_PI) - np.pi)
        assert d.max(axis=0).min() < 1e-9               # the built pair is one of the two


def test_two_rotations_pole_and_none():
    rng = np.random.default_rng(3)
    P1 = _random_rotation(rng)
    tb = 0.7
    u = _rz(-tb) @ P1.T @ np.array([0.0, 0.0, 1.0])   # v = z on the first axis: pole
    A, B, ok, free = two_rotations(P1, np.array([[0.0, 0.0, 1.0]]), u, sample=np.array([0.4]))
    assert free[0] and ok[0, 0] and A[0, 0] == 0.4
    np.testing.assert_allclose(P1.T @ _rz(-0.4) @ [0, 0, 1.0], _rz(B[0, 0]) @ u, atol=1e-12)
    # no solution: the z row asks for more than the circle gives
    P1 = np.eye(3)
    A, B, ok, free = two_rotations(P1, np.array([[1.0, 0.0, 0.0]]), np.array([0.0, 0.0, 1.0]))
    assert not ok.any() and not free.any()


def _trig(coef):
    """f(θ) = a0 + a1 cos θ + b1 sin θ + a2 cos 2θ + b2 sin 2θ for rows of ``coef``."""
    c = [coef[:, k:k + 1] for k in range(5)]
    return lambda t: (c[0] + c[1] * np.cos(t) + c[2] * np.sin(t) + c[3] * np.cos(2 * t)
                      + c[4] * np.sin(2 * t))


def _grid_roots(f, lo, hi, count=20000):
    """Roots of one function by sign changes on a fine grid and bisection."""
    x = np.linspace(lo, hi, count)
    y = f(x)
    roots = []
    for k in np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0):
        a, b = x[k], x[k + 1]
        for _ in range(60):
            c = (a + b) / 2
            same = np.sign(f(np.array([c]))[0]) == np.sign(f(np.array([a]))[0])
            a, b = (c, b) if same else (a, c)
        roots.append((a + b) / 2)
    return np.array(roots)


@pytest.mark.parametrize("degree", [2, 1])
def test_trig_roots_of_random_polynomials(degree):
    """Random coefficients (degree 1: a batch of degree-1 polynomials solved as of
    degree ≤ 2), against a fine grid's sign changes."""
    rng = np.random.default_rng(4)
    coef = rng.normal(size=(40, 5))
    coef[:, 1 + 2 * degree:] = 0.0
    f = _trig(coef)
    theta, ok, constant = trig_roots(f, len(coef), degree=2)
    assert not constant and theta.shape == (40, 4)
    assert np.abs(f(theta)[ok]).max() < 1e-10              # each verifies
    for i in range(len(coef)):
        g = _trig(coef[i:i + 1])
        ref = _grid_roots(lambda t, g=g: g(t[None])[0], -np.pi, np.pi)
        mine = theta[i][ok[i]]
        assert len(mine) == len(ref), i                    # random: no tangent roots
        d = np.abs(np.remainder(mine[:, None] - ref[None] + np.pi, TWO_PI) - np.pi)
        assert not len(ref) or d.min(axis=0).max() < 1e-9, i   # every root found


def test_trig_roots_with_known_roots():
    """(cos(θ − r1) − cos h1)(cos(θ − r2) − cos h2): the roots r1 ± h1, r2 ± h2."""
    rng = np.random.default_rng(5)
    r = rng.uniform(-np.pi, np.pi, (30, 2))
    h = rng.uniform(0.2, 1.3, (30, 2))

    def f(t):
        return ((np.cos(t - r[:, :1]) - np.cos(h[:, :1]))
                * (np.cos(t - r[:, 1:]) - np.cos(h[:, 1:])))
    theta, ok, constant = trig_roots(f, 30, degree=2)
    assert not constant
    known = np.concatenate([r - h, r + h], axis=1)
    for i in range(30):
        # distinct known roots (more than 1e-3 apart) are each found once
        sep = np.abs(np.remainder(known[i][:, None] - known[i][None] + np.pi, TWO_PI) - np.pi)
        if np.sort(sep, axis=None)[4] < 1e-3:
            continue
        d = np.abs(np.remainder(theta[i][ok[i]][:, None] - known[i][None] + np.pi, TWO_PI)
                   - np.pi)
        assert ok[i].sum() == 4 and d.min(axis=0).max() < 1e-9, i


def test_trig_roots_tangent():
    """(cos θ − 1)(cos(θ − 1) − 0.3): a double (tangent) root at 0 is found, with the
    simple ones 1 ± acos 0.3."""
    def f(t):
        return (np.cos(t) - 1) * (np.cos(t - 1) - 0.3)
    theta, ok, constant = trig_roots(f, 1, degree=2)
    assert not constant
    found = theta[0][ok[0]]
    assert np.abs(found).min() < 1e-6
    for r in (1 + math.acos(0.3), 1 - math.acos(0.3)):
        assert np.abs(np.remainder(found - r + np.pi, TWO_PI) - np.pi).min() < 1e-9


def test_trig_roots_of_a_constant():
    """A polynomial that does not depend on θ: ``constant``, the sample first and
    the others spread a quarter turn apart (degree 2: 4 slots), all to be verified."""
    f = lambda t: 0 * t + np.array([[0.0], [2.0]])
    theta, ok, constant = trig_roots(f, 2, degree=2, sample=np.array([0.3, -1.0]))
    assert constant and ok.all() and theta[:, 0].tolist() == [0.3, -1.0]
    steps = np.remainder(theta - theta[:, :1], TWO_PI) / (np.pi / 2)
    assert sorted(np.round(steps[0]).tolist()) == [0, 1, 2, 3]
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-12)
    theta, ok, constant = trig_roots(f, 2, degree=1)
    assert constant and theta[:, 0].tolist() == [0.0, 0.0]   # sample default 0


def test_poly_roots_of_quartics_with_known_roots():
    rng = np.random.default_rng(6)
    L = 800.0
    for real in (4, 2, 0):
        R = np.sort(rng.uniform(-1, 1, (40, 4)), axis=1) * L
        good = np.diff(R, axis=1).min(axis=1) > 0.05 * L     # separated roots
        R = R[good]
        a, b = R[:, 2:3], rng.uniform(0.1, 1.0, (len(R), 1)) * L

        def f(x, R=R, a=a, b=b, real=real):
            p = np.ones_like(x)
            for k in range(real):
                p = p * (x - R[:, k:k + 1])
            for _ in range((4 - real) // 2):
                p = p * ((x - a) ** 2 + b ** 2)
            return p
        x, ok, constant = poly_roots(f, len(R), 4, L)
        assert not constant and x.shape == (len(R), 4)
        for i in range(len(R)):
            found = np.sort(x[i][ok[i]])
            assert len(found) == real, (real, i)
            np.testing.assert_allclose(found, R[i, :real], atol=1e-8 * L)


def test_poly_roots_of_lower_degree_and_constant():
    L = 100.0
    x, ok, constant = poly_roots(lambda x: 2 * x - 30.0 + 0 * x, 3, 4, L)
    assert not constant and ok.sum(axis=1).tolist() == [1, 1, 1]
    np.testing.assert_allclose(x[ok], 15.0, atol=1e-10)
    f = lambda x: 0 * x + np.array([[0.0], [1.0]])
    x, ok, constant = poly_roots(f, 2, 4, L)
    assert constant and ok.all() and x[:, 0].tolist() == [0.0, 0.0]
    np.testing.assert_allclose(np.sort(x[0]), [-25.0, 0.0, 25.0, 50.0])   # scale / 4 apart
    x, ok, constant = poly_roots(f, 2, 4, L, sample=np.array([5.0, 7.0]), spread=40.0)
    assert constant and x[:, 0].tolist() == [5.0, 7.0]
    np.testing.assert_allclose(np.sort(x[1]) - 7.0, [-10.0, 0.0, 10.0, 20.0])


def test_trig_roots_of_a_batch_of_mixed_degrees():
    """−2 − sin θ (its degree-2 DFT terms exactly 0) next to a polynomial of degree
    2: the roots of each as when alone (the first has none)."""
    coef = np.array([[-2.0, 0.0, -1.0, 0.0, 0.0], [0.2, 0.1, 0.3, 0.5, -0.4]])
    theta, ok, constant = trig_roots(_trig(coef), 2, degree=2)
    assert not constant
    alone = trig_roots(_trig(coef[1:]), 1, degree=2)
    np.testing.assert_allclose(theta[1][ok[1]], alone[0][0][alone[1][0]], atol=1e-12)
    assert not ok[0].any()


def test_poly_roots_of_a_batch_of_mixed_degrees():
    p = np.array([[1.0, 0.0, -1.0, 0.0, 0.1], [0.0, 0.0, 1.0, 0.0, -0.25]])

    def f(x):
        return sum(p[:, k:k + 1] * x ** (4 - k) for k in range(5))
    x, ok, constant = poly_roots(f, 2, 4, 1.0)
    assert not constant
    np.testing.assert_allclose(np.sort(x[1][ok[1]]), [-0.5, 0.5], atol=1e-12)


# --- 2. the CNC-R GKM with the shipped modules ---------------------------------------

GKM_CODES = [c.code for c in configurations()][::7]


def _full_rank(m, rng) -> bool:
    """The 6×6 Jacobian, rows v / L and ω, T columns × L, has full rank at one of 8
    random configurations (σ_min / σ_max > 1e-6)."""
    L = characteristic_length(m)
    J = m.jacobian_batch(_sample(m, 8, rng), backend="reference")
    J = J * np.array([1 / L] * 3 + [1.0] * 3)[:, None] * np.where(_rot(m), 1.0, L)
    s = np.linalg.svd(J, compute_uv=False)
    return bool((s[:, -1] / s[:, 0]).max() > 1e-6)


@pytest.fixture(scope="module")
def gkm():
    rng = np.random.default_rng(7)
    out = []
    for code in GKM_CODES:
        m = concrete_machine(code, "pa10-modules")
        out.append((code, m, _full_rank(m, rng)))
    return out


def test_the_gkm_sample_has_both_kinds(gkm):
    full = sum(f for _, _, f in gkm)
    assert len(gkm) == 439 and 100 < full < len(gkm) - 100


def _gkm_targets(m, rng, count=8):
    """Targets away from singularities: σ_min (scaled pose Jacobian) > 0.05, or for a
    structure that never gets there, above half of the best of the sample."""
    Q = _sample(m, 64, rng)
    s = m.singular_values(Q, task="pose")[:, -1]
    least = min(0.05, 0.5 * s.max())
    Q = Q[s > least][:count]
    assert len(Q) == count and least > 1e-3, m.name
    return Q, m.fkine_batch(Q, backend="reference")


def test_every_full_rank_gkm_structure_is_solved(gkm):
    rng = np.random.default_rng(8)
    wrong = []
    for code, m, full in gkm:
        if not full:
            continue
        cf = closed_form(m, "pose")
        if cf is None or cf.everywhere is not None:
            wrong.append(f"{code}: {why_not(m, 'pose') or cf.everywhere}")
            continue
        Q, Ts = _gkm_targets(m, rng)
        r = m.ikine_all_batch(Ts, method="closed-form")
        wrong += [f"{code}: {w}" for w in _check_solutions(m, "pose", Q, Ts, r)]
    assert not wrong, f"{len(wrong)} problems, e.g. {wrong[:5]}"


def test_rank_deficient_gkm_structures_say_so(gkm):
    rng = np.random.default_rng(9)
    wrong = []
    for code, m, full in gkm:
        if full:
            continue
        cf = closed_form(m, "pose")
        reason = why_not(m, "pose") if cf is None else cf.everywhere
        if not (reason or "").startswith("singular everywhere"):
            wrong.append(f"{code}: {reason}")
            continue
        q = _sample(m, 1, rng)[0]
        sols = m.ikine_all(m.fkine(q), method="auto")
        if not (sols.singular or "").startswith("singular everywhere"):
            wrong.append(f"{code}: singular = {sols.singular!r}")
    assert not wrong, f"{len(wrong)} problems, e.g. {wrong[:5]}"


def test_rank_deficient_samples_reach_the_target(gkm):
    """A few singular-everywhere structures: their sample solutions are true ones, and
    most targets get one (joint 3, free, is held at four samples only: a target whose
    solutions need another value of it is missed; the docs say so)."""
    rng = np.random.default_rng(10)
    deficient = [m for _, m, full in gkm if not full][::25]
    found = 0
    for m in deficient:
        q = _sample(m, 1, rng)[0]
        T = m.fkine(q)
        sols = m.ikine_all(T)
        found += len(sols.q) >= 1
        assert _reaches(m.fkine_batch(sols.q, backend="reference"), T, "pose",
                        characteristic_length(m)).all(), m.name
    assert found >= 0.8 * len(deficient), (found, len(deficient))


@pytest.mark.parametrize("joint", [0, 3, 5])
def test_a_joint_at_half_a_turn_is_one_solution(joint):
    m = concrete_machine("R-90.R0.R90.R-90.R90.R0", "pa10-modules")   # the PA10-6C
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    q[joint] = np.pi
    sols = m.ikine_all(m.fkine(q), method="closed-form")
    assert _no_duplicates(m, sols.q) and len(sols.q) == 8


# --- 3. the Robotics Toolbox --------------------------------------------------------

@pytest.mark.parametrize("name", ["puma560", "pa10-6c"])
def test_the_robotics_toolbox_fk_of_every_solution(name):
    pytest.importorskip("roboticstoolbox")
    m = reconkin.load(name)
    robot = m.to_rtb()
    L = characteristic_length(m)
    Q = _away(m, "pose", 12, np.random.default_rng(11))
    Ts = m.fkine_batch(Q)
    for within in (True, False):
        r = m.ikine_all_batch(Ts, method="closed-form", within_limits=within)
        assert r.method == "closed-form"
        for i in range(len(Q)):
            S = r.q[i, :r.count[i]]
            assert len(S) >= 1
            F = np.stack([robot.fkine(q).A for q in S])
            assert _reaches(F, Ts[i], "pose", L).all(), (name, i)
        if not within:
            assert (r.count == 8).all()


def test_the_puma_matches_the_robotics_toolbox_analytic_solver():
    """The Toolbox's Puma560 is reconkin's puma560 in metres (checked here): the eight
    closed-form solutions (no limits) are its ikine_a's eight configurations."""
    rtb = pytest.importorskip("roboticstoolbox")
    from spatialmath import SE3
    puma = rtb.models.DH.Puma560()
    m = reconkin.load("puma560")
    q = np.array([0.3, 0.5, -1.0, 0.2, 0.7, 0.1])
    metres = m.fkine(q)
    metres[:3, 3] /= 1000.0
    if not np.allclose(puma.fkine(q).A, metres, atol=1e-9):
        pytest.skip("the Toolbox's Puma560 is not reconkin's puma560 in metres")
    for q in _away(m, "pose", 6, np.random.default_rng(12)):
        T = m.fkine(q)
        Tm = T.copy()
        Tm[:3, 3] /= 1000.0
        sols = m.ikine_all(T, method="closed-form", within_limits=False)
        assert len(sols.q) == 8
        theirs = []
        for branch in sols.branch:
            s = puma.ikine_a(SE3(Tm, check=False), branch.lower())
            assert s.success, branch
            theirs.append(s.q)
        theirs = np.array(theirs)
        d = _distance(m, sols.q, theirs, wraps=False)
        assert np.diag(d).max() < 1e-6                     # the same configuration each
        assert _no_duplicates(m, theirs)


# --- 4. five-axis against independent models ----------------------------------------

# the independent models: tests/five_axis_models.py


def _head_head_other(q):                 # (X, Y, Z, C + π, −A): the same tool axis
    return q + [0, 0, 0, np.pi, -2 * q[4]]


def _table_table_other(q):               # (C + π, −A, −X, −Y, Z)
    return q * [1, -1, -1, -1, 1] + [np.pi, 0, 0, 0, 0]


FIVE = [("five-axis-head-head", head_head, 4, 3, _head_head_other),
        ("five-axis-table-table", table_table, 1, 0, _table_table_other)]


def _expected(m, q, other, c):
    """Every solution of the target of ``q``: both branches, each C + 2πk within the
    range of C, those within every limit (worked out here)."""
    out = []
    for p in (q, other(q)):
        for k in range(-3, 4):
            s = p.copy()
            s[c] += k * TWO_PI
            if _within_limits(m, s[None]):
                out.append(s)
    return np.array(out)


def _independent_reaches(model, S, T):
    F = np.stack([model(*s) for s in S])
    pos = np.linalg.norm(F[:, :3, 3] - T[:3, 3], axis=1) <= 1e-6
    axis = np.linalg.norm(F[:, :3, 2] - T[:3, 2], axis=1) <= 1e-9
    return pos & axis


@pytest.mark.parametrize("name, model, tilt, c, other", FIVE, ids=[f[0] for f in FIVE])
def test_five_axis_against_an_independent_model(name, model, tilt, c, other):
    m = reconkin.load(name)
    rng = np.random.default_rng(13)
    Q = _sample(m, 80, rng)
    Q = Q[np.abs(Q[:, tilt]) > 0.05][:16]                  # away from the pole
    one = 0
    for q in Q:
        T = model(*q)
        sols = m.ikine_all(T, task="tool-axis", method="closed-form")
        assert sols.method == "closed-form" and sols.singular is None
        assert _independent_reaches(model, sols.q, T).all()
        want = _expected(m, q, other, c)
        assert len(sols.q) == len(want)
        d = np.abs(sols.q[:, None] - want[None]).max(axis=-1)   # exact: wraps are listed
        assert d.min(axis=0).max() < 1e-6 and d.min(axis=1).max() < 1e-6
        assert {b.split(".")[0] for b in sols.branch} == {
            "A+" if s[tilt] > 0 else "A-" for s in want}
        one += len({b.split(".")[0] for b in sols.branch}) == 1
    assert len(Q) == 16
    if name == "five-axis-table-table":
        assert one > 0                                     # A beyond −30°: one branch


@pytest.mark.parametrize("name, model, tilt, c, other", FIVE, ids=[f[0] for f in FIVE])
def test_five_axis_at_the_pole(name, model, tilt, c, other):
    m = reconkin.load(name)
    rng = np.random.default_rng(14)
    for q in _sample(m, 5, rng):
        q[tilt] = 0.0
        T = model(*q)
        sols = m.ikine_all(T, task="tool-axis", method="closed-form")
        assert sols.singular is not None and f"q{c + 1}" in sols.singular
        assert "free" in sols.singular
        assert len(sols.q) >= 1 and _independent_reaches(model, sols.q, T).all()
        sample = [float(x) for x in sols.singular.split("q = [")[1].rstrip("]").split(",")]
        assert _independent_reaches(model, np.array([sample]), T).all()


@pytest.mark.parametrize("name, model, tilt, c, other", FIVE, ids=[f[0] for f in FIVE])
def test_five_axis_without_limits_and_ikine_nearest_q0(name, model, tilt, c, other):
    m = reconkin.load(name)
    q = np.array([0.5, 0.3, 100, -50, -200] if c == 0 else [100, -50, -200, 0.5, 0.3])
    T = model(*q)
    free = m.ikine_all(T, task="tool-axis", method="closed-form", within_limits=False)
    assert sorted(free.branch) == ["A+", "A-"] and (np.abs(free.q[:, c]) <= np.pi).all()
    assert _independent_reaches(model, free.q, T).all()
    sols = m.ikine_all(T, task="tool-axis", method="closed-form")
    assert len(sols.q) == 4                                # two branches × two turns of C
    for s in sols.q:                                       # each wrap of C is reachable
        r = m.ikine(T, q0=s, task="tool-axis")
        assert r.reason == "closed form" and np.abs(r.q - s).max() < 1e-9


@pytest.mark.parametrize("name, q, task", [
    ("pa10-6c", [0.3, 0.5, 1.0, 0.2, 0.0, 0.1], "pose"),
    ("five-axis-head-head", [100, -50, -200, 0.5, 0.0], "tool-axis"),
    ("five-axis-table-table", [0.5, 0.0, 100, -50, -200], "tool-axis")])
def test_ikine_at_a_singular_target_keeps_q0(name, q, task):
    """q0 is itself an exact solution of the (singular) target: the nearest one."""
    m = reconkin.load(name)
    r = m.ikine(m.fkine(q), q0=q, task=task)
    assert r.reason == "closed form"
    np.testing.assert_allclose(r.q, q, atol=1e-9)


# --- 5. ikine with the closed form ----------------------------------------------------

def test_ikine_returns_the_closed_form_solution_nearest_q0():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sols = m.ikine_all(T, method="closed-form")
    assert len(sols.q) == 8
    rng = np.random.default_rng(15)
    for s in sols.q:
        for q0 in (s, s + rng.uniform(-0.05, 0.05, 6)):
            r = m.ikine(T, q0=q0)
            assert r.success and r.reason == "closed form" and r.iterations == 0
            np.testing.assert_allclose(r.q, s, atol=1e-9)


def test_ikine_out_of_reach_and_numeric():
    m = reconkin.load("pa10-6c")
    far = np.eye(4)
    far[:3, 3] = [5000.0, 0.0, 0.0]
    r = m.ikine(far)
    assert not r.success and r.reason != "closed form" and "reach" in r.reason
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    r = m.ikine(T, method="numeric")
    assert r.success and r.reason == "converged" and r.iterations > 0
    assert _reaches(m.fkine(r.q), T, "pose", characteristic_length(m))


def test_closed_form_refused_where_there_is_none():
    m = reconkin.load("ur5")
    assert closed_form(m, "pose") is None and "spherical" in why_not(m, "pose")
    with pytest.raises(MachineError, match="no closed form.*spherical") as info:
        m.ikine_all(m.fkine([0.1] * 6), method="closed-form")
    assert "\n" not in str(info.value)
    assert m.ikine_all(m.fkine([0.1] * 6), method="auto").method == "numeric"


# --- 6. machines of three joints in the position task ---------------------------------

PI = (-np.pi, np.pi)
THREE = {
    "RRR general, base and tool": reconkin.Machine(
        "RRR", (Joint("R", 0.2, 100, 50, 1.2, qlim=PI), Joint("R", -0.3, 30, 300, 0.4, qlim=PI),
                Joint("R", 0.1, 20, 250, -0.7, qlim=PI)), length_unit="mm",
        base=Placement(xyz=(5, 6, 7), rpy=(0.1, 0.2, 0.3)), tool=Placement(xyz=(10, -20, 30))),
    "RRR a1 = 0": reconkin.Machine(
        "RRR a1=0", (Joint("R", 0.0, 300, 0, np.pi / 2, qlim=PI),
                     Joint("R", 0.3, 40, 400, 0.0, qlim=PI),
                     Joint("R", 0.0, -30, 350, 0.0, qlim=PI)), length_unit="mm"),
    "RRR sin alpha1 = 0": reconkin.Machine(
        "RRR s0", (Joint("R", 0.0, 100, 200, 0.0, qlim=PI), Joint("R", 0.0, 0, 150, 1.0, qlim=PI),
                   Joint("R", 0.5, 60, 100, 0.0, qlim=PI)), length_unit="mm"),
    "RTT": reconkin.Machine(
        "RTT", (Joint("R", 0.0, 200, 0, 0.0, qlim=PI), Joint("T", 0.0, 0.0, 0, -np.pi / 2,
                                                            qlim=(0, 500)),
                Joint("T", 0.3, 0.0, 0, 0.0, qlim=(0, 400))), length_unit="mm"),
    "RRT offsets": reconkin.Machine(
        "RRT", (Joint("R", 0.1, 150, 40, 0.9, qlim=PI), Joint("R", -0.2, 20, 250, 0.6, qlim=PI),
                Joint("T", 0.4, 50, 30, 0.3, qlim=(-300, 300))), length_unit="mm"),
    "TRR": reconkin.Machine(
        "TRR", (Joint("T", 0.0, 0.0, 50, np.pi / 2, qlim=(-400, 400)),
                Joint("R", 0.2, 30, 300, 0.5, qlim=PI), Joint("R", 0.0, 10, 200, 0.0, qlim=PI)),
        length_unit="mm"),
    "TTR": reconkin.Machine(
        "TTR", (Joint("T", 0.0, 0.0, 20, 1.1, qlim=(-400, 400)),
                Joint("T", 0.5, 0.0, 30, 0.7, qlim=(-400, 400)),
                Joint("R", 0.0, 25, 150, 0.4, qlim=PI)), length_unit="mm"),
}


@pytest.mark.parametrize("name", list(THREE))
def test_three_joints_in_the_position_task(name):
    m = THREE[name]
    cf = closed_form(m, "position")
    assert cf is not None and cf.kind == "position", why_not(m, "position")
    assert cf.everywhere is None
    Q = _away(m, "position", 12, np.random.default_rng(16), least=0.02)
    Ts = m.fkine_batch(Q)
    r = m.ikine_all_batch(Ts, task="position", method="closed-form")
    assert r.method == "closed-form" and r.count.max() <= 4
    assert not _check_solutions(m, "position", Q, Ts, r)
    numeric = m.ikine_all_batch(Ts, task="position", method="numeric")
    for i in range(len(Q)):                # nothing the numeric method finds is missing
        mine = r.q[i, :r.count[i]]
        assert _distance(m, numeric.q[i, :numeric.count[i]], mine).min(
            axis=1, initial=0).max(initial=0) < 1e-5, (name, i)


# --- other arms, and tables written in the modified convention ------------------------

@pytest.mark.parametrize("name", ["stanford", "kr5", "puma560", "pa10-6c"])
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_other_arms_and_the_modified_convention(name, convention):
    from reconkin.convention import to_convention
    m = to_convention(reconkin.load(name), convention)
    assert m.convention == convention and closed_form(m, "pose") is not None
    Q = _away(m, "pose", 8, np.random.default_rng(18))
    Ts = reconkin.load(name).fkine_batch(Q)                   # the table as shipped
    r = m.ikine_all_batch(Ts, method="closed-form")
    assert not _check_solutions(m, "pose", Q, Ts, r)


# --- 7. base and tool placements -------------------------------------------------------

def _placement(xyz, rpy_deg):
    r, p, y = np.radians(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Rz @ Ry @ Rx, xyz
    return T


def test_base_and_tool_placements():
    plain = reconkin.load("pa10-6c")
    base, tool = ((100, -200, 50), (10, 20, 30)), ((0, 10, 120), (0, 30, 0))
    m = dataclasses.replace(plain, base=Placement(*base), tool=Placement(*tool))
    B, Tt = _placement(*base), _placement(*tool)
    Q = _away(m, "pose", 12, np.random.default_rng(17))
    world = np.stack([B @ plain.fkine(q) @ Tt for q in Q])      # independent of m
    np.testing.assert_allclose(m.fkine_batch(Q), world, atol=1e-9)
    r = m.ikine_all_batch(world, method="closed-form")
    assert not _check_solutions(m, "pose", Q, world, r)
    L = characteristic_length(m)
    for i in range(len(Q)):
        S = r.q[i, :r.count[i]]
        F = np.stack([B @ plain.fkine(q) @ Tt for q in S])
        assert _reaches(F, world[i], "pose", L).all()
        bare = plain.ikine_all(np.linalg.inv(B) @ world[i] @ np.linalg.inv(Tt),
                               method="closed-form")
        np.testing.assert_allclose(bare.q, S, atol=1e-9)
