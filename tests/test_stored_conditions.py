"""Singular conditions read back from a catalogue's text: a parser that accepts the
expressions SymPy prints and nothing else, checked against SymPy and against the
concrete machines' determinants."""

from __future__ import annotations

import random

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from reconkin import gkm
from reconkin.catalogue import shipped_path
from reconkin.catalogue.store import Catalogue
from reconkin.errors import MachineError
from reconkin.select import evaluate
from reconkin.singularity.stored import (MAX_DEPTH, catalogue_conditions,
                                         evaluate as tree_value, parse)

q1, q2, a2, d4 = sp.symbols("q1 q2 a2 d4", real=True)
atoms = st.sampled_from([q1, q2, a2, d4, sp.Integer(2), sp.Rational(3, 7), sp.pi])


def _exprs():
    return st.recursive(atoms, lambda inner: st.one_of(
        st.builds(lambda x, y: x + y, inner, inner),
        st.builds(lambda x, y: x - y, inner, inner),
        st.builds(lambda x, y: x * y, inner, inner),
        st.builds(lambda x: sp.sin(x), inner), st.builds(lambda x: sp.cos(x), inner),
        st.builds(lambda x: x ** 2, inner), st.builds(lambda x: x ** 3, inner),
        st.builds(lambda x: -x, inner)), max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(_exprs(), st.integers(0, 2 ** 32 - 1))
def test_the_parser_reads_what_sympy_prints(expr, seed):
    rng = np.random.default_rng(seed)
    values = {s: float(rng.uniform(-2, 2)) for s in (q1, q2, a2, d4)}
    want = float(expr.subs(values).evalf())
    got = float(tree_value(parse(str(expr)), {str(k): v for k, v in values.items()}))
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("text", [
    "__import__('os').system('touch /tmp/x')", "q1.real", "open('f')", "lambda: 1",
    "1; 2", "q1 if q2 else 0", "exp(q1)", "q0", "Q1", "'q1'", "q1 q2", "sin q1",
    "(" * (MAX_DEPTH + 5) + "q1" + ")" * (MAX_DEPTH + 5), "q1 +", "", "1e999999 @ 2",
    "q1\x00", "x" * 300_000])
def test_anything_else_is_refused_in_one_line(text):
    with pytest.raises(MachineError, match="condition text") as err:
        parse(text)
    assert "\n" not in str(err.value)


def test_stored_determinants_are_the_machines():
    """The catalogue's det J, read back and evaluated with a geometry's lengths, is a
    constant multiple of the concrete machine's det J at random joint values (the
    determinant does not depend on the reference point)."""
    g = gkm.load_geometry("pa10-modules")
    codes = [c.code for c in gkm.configurations()]
    rng = np.random.default_rng(8)
    checked = 0
    with Catalogue.open(shipped_path()) as cat:
        for code in random.Random(4).sample(codes, 60):
            row = cat.get(code)
            m = gkm.concrete_machine(code, g)
            items, _ = catalogue_conditions(row, m)
            if not items or row["singularity"]["determinant"] in ("0", None):
                continue
            values = items[0][2]
            tree = parse(row["singularity"]["determinant"])
            ratios = []
            for _ in range(4):
                q = rng.uniform(-2, 2, 6)
                at = dict(values, **{f"q{i + 1}": q[i] + values.get(f"shift_q{i + 1}", 0)
                                     for i in range(6)})
                J = m.jacobian(q, backend="reference")
                det = np.linalg.det(J)
                if abs(det) < 1e-9 * np.prod(np.linalg.norm(J, axis=0)):
                    break                 # singular everywhere under this geometry
                ratios.append(float(tree_value(tree, at)) / det)
            else:
                assert np.allclose(ratios, ratios[0], rtol=1e-6), (code, ratios)
            if len(ratios) < 4:
                continue
            checked += 1
            if checked == 12:
                break
    assert checked == 12


def test_evaluate_with_a_catalogue_row():
    """A path through the wrist singularity (q5 = 0) comes within rounding of it."""
    g = gkm.load_geometry("pa10-modules")
    code = "R-90.R0.R90.R-90.R90.R0"
    m = gkm.concrete_machine(code, g)
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.3, 0.1], [0.4, 0.6, 1.2, 0.3, -0.3, 0.2], 21)
    with Catalogue.open(shipped_path()) as cat:
        row = cat.get(code)
    e = evaluate(m, m.fkine_batch(Q), conditions=row, q0=Q[0])
    wrist = [v for k, v in e.condition_distance.items() if k.startswith("wrist")]
    assert len(wrist) == 1 and wrist[0] <= 1e-6
    assert all(v > 1 for k, v in e.condition_distance.items() if k.startswith("elbow"))
    assert not e.skipped


def test_a_template_mismatch_is_skipped_with_the_reason():
    g = gkm.load_geometry("pa10-modules")
    joints = list(g.geometry.rows)
    bent = gkm.Geometry(*zip(*[(th, d, 100.0 if i == 3 else a)
                               for i, (th, d, a) in enumerate(joints)]),
                        angle_unit=g.geometry.angle_unit, length_unit=g.geometry.length_unit)
    code = "R-90.R0.R90.R-90.R90.R0"
    m = gkm.specialise(gkm.Configuration.from_code(code), bent)
    with Catalogue.open(shipped_path()) as cat:
        items, why = catalogue_conditions(cat.get(code), m)
    assert items == [] and "a4" in why[0]
