"""Singular conditions, measures and maps of a task (issue "Moving the machine", item 2).

Every symbolic result is held against the numeric task Jacobian
``m.jacobian(q, task=...)`` (world frame, tool point).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import sympy as sp

import reconkin
from reconkin import MachineError
from reconkin.cli import main
from reconkin.model import Placement
from reconkin.singularity import singular_conditions, singularity_map
from reconkin.singularity import measures
from reconkin.transforms import joint_symbols

RNG = np.random.default_rng(7)


def sigma_min_unit(J: np.ndarray) -> float:
    """σ_min/σ_max of J with unit columns (0 where the rank drops); a column at the
    rounding level (a joint that does not move the tool point) stays zero."""
    norms = np.linalg.norm(J, axis=0)
    zero = norms <= 1e-10 * norms.max()
    s = np.linalg.svd(np.where(zero, 0.0, J) / np.where(zero, 1.0, norms),
                      compute_uv=False)
    return float(s[-1] / s[0])


def random_q(m, k):
    lo, hi = np.clip(m.limits[:, 0], -np.pi, None), np.clip(m.limits[:, 1], None, np.pi)
    return RNG.uniform(lo, hi, size=(k, m.n))


@pytest.fixture(scope="module")
def hh():
    return reconkin.load("five-axis-head-head")


@pytest.fixture(scope="module")
def hh_tool_axis(hh):
    return singular_conditions(hh, task="tool-axis")


def test_head_head_tool_axis_has_the_A_axis_condition(hh, hh_tool_axis):
    r = hh_tool_axis
    assert (r.task, r.rows, r.method, r.quantity) == ("tool-axis", 5, "full", "det J")
    conds = {str(c): c for c in r.factors}
    assert "sin(q5) = 0" in conds
    c = conds["sin(q5) = 0"]
    assert c.cls == "tool-axis" and c.joints == (5,) and c.points >= 1
    assert r.seconds < 5


def test_head_head_sigma_min_vanishes_on_the_condition_only(hh, hh_tool_axis):
    q5 = joint_symbols(5)[4]
    expr = [c.expr for c in hh_tool_axis.factors if c.joints == (5,)][0]
    for q in random_q(hh, 20):
        q_on = q.copy()
        q_on[4] = 0.0                                   # A = 0: the tool along C
        assert float(expr.subs(q5, 0.0)) == pytest.approx(0.0, abs=1e-12)
        assert sigma_min_unit(hh.jacobian(q_on, task="tool-axis")) < 1e-9
        assert hh.sigma_min(q_on, task="tool-axis") < 1e-9
        assert abs(np.sin(q[4])) > 1e-3
        assert sigma_min_unit(hh.jacobian(q, task="tool-axis")) > 1e-4
    # the determinant equals the numeric 5x5 det J at random poses
    f = sp.lambdify(joint_symbols(5), hh_tool_axis.determinant, "numpy")
    for q in random_q(hh, 10):
        assert f(*q) == pytest.approx(np.linalg.det(hh.jacobian(q, task="tool-axis")),
                                      abs=1e-9)


def test_head_head_pose_is_never_rank_deficient(hh):
    """6x5 pose Jacobian: C and A always span two rotations, X Y Z the translations."""
    r = singular_conditions(hh, task="pose")
    assert r.method == "gram" and r.factors == () and not r.singular_everywhere
    assert sp.simplify(r.determinant - 1) == 0
    for q in random_q(hh, 10):
        q[4] = 0.0                                      # even where tool-axis is singular
        assert hh.sigma_min(q, task="pose") > 1e-3
        assert sigma_min_unit(hh.jacobian(q)) > 1e-3


def _pa10_tool_at_wrist_centre():
    """The PA10-6C with a [tool] 70 mm back along z6: the tool point is the wrist
    centre, so the position rows lose rank with the arm (shoulder, elbow)."""
    m = reconkin.load("pa10-6c")
    return dataclasses.replace(m, tool=Placement(xyz=(0, 0, -70)))


def test_pa10_position_conditions_hold_numerically():
    m = _pa10_tool_at_wrist_centre()
    r = singular_conditions(m, task="position")
    assert (r.method, r.quantity, r.rows) == ("gram", "det(J J^T)", 3)
    got = sorted(str(c) for c in r.factors)
    assert got == sorted(["15*sin(q2) + 16*sin(q2 + q3) = 0", "sin(q3) = 0"]), got
    assert {c.cls for c in r.factors} == {"shoulder", "elbow"}
    qs = joint_symbols(6)
    for c in r.factors:
        f = sp.lambdify(qs, c.expr, "numpy")
        k = c.joints[-1] - 1
        hits = 0
        for q in random_q(m, 30):
            # a point on the condition: solve along joint k from q
            t = np.linspace(-np.pi, np.pi, 720) + 1e-3     # no sample exactly on a root
            Q = np.tile(q, (t.size, 1))
            Q[:, k] = t
            v = f(*Q.T)
            i = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
            if not i.size:
                continue
            a, b = t[i[0]], t[i[0] + 1]
            for _ in range(60):
                mid = (a + b) / 2
                qa, qm = q.copy(), q.copy()
                qa[k], qm[k] = a, mid
                if np.sign(f(*qm)) == np.sign(f(*qa)):
                    a = mid
                else:
                    b = mid
            q_on = q.copy()
            q_on[k] = (a + b) / 2
            assert sigma_min_unit(m.jacobian(q_on, task="position")) < 1e-7
            hits += 1
        assert hits >= 3
    # away from every condition the 3x6 rows have rank 3
    for q in random_q(m, 20):
        vals = [abs(float(sp.lambdify(qs, c.expr)(*q))) for c in r.factors]
        if min(vals) > 1e-2:
            assert sigma_min_unit(m.jacobian(q, task="position")) > 1e-6


def test_pa10_position_at_the_flange_has_no_hypersurface():
    """With the tool point 70 mm past the wrist centre the wrist moves it too: the
    3x6 rows never lose rank on a hypersurface (the 20 minors have no common factor)."""
    m = reconkin.load("pa10-6c")
    r = singular_conditions(m, task="position")
    assert r.factors == () and not r.singular_everywhere
    assert any("no common factor" in n for n in r.notes)
    for q in random_q(m, 10):
        assert sigma_min_unit(m.jacobian(q, task="position")) > 1e-8


def test_table_table_tool_axis():
    m = reconkin.load("five-axis-table-table")
    r = singular_conditions(m, task="tool-axis")
    assert [str(c) for c in r.factors] == ["sin(q2) = 0"]
    assert r.factors[0].cls == "tool-axis"
    for q in random_q(m, 10):
        q_on = q.copy()
        q_on[1] = 0.0
        assert sigma_min_unit(m.jacobian(q_on, task="tool-axis")) < 1e-9
        if abs(np.sin(q[1])) > 1e-2:
            assert sigma_min_unit(m.jacobian(q, task="tool-axis")) > 1e-5


def test_tool_rpy_not_right_angles_is_exact(hh):
    """A tool turned by 30° and 45°: exact sines/cosines in the ring, the conditions
    still checked against the numeric Jacobian (CheckError otherwise)."""
    m = dataclasses.replace(hh, tool=Placement(xyz=(5, 0, 200), rpy=(30, 0, 45)))
    r = singular_conditions(m, task="tool-axis")
    assert r.complete and r.factors
    for q in random_q(m, 5):
        J = m.jacobian(q, task="tool-axis")
        f = sp.lambdify(joint_symbols(5), r.determinant, "numpy")
        assert float(f(*q)) == pytest.approx(np.linalg.det(J), abs=1e-6 * max(
            1.0, float(np.prod(np.linalg.norm(J, axis=0)))))


def test_unknown_task_is_one_line_machine_error(hh):
    with pytest.raises(MachineError) as e:
        singular_conditions(hh, task="bogus")
    assert "\n" not in str(e.value) and "bogus" in str(e.value)
    with pytest.raises(MachineError):
        measures.sigma_min(hh, np.zeros(5), task="bogus")
    with pytest.raises(MachineError):
        singularity_map(hh, (4, 5), grid=3, task="bogus")
    with pytest.raises(MachineError):
        singular_conditions(hh, task="tool-axis", method="gram")


def test_cli_unknown_task_exits_2(capsys):
    assert main(["singularities", "five-axis-head-head", "--task", "bogus"]) == 2


def test_cli_task_json(capsys):
    assert main(["singularities", "five-axis-head-head", "--task", "tool-axis",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["task"] == "tool-axis" and data["rows"] == 5
    assert [(f["condition"], f["class"]) for f in data["factors"]] == [
        ("sin(q5) = 0", "tool-axis")]


def test_measures_with_task_batch_and_single(hh):
    Q = random_q(hh, 6)
    Q[0, 4] = 0.0
    for task in ("pose", "position", "tool-axis"):
        s = measures.sigma_min(hh, Q, task=task)
        single = [measures.sigma_min(hh, q, task=task) for q in Q]
        assert np.allclose(s, single, atol=1e-9)
        assert np.allclose(s, hh.sigma_min(Q, task=task), atol=1e-9)
    assert measures.manipulability(hh, Q[0], task="tool-axis") == pytest.approx(0, abs=1e-9)


def test_map_task_draws_that_task(hh, tmp_path):
    smap = singularity_map(hh, (4, 5), grid=9, task="tool-axis", fixed=np.zeros(5))
    assert smap.task == "tool-axis" and smap.rows == 5
    assert np.allclose(smap.values[4], 0.0, atol=1e-9)          # q5 = 0 row
    assert smap.values[2, 2] > 0.1
    from reconkin.singularity.plots import _figure
    r = singular_conditions(hh, task="tool-axis")
    fig = _figure(smap, r, 50)
    title = fig.axes[0].get_title()
    assert "tool-axis task" in title and "det J" in title
    out = tmp_path / "m.png"
    assert main(["map", "five-axis-head-head", "--joints", "4,5", "--grid", "12",
                 "--task", "tool-axis", "-o", str(out)]) == 0
    assert out.stat().st_size > 0
