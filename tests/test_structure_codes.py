"""Structure codes of the CNC-R GKM as MACHINE on the command line: with a geometry
file (a concrete machine), or with symbolic lengths for symbolic work."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import sympy as sp

from reconkin import gkm
from reconkin.gkm import geometry_file

CODE = "R-90.R0.R90.R-90.R90.R0"


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "reconkin", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def test_singularities_of_a_code_under_a_geometry_file():
    r = _run("singularities", CODE, "--geometry", "pa10-modules")
    assert r.returncode == 0, r.stderr
    assert "sin(q5) = 0" in r.stdout and "sin(q3) = 0" in r.stdout
    bad = _run("singularities", "pa10-6c", "--geometry", "nosuch.toml")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_symbolic_jacobian_of_a_code_equals_the_concrete_machine():
    """The unified model with the code's switches and twists, at random lengths, is the
    Jacobian of the machine those lengths make."""
    from reconkin.gkm.unified import gkm_symbols, substitution, unified_form
    config = gkm.Configuration.from_code(CODE)
    form = unified_form("vector").subs(substitution(config))
    J = form.matrix()
    rng = np.random.default_rng(4)
    rows = [(0.0, float(rng.uniform(-300, 300)), float(rng.uniform(-300, 300)))
            for _ in range(6)]
    geometry = gkm.Geometry(*zip(*rows), angle_unit="deg", length_unit="mm")
    m = gkm.specialise(config, geometry)
    S = gkm_symbols()
    values = {}
    for i, (th, d, a) in enumerate(rows):
        values[S.theta[i]], values[S.d[i]], values[S.a[i]] = th, d, a
    q = rng.uniform(-2, 2, 6)
    values.update({s: float(x) for s, x in zip(sp.symbols("q1:7", real=True), q)})
    got = np.array(J.subs(values).evalf(), dtype=float)
    assert np.abs(got - m.jacobian(q, backend="reference")).max() <= 1e-9 * 1000
    r = _run("jacobian", CODE, "--symbolic")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"# CNC-R GKM structure {CODE}")


def test_outputs_never_overwrite_the_geometry_file(tmp_path):
    g = tmp_path / "g.toml"
    shutil.copy(geometry_file.builtin_geometry_path("pa10-modules"), g)
    before = g.read_bytes()
    r = _run("codegen", CODE, "--geometry", str(g), "-o", str(g))
    assert r.returncode == 2 and g.read_bytes() == before
    r = _run("export", CODE, "--geometry", str(g), "--format", "toml", "-o", str(g))
    assert r.returncode == 2 and g.read_bytes() == before
