"""One operation count: the rules, and the same figures wherever they are reported."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import sympy as sp

import reconkin
from reconkin import kernels
from reconkin.symbolic.opcount import OperationCount, count

x, y, z = sp.symbols("x y z")


@pytest.mark.parametrize("expr,want", [
    (x + y + z, (2, 0, 0)), (x - y, (1, 0, 0)), (-x, (1, 0, 0)), (-x + y, (1, 0, 0)),
    (x * y * z, (0, 2, 0)), (3 * x, (0, 1, 0)), (-x * y, (1, 1, 0)), (x / y, (0, 1, 0)),
    (1 / y, (0, 1, 0)), (x ** 3, (0, 2, 0)), (x ** -2, (0, 2, 0)), (sp.sqrt(x), (0, 0, 1)),
    (sp.sin(x) * sp.cos(x) + 2, (1, 1, 2)), (sp.Integer(5), (0, 0, 0)), (x, (0, 0, 0)),
    (x * y - 2 * sp.sin(x + z) ** 2, (2, 3, 1))])
def test_the_rules(expr, want):
    c = count([expr], "raw")
    assert (c.additions, c.multiplications, c.functions) == want
    assert c.total == sum(want) and c.form == "raw"


def test_temporaries_count_once_and_forms_are_named():
    c = count([x * x, x * y], "after CSE", [(x, sp.sin(z) + 1)])
    assert (c.additions, c.multiplications, c.functions) == (1, 2, 1)
    assert "after CSE" in str(c) and c.as_dict()["total"] == 4
    with pytest.raises(ValueError, match="form"):
        count([x], "optimised")


def test_the_same_figures_everywhere():
    """compare's sizes, the kernels, codegen's header and --json, and the catalogue's
    counter are one definition."""
    from reconkin.catalogue.analysis import cse_ops
    from reconkin.symbolic.complexity import sizes
    from reconkin.symbolic.simplify import simplify_machine_jacobian
    m = reconkin.load("cnc-fig1b")
    s = sizes("cnc-fig1b", "vector")
    assert s["ops_cse"] == s["operations"]["after CSE"]["total"]
    assert s["ops_cse"] <= s["ops_simplified"] <= s["ops_raw"]
    kernel = kernels.get_kernel(m, backend="numpy")
    assert isinstance(kernel.counts, OperationCount) and kernel.operations == kernel.counts.total
    run = subprocess.run([sys.executable, "-m", "reconkin", "codegen", "cnc-fig1b",
                          "--lang", "c", "--json"], capture_output=True, text=True,
                         timeout=300)
    out = json.loads(run.stdout)
    assert out["operations"] == kernel.counts.as_dict()
    assert str(kernel.counts) in out["source"]
    simplified = simplify_machine_jacobian(m, m.symbolic_jacobian())
    ops, form = cse_ops(simplified)
    assert ops == form.operations().total
    temps, (red,) = sp.cse(simplified)
    assert ops == count(red, "after CSE", temps).total


def test_compiled_counts():
    from reconkin import native
    from reconkin.symbolic.opcount import compiled
    m = reconkin.load("pa10-6c")
    c = compiled(native.source(m)[2]["jvb"])
    assert c.form == "compiled" and c.functions == 12 and c.total > 0


def test_point_jacobian_with_symbolic_lengths_costs_less_than_published():
    """bench/opcount.py: the robsynth-serroblib S6RRRRRR10V2 point Jacobian (symbolic
    lengths and offset), each block checked against the raw derivation at random
    points and the translational block against finite differences, costs fewer
    operations in total than the Maple-optimised code published for it."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "bench" / "opcount.py"
    spec = importlib.util.spec_from_file_location("bench_opcount", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = bench.measure()
    assert out["finite_difference_error"] < 1e-6
    for block, published in bench.PUBLISHED.items():
        b = out[block]
        assert b["total"] == b["additions"] + b["multiplications"] + b["functions"]
        assert b["total"] < sum(published), (block, b)
        assert b["functions"] <= published[2]
