"""The CNC-R GKM: configurations (Tables 1, 2) and the unified Jacobian (eq. 18, 19).

The unified Jacobian with a structure substituted is checked against the core's
numeric Jacobian of the concrete machine (an independent, purely numeric reference).
"""


import numpy as np
import pytest
import sympy as sp
from hypothesis import given, strategies as st

import reconkin
from reconkin import MachineError, gkm
from reconkin.cli import main
from reconkin.symbolic.simplify import evaluate

PA10 = reconkin.load("pa10-6c")
CNC = reconkin.load("cnc-fig1b")


def test_there_are_3072_distinct_structures():
    codes = [c.code for c in gkm.configurations()]
    assert len(codes) == len(set(codes)) == 3072 == gkm.N_CONFIGURATIONS


def test_validation_machines_are_recognised():
    assert gkm.configuration_of(PA10).code == "R-90.R0.R90.R-90.R90.R0"
    assert gkm.configuration_of(CNC).code == "T90.T90.T0.R-90.R90.R0"
    assert gkm.configuration_of(CNC).T == (1, 1, 1, 0, 0, 0)


@pytest.mark.parametrize("joint, change, words", [
    (1, {"alpha": 0}, ["joint 1", "α1 must be ±90°"]),
    (4, {"type": "T"}, ["joint 4", "joints 4-6 are rotational"]),
    (6, {"alpha": 180}, ["joint 6", "α6 must be 0° or ±90°"]),
    (2, {"alpha": 45}, ["joint 2", "α2 must be 0°, ±90° or 180°"]),
])
def test_machine_outside_the_gkm_names_joint_and_rule(joint, change, words, tmp_path):
    import dataclasses
    js = list(PA10.joints)
    js[joint - 1] = dataclasses.replace(js[joint - 1], **change)
    m = reconkin.Machine("bent", js, angle_unit="deg")
    with pytest.raises(MachineError) as err:
        gkm.configuration_of(m)
    for w in words:
        assert w in str(err.value)


def test_minus_180_is_the_same_structure_as_180():
    c = gkm.Configuration("RRRRRR", (90, -180, 0, 90, 90, 0))
    assert c.twists[1] == 180 and c.Kc[1] == -1 and c.Ks[1] == 0


@given(st.sampled_from(gkm.configurations()))
def test_code_and_specialise_round_trip(c):
    assert gkm.Configuration.from_code(c.code) == c
    g = gkm.Geometry((10, 20, 30, 40, 50, 60), (1, 2, 3, 4, 5, 6), (7, 8, 9, 10, 11, 12))
    m = gkm.specialise(c, g)
    assert gkm.configuration_of(m) == c and gkm.geometry_of(m) == g


def _values(config, geometry, q):
    """Symbol values (shape (1,)) of one structure at joint values q."""
    sub = gkm.substitution(config, geometry)
    S = gkm.gkm_symbols()
    vals = {k: np.array([float(v)]) for k, v in sub.items()}
    vals.update({s: np.array([x]) for s, x in zip(S.q, q)})
    return vals


def _unified_at(method, config, geometry, q):
    form = gkm.unified_form(method)
    return np.array(form.evaluate(_values(config, geometry, q)))[:, 0].reshape(6, 6)


@pytest.mark.parametrize("machine", [PA10, CNC], ids=["pa10", "cnc"])
@pytest.mark.parametrize("method", ["vector", "newton-euler"])
def test_unified_jacobian_specialises_to_the_machine(machine, method):
    c, g = gkm.configuration_of(machine), gkm.geometry_of(machine)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-2, 2, 6) * np.where(np.array(c.R) == 1, 1.0, 300.0)
        J = _unified_at(method, c, g, q)
        ref = machine.jacobian(q, method=method, frame=gkm.METHOD_FRAME[method])
        np.testing.assert_allclose(J, ref, atol=1e-8 * (1 + abs(ref).max()))


@given(st.sampled_from(gkm.configurations()), st.integers(0, 2 ** 32 - 1))
def test_unified_jacobian_specialises_to_any_structure(c, seed):
    rng = np.random.default_rng(seed)
    g = gkm.Geometry(tuple(rng.uniform(-180, 180, 6).round(2)),
                     tuple(rng.uniform(-500, 500, 6).round(2)),
                     tuple(rng.uniform(-500, 500, 6).round(2)))
    m = gkm.specialise(c, g)
    q = rng.uniform(-3, 3, 6) * np.where(np.array(c.R) == 1, 1.0, 100.0)
    for method in ("vector", "newton-euler"):
        ref = m.jacobian(q, method=method, frame=gkm.METHOD_FRAME[method])
        np.testing.assert_allclose(_unified_at(method, c, g, q), ref,
                                   atol=1e-8 * (1 + abs(ref).max()))


def test_raw_and_simplified_unified_jacobians_agree_and_frames_change_by_eq21():
    values = gkm.sampler()(8, np.random.default_rng(11))
    raw = np.array(evaluate(gkm.derive("newton-euler")[0], values)).T.reshape(-1, 6, 6)
    simp = np.array(gkm.unified_form("newton-euler").evaluate(values)).T.reshape(-1, 6, 6)
    np.testing.assert_allclose(raw, simp, atol=1e-7)
    R = np.array(evaluate(gkm.derive("vector")[1], values)).T.reshape(-1, 3, 3)
    JV = np.array(gkm.unified_form("vector").evaluate(values)).T.reshape(-1, 6, 6)
    np.testing.assert_allclose(JV, np.concatenate([R @ simp[:, :3], R @ simp[:, 3:]], 1),
                               atol=1e-7)


def test_unified_jacobian_matrix_has_the_family_symbols():
    J = gkm.unified_jacobian("vector")
    assert J.shape == (6, 6)
    names = {s.name for s in J.free_symbols}
    assert {"R1", "T1", "Ks2", "Kc2", "theta3", "d2", "a2", "q6"} <= names
    assert "Kc1" not in names                       # Table 2: Kc1 = 0
    assert J[3:, 0] == sp.Matrix([0, 0, gkm.gkm_symbols().R[0]])   # ω of joint 1 = R1·z0


def test_pa10_specialised_and_simplified_is_small_and_exact():
    c, g = gkm.configuration_of(PA10), gkm.geometry_of(PA10)
    J = gkm.specialised_jacobian(c, g, "vector")
    assert sum(sp.count_ops(e) for e in J) <= 400
    q = np.array([0.3, -0.7, 1.1, 0.2, -1.3, 0.5])
    num = np.array(sp.lambdify(reconkin.transforms.joint_symbols(6), J)(*q), dtype=float)
    np.testing.assert_allclose(num, PA10.jacobian(q), atol=1e-9)
    assert any(isinstance(a, sp.cos) and a.args[0] == sp.Symbol("q2", real=True)
               + sp.Symbol("q3", real=True) for a in J.atoms(sp.cos))


def test_cli_jacobian_gkm(capsys):
    assert main(["jacobian", "gkm", "--symbolic", "--method", "newton-euler"]) == 0
    out = capsys.readouterr().out
    assert "J[wz, q6]" in out and "x0 =" in out
    assert main(["jacobian", "gkm"]) == 2
    assert "--symbolic" in capsys.readouterr().err


@pytest.mark.parametrize("engine", ["sympy", "symengine"])
@pytest.mark.parametrize("method, frame, other", [("newton-euler", "base", "vector"),
                                                  ("vector", "end-effector", "newton-euler")])
def test_form_in_the_other_frame_equals_the_other_method(engine, method, frame, other):
    """A method's simplified form in the other frame (eq. 21 inside the straight-line
    program) against the other method's own form: independent derivations, equal at
    random points of the family, with the same exact zeros; the temporaries are named
    once each, in order (those no entry needs dropped)."""
    pytest.importorskip(engine)
    form = gkm.unified_form(method, engine, frame=frame)
    values = gkm.sampler(engine)(32, np.random.default_rng(11))
    a = np.array(form.evaluate(values))
    b = np.array(gkm.unified_form(other, engine).evaluate(values))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-7 * np.abs(b).max())
    names = [str(sym) for sym, _ in form.temps]
    assert names == sorted(set(names), key=lambda n: int(n[1:]))   # each once, in order
    # entries zero only by a trigonometric identity (R Rᵀ z) come out exactly 0
    assert form.nonzero() == gkm.unified_form(other, engine).nonzero()


def test_identity_replacement_shares_subtrees_and_equals_xreplace():
    """The engine's replacement (each distinct subtree once) gives exactly what
    ``xreplace`` gives, on the raw derivations it is used for."""
    from reconkin.symbolic.engines import get_engine
    eng = get_engine("sympy")
    rules = gkm.gkm_identities(gkm.gkm_symbols(), eng)
    for method in ("vector", "newton-euler"):
        raw, rot = gkm.derive(method)
        assert eng.replace(raw + rot, rules) == [e.xreplace(rules) for e in raw + rot]


def test_cse_continues_the_numbering_without_collisions():
    """``Engine.cse(start=k)``: new temporaries x{k}, x{k+1}, ... in both engines, also
    where the input already uses x-symbols, and the program is still equal."""
    from reconkin.symbolic.engines import get_engine
    for name in ("sympy", "symengine"):
        pytest.importorskip(name)
        eng = get_engine(name)
        x0, x1, y = eng.symbol("x0"), eng.symbol("x1"), eng.symbol("y")
        exprs = [eng.sin(x0 + y) * (x0 + y), (x0 + y) ** 2 + x1]
        temps, out = eng.cse(exprs, start=2)
        assert [str(s) for s, _ in temps] == ["x2"]
        back = [e.xreplace({temps[0][0]: temps[0][1]}) for e in out]
        assert [eng.to_sympy(e - f).expand() for e, f in zip(back, exprs)] == [0, 0]


@pytest.mark.parametrize("method, frame", [("vector", None), ("newton-euler", None),
                                           ("newton-euler", "base"),
                                           ("vector", "end-effector")])
def test_no_product_of_exclusive_switches_survives_in_the_program(method, frame):
    """R_i·T_i = 0 (a joint is one type) and Ks_i·Kc_i = 0 (twists are multiples of
    90°): no product in the simplified program, seen through its temporaries, holds
    both of such a pair, so none is computed only to vanish."""
    S = gkm.gkm_symbols()
    partner = {}
    for u, w in [(S.R[i], S.T[i]) for i in range(3)] + [(S.Ks[i], S.Kc[i]) for i in range(6)]:
        partner[u], partner[w] = w, u
    assert all(ks * kc == 0 for choices in gkm.TWIST_CHOICES for ks, kc in
               (gkm.control_values(t) for t in choices))
    form = gkm.unified_form(method, frame=frame)
    monomial = {}

    def factors(e):
        if e in partner:
            return {e}
        if e in monomial:
            return monomial[e]
        if e.is_Mul:
            return set().union(*(factors(a) for a in e.args))
        if e.is_Pow and e.exp.is_Integer and e.exp > 0:
            return factors(e.base)
        return set()
    products = 0
    for sym, expr in list(form.temps) + [(None, e) for e in form.entries]:
        expr = sp.sympify(expr)
        for node in sp.preorder_traversal(expr):
            if node.is_Mul:
                products += 1
                fs = factors(node)
                assert not any(partner[u] in fs for u in fs), (sym, node)
        if sym is not None:
            monomial[sym] = factors(expr)
    assert products > 50
