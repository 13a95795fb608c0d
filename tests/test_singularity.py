"""Singular conditions, their classes, and the numeric measures (issue 5).

Known answers (DESIGN.md; tables of Filiposka, Djuric, ElMaraghy 2014, Fig. 1):
PA10-6C det J = −450·480·sin q3·sin q5·(450 sin q2 + 480 sin(q2+q3)) (mm³), and the
CNC machine of Fig. 1b det J = −sin q5. Compared by substituting values, never strings.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, note, strategies as st

import reconkin
import reconkin.poses
from reconkin import Joint, Machine, MachineError
from reconkin.cli import main
from reconkin.singularity import (CheckError, singular_conditions, manipulability,
                                  condition_number, scaled_jacobian, sigma_min,
                                  table_values)
from reconkin.singularity import checks, polys, report, signs, values
from reconkin.transforms import joint_symbols

from strategies import lengths, right_angles

Q = joint_symbols(6)
q1, q2, q3, q4, q5, q6 = Q
RNG = np.random.default_rng(7)


def machine(rows, name="test"):
    return Machine(name, tuple(Joint(t, theta=th, d=d, a=a, alpha=al, angle_unit="deg")
                               for t, th, d, a, al in rows), "test", "mm", "deg")


def values_at(expr, q, extra=None):
    subs = {s: v for s, v in zip(joint_symbols(len(q)), q)}
    subs.update(extra or {})
    return float(expr.subs(subs).evalf())


@pytest.fixture(scope="module")
def pa10():
    return reconkin.load("pa10-6c")


@pytest.fixture(scope="module")
def pa10_report(pa10):
    return singular_conditions(pa10)


def test_pa10_known_determinant(pa10, pa10_report):
    known = -450 * 480 * sp.sin(q3) * sp.sin(q5) * (450 * sp.sin(q2) + 480 * sp.sin(q2 + q3))
    assert pa10_report.method == "wrist-decoupled"
    for q in RNG.uniform(-np.pi, np.pi, (5, 6)):
        want = values_at(known, q)
        assert values_at(pa10_report.determinant, q) == pytest.approx(want, rel=1e-9, abs=1e-3)
        assert np.linalg.det(pa10.jacobian(q)) == pytest.approx(want, rel=1e-7, abs=1e-3)


def test_pa10_classes_and_joints(pa10_report):
    got = {c.cls: c.joints for c in pa10_report.factors}
    assert got == {"wrist": (5,), "elbow": (3,), "shoulder": (2, 3)}
    assert all(c.points >= 1 and c.power == 1 for c in pa10_report.factors)


def test_cnc_known_determinant():
    m = reconkin.load("cnc-fig1b")
    r = singular_conditions(m)
    for q in RNG.uniform(-np.pi, np.pi, (4, 6)) * [500, 500, 500, 1, 1, 1]:
        assert values_at(r.determinant, q) == pytest.approx(-np.sin(q[4]), abs=1e-12)
        assert np.linalg.det(m.jacobian(q)) == pytest.approx(-np.sin(q[4]), abs=1e-9)
    assert [(c.cls, c.joints) for c in r.factors] == [("wrist", (5,))]


def _point_on(expr, q0, joint, lo=-np.pi, hi=np.pi):
    """A root of expr along one joint, by bisection on a sign change (test's own)."""
    f = sp.lambdify(Q, expr)
    t = np.linspace(lo, hi, 720)
    v = np.array([f(*np.r_[q0[:joint - 1], x, q0[joint:]]) for x in t])
    i = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0][0]
    a, b = t[i], t[i + 1]
    for _ in range(70):
        mid = (a + b) / 2
        fa = f(*np.r_[q0[:joint - 1], a, q0[joint:]])
        fm = f(*np.r_[q0[:joint - 1], mid, q0[joint:]])
        a, b = (mid, b) if np.sign(fa) == np.sign(fm) else (a, mid)
    q = q0.copy()
    q[joint - 1] = (a + b) / 2
    return q


def test_each_factor_vanishes_on_its_condition(pa10, pa10_report):
    for c in pa10_report.factors:
        for _ in range(3):
            q0 = RNG.uniform(-np.pi, np.pi, 6)
            q = _point_on(c.expr, q0, c.joints[-1])
            J = pa10.jacobian(q)
            hadamard = np.prod(np.linalg.norm(J, axis=0))
            assert abs(np.linalg.det(J)) <= 1e-9 * hadamard
            assert sigma_min(pa10, q) <= 1e-9
            assert sigma_min(pa10, q0) > 1e-6          # the random start is regular


def test_json_parses_with_sympify(pa10_report):
    data = json.loads(json.dumps(pa10_report.to_json()))
    names = {s.name: s for s in Q}
    prod = sp.sympify(data["constant"])
    for f in data["factors"]:
        prod *= sp.sympify(f["expr"], locals=names) ** f["power"]
        assert f["condition"].endswith("= 0") and f["class"] in report.CLASSES
    assert data["nonvanishing"] == []
    for f in data["nonvanishing"]:
        prod *= sp.sympify(f["expr"], locals=names) ** f["power"]
    q = RNG.uniform(-np.pi, np.pi, 6)
    assert values_at(prod, q) == pytest.approx(values_at(pa10_report.determinant, q), rel=1e-12)


def test_symbolic_geometry_calibration(pa10):
    """Issue 6 calibration: PA10 structure, θ offsets 0, spherical wrist, lengths symbols."""
    subs = {**table_values(pa10, ("Ks", "Kc")), **{f"theta{i}": 0 for i in range(1, 7)},
            "a4": 0, "a5": 0, "d5": 0}
    r = singular_conditions(pa10, geometry="symbolic", substitutions=subs)
    a1, a2, a3, d4 = sp.symbols("a1 a2 a3 d4", real=True)
    J11 = a2 * (a3 * sp.sin(q3) - d4 * sp.cos(q3)) * (
        a1 + a2 * sp.cos(q2) + a3 * sp.cos(q2 + q3) + d4 * sp.sin(q2 + q3))
    known = J11 * -sp.sin(q5)
    assert r.method == "wrist-decoupled" and r.complete
    for _ in range(4):
        geo = {s: RNG.uniform(-2, 2) for s in (a1, a2, a3, d4)}
        q = RNG.uniform(-np.pi, np.pi, 6)
        got = float(r.determinant.subs(geo).subs(dict(zip(Q, q))))
        assert got == pytest.approx(values_at(known, q, geo), rel=1e-9, abs=1e-12)
    by_cls = {c.cls for c in r.factors}
    assert {"wrist", "elbow", "shoulder", "geometry"} <= by_cls
    assert {str(s) for s in r.determinant.free_symbols} <= {"a1", "a2", "a3", "d4", "q2",
                                                            "q3", "q5"}


def test_partially_symbolic_is_fast_enough_for_the_catalogue(pa10):
    subs = {**table_values(pa10, ("theta", "Ks", "Kc")), "a4": 0, "a5": 0, "d5": 0}
    r = singular_conditions(pa10, geometry="symbolic", substitutions=subs)
    assert r.method == "wrist-decoupled"
    assert any("d4" in str(c.expr) for c in r.factors)


def test_singular_everywhere_parallel_translational_axes():
    m = machine([("T", 0, 0, 0, 0), ("T", 0, 100, 0, 0), ("T", 0, 0, 0, 90),
                 ("R", 0, 0, 0, -90), ("R", 0, 0, 0, 90), ("R", 0, 50, 0, 0)])
    r = singular_conditions(m)
    assert r.singular_everywhere and r.determinant == 0 and not r.factors
    assert any("translational" in n for n in r.notes)
    assert np.linalg.matrix_rank(m.jacobian(RNG.uniform(-1, 1, 6))) < 6


def test_offset_wrist_uses_full_determinant():
    m = machine([("R", 0, 317, 0, -90), ("R", -90, 0, 450, 0), ("R", 90, 0, 0, 90),
                 ("R", 0, 480, 0, -90), ("R", 0, 0, 30, 90), ("R", 0, 70, 0, 0)])
    r = singular_conditions(m)
    assert r.method == "full"
    for q in RNG.uniform(-np.pi, np.pi, (3, 6)):
        assert values_at(r.determinant, q) == pytest.approx(np.linalg.det(m.jacobian(q)),
                                                            rel=1e-8, abs=1e-3)
    with pytest.raises(MachineError, match="no spherical wrist"):
        singular_conditions(m, method="wrist-decoupled")


def test_gram_rank_drop_for_planar_arm():
    m = machine([("R", 0, 0, 300, 0), ("R", 0, 0, 200, 0), ("R", 0, 0, 100, 0)])
    r = singular_conditions(m)
    assert r.method == "gram" and r.quantity == "det(J^T J)"
    assert [c.joints for c in r.factors] == [(2,)]
    q = np.array([0.4, 0.0, 0.9])                   # arm stretched: rank 2 < 3
    assert values_at(r.factors[0].expr, q) == pytest.approx(0, abs=1e-12)
    assert np.linalg.matrix_rank(m.jacobian(q)) == 2
    qr = RNG.uniform(-3, 3, 3)
    JtJ = m.jacobian(qr).T @ m.jacobian(qr)
    assert values_at(r.determinant, qr) == pytest.approx(np.linalg.det(JtJ), rel=1e-8)
    with pytest.raises(MachineError, match="square"):
        singular_conditions(m, method="full")


def test_gram_without_common_factor_says_so():
    m = machine([("R", 0, 0, 300, 0), ("R", 0, 0, 200, 0)])
    r = singular_conditions(m)
    assert not r.factors and any("no common factor" in n for n in r.notes)


def test_too_large_is_reported_not_hidden(pa10):
    r = singular_conditions(pa10, method="full", max_terms=3)
    assert not r.complete and r.determinant is None and "max_terms" in r.notes[0]


def test_bad_substitutions(pa10):
    with pytest.raises(MachineError, match="unknown geometry symbol"):
        singular_conditions(pa10, geometry="symbolic", substitutions={"z9": 0})
    with pytest.raises(MachineError, match="both Ks2 and Kc2"):
        singular_conditions(pa10, geometry="symbolic", substitutions={"Ks2": 1})
    with pytest.raises(MachineError, match="geometry='symbolic'"):
        singular_conditions(pa10, substitutions={"a4": 0})
    with pytest.raises(MachineError, match="unknown method"):
        singular_conditions(pa10, method="berkowitz")


def test_check_catches_a_wrong_product(pa10):
    pc = polys.PolyChain(pa10)
    ev = values._Evaluator(6, [])
    insts = values._instances(pa10, pc, 1, RNG)
    wrong = -6480000 * sp.sin(q3) * sp.sin(q5) * (15 * sp.sin(q2) + 16 * sp.sin(q2 - q3))
    with pytest.raises(CheckError):
        checks._check_product(wrong, ev, insts, RNG, 4, 1e-7)


def test_check_catches_a_changed_factor(pa10):
    pc = polys.PolyChain(pa10)
    insts = values._instances(pa10, pc, 1, RNG)
    checks._check_equal(sp.sin(q2) * sp.cos(q3) + sp.cos(q2) * sp.sin(q3), sp.sin(q2 + q3),
                        insts, RNG, 1e-7)
    with pytest.raises(CheckError, match="simplification changed a factor"):
        checks._check_equal(sp.sin(q2) * sp.cos(q3), sp.sin(q2 + q3), insts, RNG, 1e-7)


def test_symbolic_instances_are_checked_at_their_geometry(pa10):
    pc = polys.PolyChain(pa10, "symbolic")
    insts = values._instances(pa10, pc, 2, RNG)
    assert any(s.name == "a2" for s in insts[0].values)
    a2 = next(s for s in insts[0].values if s.name == "a2")
    checks._check_equal(a2 * sp.sin(q2) ** 2, a2 - a2 * sp.cos(q2) ** 2, insts, RNG, 1e-7)
    with pytest.raises(CheckError):
        checks._check_equal(a2 * sp.sin(q2), sp.sin(q2), insts, RNG, 1e-7)


def test_random_poses_come_from_the_pose_sampler():
    m = machine([("T", 0, 0, 0, 90), ("R", 0, 0, 100, 0)] + [("R", 0, 0, 0, 90)] * 4)
    inst = values._Instance(m, {}, values._scale(m))
    Q = values._random_q(inst, np.random.default_rng(4), 500)
    assert Q.shape == (500, 6) and np.abs(Q[:, 1:]).max() <= np.pi
    assert 100 < np.abs(Q[:, 0]).max() <= 2 * inst.length == 200
    np.testing.assert_array_equal(Q, reconkin.poses.sample_poses(
        m, 500, rng=np.random.default_rng(4), reach=200))


@given(st.lists(st.tuples(st.sampled_from("RT"), right_angles, lengths, lengths, right_angles),
                min_size=6, max_size=6))
def test_random_structures_product_equals_det(rows):
    m = machine(rows)
    r = singular_conditions(m)                                # checks run inside (CheckError)
    # an incomplete report (polynomial past max_terms) checks nothing: filter it out, and
    # hypothesis fails the test (health check) if such reports take over the examples
    assume(r.complete)
    rot = np.array([t == "R" for t, *_ in rows])
    poses = RNG.uniform(-np.pi, np.pi, (3, 6))
    poses[:, ~rot] *= 300 / np.pi                    # translational variables in mm
    if r.singular_everywhere:
        note("singular everywhere")
        for q in poses:                              # the verdict must be true: rank < 6
            J = m.jacobian(q)
            Jn = J / np.linalg.norm(J, axis=0)       # unit columns: mm and rad comparable
            assert np.linalg.matrix_rank(Jn, tol=1e-9) < 6
        return
    assert r.factors or r.nonvanishing or r.determinant.is_number
    for q in poses:
        J = m.jacobian(q)
        scale = np.prod(np.linalg.norm(J, axis=0))
        assert abs(values_at(r.determinant, q) - np.linalg.det(J)) <= 1e-7 * max(scale, 1)
        prod = float(r.constant)
        for f in (*r.factors, *r.nonvanishing):
            prod *= values_at(f.expr, q) ** f.power
        assert abs(prod - np.linalg.det(J)) <= 1e-7 * max(scale, 1)
        for f in r.nonvanishing:                     # proved sign and bound hold
            v = values_at(f.expr, q)
            assert np.sign(v) == f.sign and abs(v) >= f.lower_bound


# --- factors that never vanish (not conditions) --------------------------------------

RAND0 = [("R", 1.5707963267948966, -1.0991712400376326, 0.0, -2.9684081726065514),
         ("T", 0.0, 0.0, -0.8862975515969067, 1.5707963267948966),
         ("R", 1.5707963267948966, 1.1706476768550123, 0.0, -1.7081478105864063),
         ("R", 0.0, 0.019581619736846356, 0.0, -1.5707963267948966),
         ("R", 0.0, 0.0, 0.0, 1.5707963267948966),
         ("R", 0.0, 0.1, 0.0, 0.0)]
"""A random structure of the review (radians): det J has the factor c·cos(q3) + d with
|c| < |d|, and twists whose sines and cosines are floats."""


def rand0_file(tmp_path):
    lines = ['name = "rand0"', 'source = ""', 'length_unit = ""', 'angle_unit = "rad"']
    for t, th, d, a, al in RAND0:
        lines += ["[[joints]]", f'type = "{t}"', f"theta = {th!r}", f"d = {d!r}",
                  f"a = {a!r}", f"alpha = {al!r}"]
    path = tmp_path / "rand0.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_factor_of_constant_sign_is_not_a_condition(tmp_path):
    """Review finding: c·cos(q3) + d with |c| < |d| was reported as a condition."""
    m = reconkin.load(str(rand0_file(tmp_path)))
    r = singular_conditions(m)
    # joint 3 alone: its wrist-centre velocity turns parallel to the T axis of joint 2
    assert [(c.cls, c.joints) for c in r.factors] == [("elbow", (3,)), ("wrist", (5,))]
    assert all(c.points > 0 for c in r.factors)          # every condition has real poses
    (f,) = r.nonvanishing
    assert f.joints == (3,) and f.sign == 1 and f.lower_bound > 0
    t = np.linspace(-np.pi, np.pi, 100001)
    v = sp.lambdify(q3, f.expr, "numpy")(t)
    assert np.all(v >= f.lower_bound) and f.lower_bound >= 0.9 * v.min()
    # float coefficients: scaled so that the largest is 1 (no 1e17 coefficients shown)
    coeffs = [abs(float(c)) for c, _ in (t.as_coeff_Mul() for t in sp.Add.make_args(f.expr))]
    assert max(coeffs) == 1.0
    assert abs(float(r.constant)) < 1.0
    for q in RNG.uniform(-np.pi, np.pi, (4, 6)):         # product still equals det J
        J = m.jacobian(q)
        prod = float(r.constant) * values_at(f.expr, q) * np.prod(
            [values_at(c.expr, q) for c in r.factors])
        assert prod == pytest.approx(np.linalg.det(J), rel=1e-9)
        assert values_at(r.determinant, q) == pytest.approx(np.linalg.det(J), rel=1e-9)
    data = json.loads(json.dumps(r.to_json()))
    assert len(data["factors"]) == 2 and len(data["nonvanishing"]) == 1
    assert data["nonvanishing"][0]["sign"] == 1
    assert not any("no real pose" in n for n in r.notes)


def test_constant_sign_with_exact_twists_and_the_cli(tmp_path, capsys):
    """The same structure in degrees (exact twists): exact coefficients, still proved."""
    rows = [(t, np.degrees(th), d, a, np.degrees(al)) for t, th, d, a, al in RAND0]
    r = singular_conditions(machine([(t, round(th, 5), d, a, round(al, 5))
                            for t, th, d, a, al in rows]))
    assert [c.joints for c in r.factors] == [(3,), (5,)] and len(r.nonvanishing) == 1
    assert not r.nonvanishing[0].expr.has(sp.Float)
    assert main(["singularities", str(rand0_file(tmp_path))]) == 0
    out = capsys.readouterr().out
    conds = [ln for ln in out.splitlines() if " = 0   joints" in ln]
    assert len(conds) == 2 and all("cos(q3)" not in ln for ln in conds)
    assert "never zero" in out and "e+15" not in out and "e+17" not in out


@pytest.mark.parametrize("expr, joints, sign", [
    (sp.cos(q3) + 2, (3,), 1),
    (-3 - sp.cos(q2) * sp.sin(q2 + q3), (2, 3), -1),
    (sp.sin(q2) ** 2 + 2 * sp.cos(2 * q3 - q2) ** 2 + sp.Rational(1, 10), (2, 3), 1),
    (sp.cos(q3) + 1, (3,), None),                        # touches 0 at q3 = π
    (sp.sin(q2) ** 2 + sp.sin(q3) ** 2, (2, 3), None),   # zero on points, no sign change
    (sp.cos(q3) + sp.Rational(1, 2), (3,), None),        # changes sign
])
def test_nonvanishing_proof(expr, joints, sign):
    m = machine([("R", 0, 0, 100, 90)] * 6)
    got = signs._nonvanishing(report.Condition(expr, joints, "other"), m)
    if sign is None:
        assert isinstance(got, str)
        return
    assert isinstance(got, report.NonvanishingFactor) and got.sign == sign
    syms = [Q[j - 1] for j in joints]
    pts = RNG.uniform(-np.pi, np.pi, (20000, len(syms)))
    v = sp.lambdify(syms, expr, "numpy")(*pts.T)
    assert np.all(np.sign(v) == sign) and np.abs(v).min() >= got.lower_bound


def test_nonvanishing_not_claimed_for_translational_or_geometry():
    m = machine([("T", 0, 0, 0, 90)] + [("R", 0, 0, 100, 90)] * 5)
    a1 = sp.Symbol("a1", real=True)
    assert isinstance(signs._nonvanishing(
        report.Condition(q1 ** 2 + 1, (1,), "other"), m), str)
    assert isinstance(signs._nonvanishing(
        report.Condition(sp.cos(q2) + a1, (2,), "other"), m), str)


def test_trig_bounds_bound_the_gradient():
    expr = 3 * sp.sin(q2) * sp.cos(q2 + 2 * q3) + sp.cos(q3) ** 3 - sp.Rational(1, 2)
    B, D = signs._trig_bounds(expr, [q2, q3])
    pts = RNG.uniform(-np.pi, np.pi, (5000, 2))
    f = sp.lambdify([q2, q3], [expr, expr.diff(q2), expr.diff(q3)], "numpy")
    v, d2, d3 = (np.asarray(x) for x in f(*pts.T))
    assert np.abs(v).max() <= B and np.abs(d2).max() <= D[0] and np.abs(d3).max() <= D[1]
    assert signs._trig_bounds(sp.sin(q2 / 2), [q2]) is None       # not 2π-periodic
    assert signs._trig_bounds(sp.sqrt(2 + sp.cos(q2)), [q2]) is None


def test_factors_are_primitive(pa10_report):
    for c in pa10_report.factors:
        assert c.expr.as_content_primitive()[0] == 1


# --- numeric measures ------------------------------------------------------------------

def test_measures_match_definitions(pa10):
    L = 800.0
    Qs = RNG.uniform(-np.pi, np.pi, (20, 6))
    w = pa10.manipulability(Qs, length=L)
    k = pa10.condition_number(Qs, length=L)
    s = pa10.sigma_min(Qs, length=L)
    for i, q in enumerate(Qs):
        J = pa10.jacobian(q)
        Jh = np.vstack([J[:3] / L, J[3:]])
        sv = np.linalg.svd(Jh, compute_uv=False)
        assert w[i] == pytest.approx(np.sqrt(np.linalg.det(Jh @ Jh.T)), rel=1e-8)
        assert k[i] == pytest.approx(sv[0] / sv[-1], rel=1e-8)
        assert s[i] == pytest.approx(sv[-1], rel=1e-8)
        assert pa10.manipulability(q, length=L) == pytest.approx(w[i], rel=1e-12)
    assert manipulability(pa10, Qs[0]) == pytest.approx(pa10.manipulability(Qs[0]))


def test_measures_independent_of_length_unit(pa10):
    metres = Machine("pa10 m", tuple(Joint(j.type, j.theta, j.d / 1000, j.a / 1000, j.alpha,
                                           j.angle_unit) for j in pa10.joints),
                     "", "m", pa10.angle_unit)
    cnc = reconkin.load("cnc-fig1b")
    cnc_m = Machine("cnc m", tuple(Joint(j.type, j.theta, j.d / 1000, j.a / 1000, j.alpha,
                                         j.angle_unit) for j in cnc.joints),
                    "", "m", cnc.angle_unit)
    for a, b, scale_q in ((pa10, metres, None), (cnc, cnc_m, [1e-3] * 3 + [1] * 3)):
        Qs = RNG.uniform(-1, 1, (5, 6)) * ([300] * 3 + [1] * 3 if scale_q else 1)
        Qb = Qs * scale_q if scale_q else Qs
        assert np.allclose(condition_number(a, Qs), condition_number(b, Qb), rtol=1e-8)
        assert np.allclose(manipulability(a, Qs), manipulability(b, Qb), rtol=1e-8)


def test_measures_at_singular_poses(pa10):
    q = np.array([0.3, 0.5, 0.0, 0.2, 0.7, 0.1])          # sin q3 = 0
    assert pa10.sigma_min(q) < 1e-12 and pa10.condition_number(q) > 1e12
    assert scaled_jacobian(pa10, pa10.jacobian(q), 2.0)[0, 0] == pytest.approx(
        pa10.jacobian(q)[0, 0] / 2)
    with pytest.raises(MachineError, match="positive"):
        pa10.manipulability(q, length=-1)
    with pytest.raises(MachineError, match="shape"):
        pa10.sigma_min(np.zeros((3, 5)))


# --- command line --------------------------------------------------------------------

def test_cli_singularities_json(capsys):
    assert main(["singularities", "pa10-6c", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert sorted(f["class"] for f in data["factors"]) == ["elbow", "shoulder", "wrist"]
    assert data["method"] == "wrist-decoupled"


def test_cli_singularities_symbolic_text(capsys):
    assert main(["singularities", "pa10-6c", "--geometry", "symbolic", "--keep",
                 "theta,Ks,Kc", "--subs", "a4=0,a5=0,d5=0"]) == 0
    out = capsys.readouterr().out
    assert "wrist" in out and "d4" in out


def test_cli_bad_input(capsys):
    assert main(["singularities", "pa10-6c", "--subs", "a4=0"]) == 2
    assert main(["singularities", "pa10-6c", "--geometry", "symbolic", "--subs", "a4"]) == 2
    assert main(["singularities", "pa10-6c", "--method", "gram"]) == 2
    err = capsys.readouterr().err
    assert err.count("reconkin: error:") == 3 and "Traceback" not in err


def test_cli_jacobian_condition_number_and_warning(capsys):
    assert main(["jacobian", "pa10-6c", "--q", "0.1,0.7,0.8,0.4,0.5,0.6"]) == 0
    cap = capsys.readouterr()
    assert "condition number:" in cap.out and "warning" not in cap.err
    assert main(["jacobian", "pa10-6c", "--q", "0.1,0.7,0.8,0.4,0.0001,0.6", "--json"]) == 0
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert data["near_singular"] and data["condition_number"] > 1e3
    assert "near a singular pose" in cap.err


def test_check_false_skips_only_the_product_checks(pa10, pa10_report):
    r = singular_conditions(pa10, check=False)
    assert [(c.cls, c.joints, c.points > 0) for c in r.factors] == [
        (c.cls, c.joints, True) for c in pa10_report.factors]


def test_subs_given_twice_is_refused(capsys):
    from reconkin.cli import main
    status = main(["singularities", "pa10-6c", "--geometry", "symbolic", "--subs", "a4=1,a4=2"])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.strip() == ("reconkin: error: --subs: a4 is "
                                                         "given twice")
