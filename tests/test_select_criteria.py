"""The criteria of the selection: range use, machine size, manipulability; the order
they give (``rank_by``), the Pareto front over them, and ties.

Each figure is checked against a value computed here apart from the library: the
share of each joint's range from the joint values and the limits of the DH table
(degrees converted here), the module lengths from the DH table, the strokes from the
joint values, the manipulability from a finite-difference Jacobian of the forward
kinematics. Orders, fronts and ties are checked on hand-made summaries.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import reconkin
from reconkin.errors import MachineError
from reconkin.frames import pose_from_xyzrpy
from reconkin.gkm import concrete_machine, load_geometry
from reconkin.select import evaluate, order, pareto_front, rank, sort_key
from reconkin.select.criteria import CRITERIA, RANK_RTOL, check_rank_by
from reconkin.singularity.measures import characteristic_length

PA10 = "R-90.R0.R90.R-90.R90.R0"
GANTRY = "T90.T90.T0.R-90.R90.R0"
UNREACHING = "T90.T0.T90.R-90.R90.R0"        # reaches no pose of the line below


@pytest.fixture(scope="module")
def geometry():
    return load_geometry("pa10-modules")


def _line(n=9):
    y = np.linspace(-1400, 1400, n)
    return pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)


@pytest.fixture(scope="module")
def on_line(geometry):
    """The line (position task) by a gantry (feasible), the PA10's arm (part reached)
    and a structure that reaches none of it."""
    return {e.code: e for e in rank(geometry, _line(), [PA10, GANTRY, UNREACHING],
                                    task="position", jump_length=2000)}


@pytest.fixture(scope="module")
def pa10_pose_path(geometry):
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.6, 0.8, 1.4, 0.5, 1.1, 0.4], 6)
    m = concrete_machine(PA10, geometry)
    return m, evaluate(m, reconkin.load("pa10-6c").fkine_batch(Q), q0=Q[0])


# --- independent references -------------------------------------------------------------

def _limits(machine):
    """(lo, hi) per joint from the DH table: degrees to rad for R joints."""
    out = []
    for j in machine.joints:
        lo, hi = j.qlim
        out.append((math.radians(lo), math.radians(hi)) if j.type == "R" else (lo, hi))
    return out


def _fd_manipulability(machine, q, task, L, h=1e-6):
    """Product of the singular values of the scaled task Jacobian, by central
    differences of the forward kinematics (rows: velocity / L, and ω for a pose)."""
    cols = []
    for i, j in enumerate(machine.joints):
        dq = np.zeros(len(q))
        dq[i] = h
        Fp, Fm = machine.fkine(q + dq), machine.fkine(q - dq)
        v = (Fp[:3, 3] - Fm[:3, 3]) / (2 * h) / L
        dR = (Fp[:3, :3] - Fm[:3, :3]) / (2 * h) @ machine.fkine(q)[:3, :3].T
        w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        col = v if task == "position" else np.concatenate([v, w])
        cols.append(col * (L if j.type == "T" else 1.0))
    return float(np.prod(np.linalg.svd(np.array(cols).T, compute_uv=False)))


# --- each figure against its reference ------------------------------------------------

@pytest.mark.parametrize("code", [PA10, GANTRY])
def test_range_use_stroke_and_size_from_the_dh_table(on_line, code, geometry):
    e = on_line[code]
    m = concrete_machine(code, geometry)
    Q = e.q[e.reached]
    assert len(Q) >= 2
    use = [(Q[:, i].max() - Q[:, i].min()) / (hi - lo)
           for i, (lo, hi) in enumerate(_limits(m))]
    assert np.allclose(e.joint_range_use, use, rtol=1e-12, atol=0)
    assert e.range_use == pytest.approx(max(use), rel=1e-12)
    module = sum(abs(j.a) + abs(j.d) for j in m.joints)
    assert module == 317 + 450 + 480 + 70 and e.module_length == module
    strokes = [Q[:, i].max() - Q[:, i].min() for i, j in enumerate(m.joints)
               if j.type == "T"]
    assert np.isnan(e.joint_stroke[[j.type == "R" for j in m.joints]]).all()
    assert e.stroke == pytest.approx(sum(strokes), rel=1e-12)
    assert e.size == pytest.approx(module + sum(strokes), rel=1e-12)
    if code == GANTRY:                    # the gantry's axes span the 2.8 m line
        assert e.feasible and 2800 - 1e-6 <= e.stroke


def test_manipulability_from_finite_differences(on_line, pa10_pose_path):
    m, e = pa10_pose_path
    L = characteristic_length(m)
    assert e.feasible
    ref = min(_fd_manipulability(m, q, "pose", L) for q in e.q)
    assert e.min_manipulability == pytest.approx(ref, rel=1e-5)
    g = on_line[GANTRY]
    mg = concrete_machine(GANTRY, load_geometry("pa10-modules"))
    ref = min(_fd_manipulability(mg, q, "position", characteristic_length(mg))
              for q in g.q)
    assert g.min_manipulability == pytest.approx(ref, rel=1e-5)


def test_nothing_reached_has_no_figures_and_ranks_last(on_line):
    e = on_line[UNREACHING]
    assert e.reach_fraction == 0
    assert all(math.isnan(v) for v in (e.range_use, e.stroke, e.size,
                                       e.min_manipulability))
    assert e.module_length == 1317
    s = e.summary()
    assert math.isnan(s["size"]) and s["pose_base"] == 0 and isinstance(s["events"], list)
    for name in ("range-use", "size", "manipulability"):
        assert CRITERIA[name].cost(s) == math.inf
        ranked = order([dict(on_line[c].summary()) for c in on_line], name)
        assert ranked[-1]["code"] == UNREACHING


def test_summary_holds_the_events_of_the_path(pa10_pose_path, on_line):
    e = on_line[PA10]
    assert e.path.events                   # leaves the reach: events along the line
    assert e.summary()["events"] == [v.as_dict() for v in e.path.events]


# --- the order ----------------------------------------------------------------------

def _row(code, feasible=True, **figures):
    base = {"code": code, "name": code, "feasible": feasible, "reach_fraction": 1.0,
            "worst_condition": 10.0, "travel": 1.0, "jumps": [], "range_use": 0.5,
            "size": 1000.0, "min_manipulability": 0.1}
    base.update(figures)
    return base


def test_rank_by_changes_the_order():
    a = _row("A", worst_condition=5.0, size=2000.0, min_manipulability=0.05)
    b = _row("B", worst_condition=9.0, size=1000.0, min_manipulability=0.2)
    c = _row("C", worst_condition=7.0, size=1500.0, min_manipulability=0.3, travel=0.5)
    d = _row("D", feasible=False, worst_condition=1.0, size=1.0, min_manipulability=9.0)
    codes = lambda rows: [r["code"] for r in rows]
    assert codes(order([d, c, b, a])) == ["A", "C", "B", "D"]        # condition first
    assert codes(order([d, c, b, a], "size")) == ["B", "C", "A", "D"]
    assert codes(order([d, c, b, a], ["manipulability"])) == ["C", "B", "A", "D"]
    assert codes(order([d, c, b, a], "travel,size")) == ["C", "B", "A", "D"]
    assert codes(sorted([d, c, b, a], key=lambda r: sort_key(r, "size"))) == \
        ["B", "C", "A", "D"]


def test_default_order_is_reach_condition_travel_jumps():
    rows = [_row("E", reach_fraction=0.5, worst_condition=1.0),
            _row("F", travel=2.0), _row("G", travel=2.0, jumps=[3]),
            _row("H", worst_condition=20.0, travel=0.1)]
    assert [r["code"] for r in order(rows)] == ["F", "G", "H", "E"]
    assert [r["code"] for r in order(rows)] == \
        [r["code"] for r in order(rows, "reach,condition,travel,jumps")]


@pytest.mark.parametrize("bad, word", [("reach,speed", "'speed'"), ("", "''"),
                                       ("size,size", "twice"), ([1], "names")])
def test_bad_rank_by_is_one_line(bad, word, geometry):
    with pytest.raises(MachineError) as info:
        check_rank_by(bad)
    text = str(info.value)
    assert "\n" not in text and word in text
    if "unknown" in text:
        assert ", ".join(CRITERIA) in text
    with pytest.raises(MachineError, match="rank_by"):
        rank(geometry, _line(2), [PA10], task="position", rank_by=bad)


# --- the Pareto front over chosen criteria --------------------------------------------

def _dominated(rows, names):
    """Brute force: which rows another one dominates on ``names``."""
    costs = [[CRITERIA[n].cost(r) for n in names] for r in rows]
    return [any(all(x <= y for x, y in zip(o, c)) and o != c for o in costs)
            for c in costs]


def test_pareto_front_over_the_chosen_criteria():
    a = _row("A", size=1000.0, min_manipulability=0.1)
    b = _row("B", size=2000.0, min_manipulability=0.2)
    c = _row("C", size=2000.0, min_manipulability=0.1)       # dominated by A and by B
    rows = [a, b, c]
    assert pareto_front(rows, "size,manipulability").tolist() == [True, True, False]
    assert pareto_front(rows, ["size"]).tolist() == [True, False, False]
    assert pareto_front(rows, "manipulability").tolist() == [False, True, False]
    assert [r["pareto"] for r in order(rows, "size,manipulability")
            if r["code"] == "C"] == [False]
    rng = random.Random(3)
    rows = [_row(f"R{k}", size=rng.choice([1.0, 2.0, 3.0]), travel=rng.choice([1.0, 2.0]),
                 min_manipulability=rng.choice([0.1, 0.2, float("nan")]))
            for k in range(40)]
    for names in (("size", "manipulability"), ("travel", "size", "manipulability"),
                  ("reach", "condition", "travel")):
        assert pareto_front(rows, names).tolist() == \
            [not d for d in _dominated(rows, names)]


# --- ties ---------------------------------------------------------------------------

def test_ties_share_a_rank_and_break_by_code():
    x = _row("Z", worst_condition=4.0)
    y = _row("Y", worst_condition=4.0 * (1 + RANK_RTOL / 10))   # equal within tolerance
    w = _row("X", worst_condition=4.0 * (1 + 10 * RANK_RTOL))   # not equal
    v = _row("W", worst_condition=3.0)
    ranked = order([x, y, w, v])
    assert [(r["code"], r["rank"], r["tie"]) for r in ranked] == \
        [("W", 1, False), ("Y", 2, True), ("Z", 2, True), ("X", 4, False)]
    assert ranked[1]["pareto"] is ranked[2]["pareto"] is False        # W dominates
    again = order([dict(r) for r in reversed([x, y, w, v])])           # any input order
    assert [r["code"] for r in again] == [r["code"] for r in ranked]
    exact = order([dict(r) for r in (x, y, w, v)], rtol=0.0)
    assert [(r["code"], r["rank"]) for r in exact] == [("W", 1), ("Z", 2), ("Y", 3), ("X", 4)]
    for bad in (-1e-6, float("nan"), True, "0"):
        with pytest.raises(MachineError, match="rtol"):
            order([x], rtol=bad)
    infeasible = _row("A", feasible=False, worst_condition=4.0)
    assert [(r["code"], r["rank"]) for r in order([x, infeasible])] == [("Z", 1), ("A", 2)]


def test_rank_marks_ranks_and_ties(on_line):
    ranked = sorted(on_line.values(), key=lambda e: e.rank)
    assert [e.rank for e in ranked] == [1, 2, 3] and not any(e.tie for e in ranked)
    assert ranked[0].code == GANTRY and ranked[0].summary()["rank"] == 1
