"""Singularities and maps under hostile or unusual input, and the rough edges a new
user hit: classes of SCARA and 7-joint arms, Gram determinants, decimals as written,
repeated and extreme options, maps that are constant or singular everywhere.

Every CLI case checks the exit status, a stderr of at most one line without a
traceback, and that no file other than the stated output appeared or changed.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest
import sympy as sp

import reconkin
from reconkin.cli import main
from reconkin.singularity import factoring, singular_conditions, singularity_map, table_values
from reconkin.transforms import decimal_text, exact_length, format_expr, joint_symbols

plots_mod = importlib.import_module("reconkin.singularity.plots")
RNG = np.random.default_rng(11)


def toml(name, rows, unit="mm"):
    """Machine-file text: rows of (type, theta, d, a, alpha), degrees."""
    lines = [f'name = "{name}"', 'source = "test"', f'length_unit = "{unit}"',
             'angle_unit = "deg"']
    for t, th, d, a, al in rows:
        lines += ["[[joints]]", f'type = "{t}"', f"theta = {th!r}", f"d = {d!r}",
                  f"a = {a!r}", f"alpha = {al!r}"]
    return "\n".join(lines) + "\n"


SCARA = toml("scara", [("R", 0, 400, 350, 0), ("R", 0, 0, 300, 180), ("T", 0, 0, 0, 0),
                       ("R", 0, 0, 0, 0)])
IIWA = toml("iiwa-like", [("R", 0, 340, 0, -90), ("R", 0, 0, 0, 90), ("R", 0, 400, 0, 90),
                          ("R", 0, 0, 0, -90), ("R", 0, 400, 0, -90), ("R", 0, 0, 0, 90),
                          ("R", 0, 126, 0, 0)])
PUMA = toml("puma-like", [("R", 0, 0, 0, -90), ("R", 0, 149.09, 431.8, 0),
                          ("R", 0, 0, 20.32, 90), ("R", 0, 433.07, 0, -90),
                          ("R", 0, 0, 0, 90), ("R", 0, 56.25, 0, 0)])
COMPUTED = toml("computed", [("R", 0, 0.1 + 0.2, 0, -90), ("R", 0, 0, math.sqrt(2) * 300, 0),
                             ("R", 0, 0, 1 / 3, 90), ("R", 0, 433.07 / 7, 0, -90),
                             ("R", 0, 0, 0, 90), ("R", 0, 56.25, 0, 0)])
GANTRY = toml("gantry", [("T", 90, 0, 0, 90), ("T", 90, 0, 0, 90), ("T", 0, 0, 0, 0),
                         ("R", 0, 0, 0, -90), ("R", 0, 0, 0, 90), ("R", 0, 0, 0, 0)])


def values(expr, q, n):
    f = sp.lambdify(joint_symbols(n), expr, "numpy")
    return np.asarray(f(*np.asarray(q).T), dtype=float)


def gram(J):
    return np.linalg.det(J.T @ J if J.shape[1] < 6 else J @ J.T)


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A working folder with the machine files; returns a snapshot function."""
    monkeypatch.chdir(tmp_path)
    for name, text in (("scara", SCARA), ("iiwa", IIWA), ("puma", PUMA),
                       ("computed", COMPUTED), ("gantry", GANTRY)):
        (tmp_path / f"{name}.toml").write_text(text)

    def snapshot():
        return {p.name: (p.stat().st_size, p.stat().st_mtime_ns)
                for p in tmp_path.iterdir()}
    return snapshot


def run_cli(capsys, argv, status=0):
    got = main(argv)
    cap = capsys.readouterr()
    assert got == status, cap
    assert "Traceback" not in cap.err and cap.err.count("\n") <= 1, cap.err
    if status:
        assert cap.err.startswith("reconkin: error: ") and cap.out == ""
    return cap


# --- classes and Gram determinants -----------------------------------------------------

def test_scara_elbow_and_gram_determinant_as_sine_squared(files, capsys):
    m = reconkin.loads(SCARA)
    r = singular_conditions(m)
    assert [(c.cls, c.joints, str(c)) for c in r.factors] == [("elbow", (2,), "sin(q2) = 0")]
    assert format_expr(r.determinant) == "11025000000*sin(q2)**2"
    for q in RNG.uniform(-3, 3, (4, 4)) * [1, 1, 100, 1]:
        assert values(r.determinant, q, 4) == pytest.approx(gram(m.jacobian(q)), rel=1e-8)
    before = files()
    out = run_cli(capsys, ["singularities", "scara.toml"]).out
    assert "sin(q2)**2" in out and "cos(q2)" not in out and "elbow" in out
    assert files() == before


def test_seven_joint_arm_elbow():
    m = reconkin.loads(IIWA)
    r = singular_conditions(m)
    assert r.quantity == "det(J J^T)"
    # one condition: the square-free gcd of the minors (no separate cos(q4) + 1 = 0)
    assert [(c.cls, c.joints, str(c)) for c in r.factors] == [("elbow", (4,), "sin(q4) = 0")]
    for q in RNG.uniform(-np.pi, np.pi, (3, 7)):
        J = m.jacobian(q)
        assert values(r.determinant, q, 7) == pytest.approx(gram(J), rel=1e-7,
                                                            abs=1e-9 * np.abs(J).max() ** 12)
        q[3] = 0.0                                   # stretched: rank 5
        J = m.jacobian(q)
        assert np.linalg.matrix_rank(J / np.linalg.norm(J, axis=0), tol=1e-9) == 5


def test_symbolic_scara_elbow():
    m = reconkin.loads(SCARA)
    subs = {**table_values(m, ("theta", "Ks", "Kc")), "a1": 350, "d1": 400}
    r = singular_conditions(m, geometry="symbolic", substitutions=subs)
    assert {(c.cls, c.joints) for c in r.factors} == {("elbow", (2,)), ("geometry", ())}


def test_trig_form_and_product_equal_the_raw_form():
    q2, q3 = joint_symbols(3)[1:]
    raw = [sp.sin(q2) * sp.cos(q3) + sp.cos(q2) * sp.sin(q3),
           1 - sp.cos(q2) ** 2, 15 * sp.sin(q2) + 16 * sp.sin(q2) * sp.cos(q3)
           + 16 * sp.cos(q2) * sp.sin(q3)]
    Q = RNG.uniform(-np.pi, np.pi, (50, 3))
    for e in raw:
        simple = factoring._trig_form(e, len(sp.Add.make_args(e)))
        assert np.allclose(values(simple, Q, 3), values(e, Q, 3), rtol=1e-12, atol=1e-12)
    p = factoring._product(sp.Integer(-6480000), [raw[2]])
    assert p.args[0] == -6480000                     # not distributed over the sum
    assert np.allclose(values(p, Q, 3), -6480000 * values(raw[2], Q, 3))


# --- decimals as written ---------------------------------------------------------------

@pytest.mark.parametrize("x", [431.8, 20.32, -2664.68, 0.1, 1e-30, 0.30000000000000004,
                               433.07 / 7, 12.25, 4715.22])
def test_decimal_text_round_trip(x):
    r = exact_length(x)
    text = decimal_text(r)
    assert text == repr(x)
    assert sp.sympify(text, rational=True) == r


def test_printed_expressions_equal_the_exact_ones():
    x, y = sp.symbols("x y")
    for _ in range(20):
        c = [sp.Rational(int(RNG.integers(-10**8, 10**8)), 10 ** int(RNG.integers(0, 6)))
             for _ in range(3)]
        e = c[0] * sp.cos(x) + c[1] * sp.sin(x) * y + sp.Mul(c[2], x + y, evaluate=False)
        back = sp.sympify(format_expr(e), locals={"x": x, "y": y}, rational=True)
        assert sp.simplify(back - e) == 0
    assert format_expr(sp.pi / 2) == "pi/2" and format_expr(sp.Rational(1, 3)) == "1/3"


def test_lengths_print_as_written(files, capsys):
    m = reconkin.loads(PUMA)
    subs = {**table_values(m, ("theta", "Ks", "Kc", "d")), "a4": 0, "a5": 0}
    data = singular_conditions(m, geometry="symbolic", substitutions=subs).to_json()
    assert data["substitutions"]["d2"] == "149.09" and data["substitutions"]["d4"] == "433.07"
    before = files()
    out = run_cli(capsys, ["singularities", "puma.toml", "--json"]).out
    assert "/5" not in out and "/50000" not in out
    report = json.loads(out)
    r = singular_conditions(m)
    assert float(sp.sympify(report["constant"])) == pytest.approx(float(r.constant), rel=1e-15)
    assert files() == before


def test_computed_floats_give_no_17_digit_integers(files, capsys):
    m = reconkin.loads(COMPUTED)
    r = singular_conditions(m)
    text = run_cli(capsys, ["singularities", "computed.toml"]).out
    text += run_cli(capsys, ["singularities", "computed.toml", "--json"]).out
    assert re.findall(r"(?<![\d.])\d{17,}(?![\d.])", text) == [], text
    data = json.loads(text[text.index("{"):])
    names = {s.name: s for s in joint_symbols(6)}
    det = sp.sympify(data["determinant"], locals=names)
    for q in RNG.uniform(-np.pi, np.pi, (4, 6)):
        J = m.jacobian(q)
        scale = np.prod(np.linalg.norm(J, axis=0))
        assert abs(values(det, q, 6) - np.linalg.det(J)) <= 1e-9 * scale
        assert abs(values(r.determinant, q, 6) - np.linalg.det(J)) <= 1e-9 * scale


# --- symbolic geometry -----------------------------------------------------------------

def test_symbolic_gives_up_with_a_hint(capsys):
    out = run_cli(capsys, ["singularities", "pa10-6c", "--geometry", "symbolic"]).out
    assert "not computed symbolically" in out and "--keep" in out and "--subs" in out


def test_symbolic_twists_stay_reduced_and_fast():
    """Symbolic twists (Ks_i, Kc_i): no half angles of them, every Ks_i at most linear
    (Ks² + Kc² = 1 applied in the ring); was about 40 s, now a few seconds."""
    pa10 = reconkin.load("pa10-6c")
    r = singular_conditions(pa10, geometry="symbolic", substitutions={"a4": 0, "a5": 0, "d5": 0})
    assert r.complete and r.method == "wrist-decoupled" and r.seconds < 30
    ks = [s for s in r.determinant.free_symbols if s.name.startswith("Ks")]
    for c in r.factors:
        for s in ks:
            assert sp.Poly(c.expr, s).degree() <= 1


# --- extreme and repeated options ------------------------------------------------------

@pytest.mark.parametrize("argv", [["--max-terms", "1"], ["--max-terms", "1", "--json"],
                                  ["--method", "wrist-decoupled", "--max-terms", "1"],
                                  ["--geometry", "symbolic", "--max-terms", "2", "--json"]])
def test_max_terms_tiny_is_a_clean_report(files, capsys, argv):
    before = files()
    out = run_cli(capsys, ["singularities", "pa10-6c", *argv]).out
    assert "not computed symbolically" in out
    if "--json" in argv:
        data = json.loads(out, parse_constant=lambda c: pytest.fail(f"JSON has {c}"))
        assert data["complete"] is False and data["constant"] is None
        assert data["determinant"] is None
    assert files() == before


@pytest.mark.parametrize("argv, words", [
    (["--max-terms", "0"], ["--max-terms", "positive"]),
    (["--geometry", "symbolic", "--subs", "a4=0", "--subs", "a4=1"], ["a4", "twice"]),
    (["--geometry", "symbolic", "--subs", "a4=1e400"], ["--subs", "a4", "out of range"]),
    (["--geometry", "symbolic", "--subs", "a4=nan"], ["--subs", "a4", "not a number"]),
    (["--geometry", "symbolic", "--keep", "theta", "--keep", "lengths"], ["--keep",
                                                                          "lengths"]),
    (["--geometry", "symbolic", "--keep", ","], ["--keep"]),
    (["--subs", "a4=0"], ["--geometry symbolic"]),
])
def test_bad_options_one_line(files, capsys, argv, words):
    before = files()
    err = run_cli(capsys, ["singularities", "pa10-6c", *argv], status=2).err
    for w in words:
        assert w in err, err
    assert files() == before


def test_repeated_subs_and_keep_are_merged(files, capsys):
    argv = ["singularities", "scara.toml", "--geometry", "symbolic", "--json"]
    one = json.loads(run_cli(capsys, argv + ["--keep", "theta,Ks,Kc",
                                             "--subs", "a1=350,d1=400"]).out)
    two = json.loads(run_cli(capsys, argv + ["--keep", "theta", "--keep", "Ks,Kc",
                                             "--subs", "a1=350", "--subs", "d1=400"]).out)
    assert two["substitutions"] == one["substitutions"]
    assert {"a1", "d1", "theta4", "Ks2", "Kc2"} <= set(two["substitutions"])
    assert two["determinant"] == one["determinant"]


def test_substitutions_out_of_range_in_the_library():
    with pytest.raises(reconkin.MachineError, match="a4 must be a finite"):
        singular_conditions(reconkin.load("pa10-6c"), geometry="symbolic",
                   substitutions={"a4": sp.Integer(10) ** 400})


# --- maps ------------------------------------------------------------------------------

def test_map_singular_everywhere_warns_once(tmp_path):
    """A subprocess: the warning goes through logging, which pytest would capture."""
    env = dict(os.environ, PYTHONWARNINGS="error::RuntimeWarning")
    run = subprocess.run([sys.executable, "-m", "reconkin", "map", "pa10-6c", "--joints",
                          "2,3", "--fix", "0,0,0,0,0,0", "--grid", "12", "-o", "m.png"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and "every point" in lines[0] and "singular" in lines[0]
    assert "Traceback" not in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.png"]


def test_map_singular_everywhere_in_the_library(caplog, tmp_path):
    pa10 = reconkin.load("pa10-6c")
    for measure, value in (("manipulability", 0.0), ("condition", math.inf)):
        s = singularity_map(pa10, (2, 3), grid=10, fixed=np.zeros(6), measure_name=measure)
        assert s.singular_everywhere and s.constant == value and "singular" in s.notes[0]
        with caplog.at_level("WARNING", logger="reconkin"):
            plots_mod.save_map(s, tmp_path / f"{measure}.png")
        fig = plots_mod._figure(s, None, 50)
        assert "every point is singular" in fig.axes[0].get_title()
        assert [t.get_text() for t in fig.axes[1].get_yticklabels()] == [f"{value:.6g}"]
    assert sum("every point" in r.getMessage() for r in caplog.records) == 2
    regular = singularity_map(pa10, (2, 3), grid=10)
    assert not regular.singular_everywhere and regular.constant is None and not regular.notes


def test_gantry_default_range_and_constant_map(files, capsys):
    m = reconkin.loads(GANTRY)
    s = singularity_map(m, (1, 2), grid=8)
    assert s.x[0] == -1000 and s.x[-1] == 1000              # one metre, not +-1 mm
    assert s.constant == pytest.approx(0.5) and not s.singular_everywhere
    assert "constant" in s.notes[0]
    before = files()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        cap = run_cli(capsys, ["map", "gantry.toml", "--joints", "1,2", "--grid", "8",
                               "--measure", "condition", "-o", "g.png"])
    assert cap.err == ""
    after = files()
    assert set(after) - set(before) == {"g.png"}
    assert {k: v for k, v in after.items() if k != "g.png"} == before


def test_map_title_names_the_gram_determinant():
    for text, joints in ((SCARA, (1, 2)), (IIWA, (2, 4))):
        m = reconkin.loads(text)
        s = singularity_map(m, joints, grid=8)
        fig = plots_mod._figure(s, singular_conditions(m), 60)
        title = fig.axes[0].get_title()
        assert "Gram determinant" in title and "det J" not in title
        assert "sqrt(det(" in fig.axes[1].get_ylabel()


def test_no_numpy_warnings_from_the_commands(files, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for argv in (["singularities", "gantry.toml", "--json"],
                     ["singularities", "scara.toml"],
                     ["map", "scara.toml", "--joints", "2,3", "--grid", "10",
                      "--measure", "condition", "-o", "s.png"],
                     ["map", "pa10-6c", "--joints", "3,5", "--grid", "9", "--measure",
                      "inverse-condition", "-o", "p.png"]):
            cap = run_cli(capsys, argv)
            assert "RuntimeWarning" not in cap.err


@pytest.mark.parametrize("value", ["1e300000000", "1e-300000000", "1/1e300000000"])
def test_huge_exponents_in_subs_are_refused_at_once(files, capsys, value):
    """The size is checked before the exact number is built (it took minutes)."""
    before = files()
    cap = run_cli(capsys, ["singularities", "pa10-6c", "--geometry", "symbolic", "--subs",
                           f"a4={value}"], status=2)
    assert "out of range" in cap.err
    assert files() == before
