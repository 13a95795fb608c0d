"""Choosing the structure for a task: geometry files, evaluate, rank.

The checks of the issue: a path made by the forward kinematics of the PA10-6C is
feasible for the PA10-6C's structure code under the PA10's lengths; a long straight
line out of the arm's reach is not feasible for it but is for a structure with
translational axes; every structure reported feasible reproduces every pose by its
own forward kinematics (checked here, apart from the solver); geometry files round
trip exactly and bad ones fail with one line naming file:line:key.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import sympy as sp

import reconkin
from reconkin import gkm
from reconkin.errors import MachineError
from reconkin.frames import pose_from_xyzrpy
from reconkin.gkm import (GKMGeometry, concrete_machine, dumps_geometry, load_geometry,
                          loads_geometry, save_geometry)
from reconkin.model import Placement
from reconkin.select import evaluate, pareto_front, rank, sort_key

PA10 = "R-90.R0.R90.R-90.R90.R0"
GANTRY = "T90.T90.T0.R-90.R90.R0"
CODES = [PA10, GANTRY, "T90.T0.T90.R-90.R90.R0", "R90.T0.T0.R90.R90.R0",
         "T-90.R0.R0.R90.R-90.R0"]


@pytest.fixture(scope="module")
def geometry():
    return load_geometry("pa10-modules")


def _pa10_path(n=15):
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.6, 0.8, 1.4, 0.5, 1.1, 0.4], n)
    return Q, reconkin.load("pa10-6c").fkine_batch(Q)


def _line(n=29):
    """A straight line 2.8 m long in y; its ends are ~1.5 m from the PA10's shoulder,
    whose reach is 1 m (a2 + d4 + d6)."""
    y = np.linspace(-1400, 1400, n)
    return pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)


def _reproduces(machine, q, Ts, task):
    """Forward kinematics of ``q`` against the targets, by plain numpy."""
    F = machine.fkine_batch(q)
    pos = np.abs(F[:, :3, 3] - Ts[:, :3, 3]).max() < 1e-3           # mm
    if task == "position":
        return pos
    if task == "tool-axis":
        return pos and np.abs(F[:, :3, 2] - Ts[:, :3, 2]).max() < 1e-6
    return pos and np.abs(F[:, :3, :3] - Ts[:, :3, :3]).max() < 1e-6


# --- geometry files ----------------------------------------------------------------

def test_the_shipped_geometry_is_the_pa10(geometry):
    pa10 = reconkin.load("pa10-6c")
    m = concrete_machine(PA10, geometry)
    assert [(j.type, j.theta, j.d, j.a, j.alpha) for j in m.joints] == \
        [(j.type, j.theta, j.d, j.a, j.alpha) for j in pa10.joints]
    assert gkm.builtin_geometries() == ["pa10-modules"]


def test_limits_follow_the_joint_type(geometry):
    m = concrete_machine(GANTRY, geometry)
    assert [j.qlim for j in m.joints[:3]] == [(-1500, 1500)] * 3
    assert [j.qlim for j in m.joints[3:]] == [(-180, 180)] * 3
    assert np.allclose(m.limits[3:], [[-math.pi, math.pi]] * 3)


def test_round_trip_is_exact(tmp_path, geometry):
    g = GKMGeometry(gkm.Geometry((0.5, -90, 1e-3, 0, 0, 7), (317, 0.1, 0, 480, 0, 70),
                                 (0, 450, 1 / 3, 0, 0, 0), "deg", "mm"),
                    qlim_R=((-170.5, 170), None, (-1, 1), None, None, (0, 0)),
                    qlim_T=(None, (-1e3, 2.5), None, None, None, None),
                    base=Placement((1, 2, 3), (0, 0, 90)), tool=Placement(xyz=(0, 0, 0.1)),
                    name='odd "name"\n', source="s")
    for value in (g, geometry):
        assert loads_geometry(dumps_geometry(value)) == value
        path = tmp_path / "g.toml"
        save_geometry(value, path)
        assert load_geometry(path) == value
        assert dumps_geometry(load_geometry(path)) == path.read_text()
    m = concrete_machine(GANTRY, g)
    assert m.base == g.base and m.tool == g.tool
    assert m.joints[1].qlim == (-1e3, 2.5) and m.joints[0].qlim is None


def _text_of(geometry) -> str:
    return dumps_geometry(geometry)


def _nth_header(n):
    return lambda text: [i for i, l in enumerate(text.split("\n"), 1)
                         if l == "[[joints]]"][n - 1]


@pytest.mark.parametrize("edit, where, key", [
    (lambda t: t[:t.rindex("[[joints]]")], _nth_header(5), "joint 6 is missing"),
    (lambda t: t.replace("d = 480", "d = nan"), "d = nan", "joint 4: 'd'"),
    (lambda t: t.replace("a = 450", "a = inf"), "a = inf", "joint 2: 'a'"),
    (lambda t: t.replace("qlim_T = [-1500, 1500]", "qlim_T = [1500, -1500]", 1),
     "qlim_T = [1500", "joint 1: 'qlim_T'"),
    (lambda t: t.replace("qlim_R = [-180, 180]", "qlim_R = [10, -10]", 1),
     "qlim_R = [10", "joint 1: 'qlim_R'"),
    (lambda t: t.replace("d = 480\n", "", 1), _nth_header(4), "joint 4: missing key 'd'"),
    (lambda t: t.replace("theta = 90", "theta = 'x'"), "theta = 'x'", "joint 3: 'theta'"),
    (lambda t: t.replace("d = 70\n", "d = 70\nqlim_T = [0, 1]\n"), "qlim_T = [0, 1]",
     "joint 6: 'qlim_T'"),
    (lambda t: t.replace("angle_unit", "angle_units"), "angle_units", "angle_units"),
    (lambda t: t + "\n[tool]\nxyz = [0, 0]\n", "xyz = [0, 0]", "[tool]: 'xyz'"),
])
def test_bad_geometry_names_file_line_key(tmp_path, geometry, edit, where, key):
    text = edit(_text_of(geometry))
    line = where(text) if callable(where) else next(
        i for i, l in enumerate(text.split("\n"), 1) if where in l)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(MachineError) as info:
        load_geometry(path)
    message = str(info.value)
    assert "\n" not in message and key in message, message
    assert message.startswith(f"{path}:{line}: "), message


def test_bad_files_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    with pytest.raises(MachineError, match="FIFO|fifo|pipe"):
        load_geometry(fifo)
    with pytest.raises(MachineError, match="no such file"):
        load_geometry(tmp_path / "none.toml")
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * ((1 << 20) + 1))
    with pytest.raises(MachineError, match="bytes"):
        load_geometry(big)
    with pytest.raises(MachineError, match="TOML syntax"):
        loads_geometry("length_unit = ", "x.toml")
    with pytest.raises(MachineError, match="7 .*tables"):
        loads_geometry(_text_of(load_geometry("pa10-modules"))
                       + "\n[[joints]]\ntheta = 0\nd = 0\na = 0\n")


# --- evaluate ----------------------------------------------------------------------

def test_a_path_of_the_pa10_is_feasible_for_its_code(geometry):
    Q, Ts = _pa10_path()
    m = concrete_machine(PA10, geometry)
    e = evaluate(m, Ts, q0=Q[0])
    assert e.feasible and e.reach_fraction == 1.0 and e.jumps == []
    assert e.code == PA10
    assert _reproduces(m, e.q, Ts, "pose")
    assert 1 <= e.median_condition <= e.worst_condition < 1e3
    assert 0 < e.min_sigma_min and e.travel > 0


def test_distance_to_the_singular_conditions(geometry):
    Q, Ts = _pa10_path(8)
    m = concrete_machine(PA10, geometry)
    report = reconkin.singularity.singular_conditions(m)
    e = evaluate(m, Ts, q0=Q[0], conditions=report)
    assert e.skipped == [] and len(e.condition_distance) == len(report.factors)
    q5 = sp.Symbol("q5", real=True)
    wrist = [k for k in e.condition_distance if k.startswith("sin(q5)")]
    assert wrist and math.isclose(e.condition_distance[wrist[0]],
                                  float(np.abs(np.sin(e.q[:, 4])).min()), rel_tol=1e-12)
    e2 = evaluate(m, Ts, q0=Q[0], conditions=[sp.sin(q5), sp.Symbol("a2") * q5])
    assert list(e2.condition_distance) == ["sin(q5) = 0"]
    assert "a2" in e2.skipped[0]
    row = {"code": PA10, "singularity": {"factors": [
        {"class": "wrist", "condition": "x = 0",
         "expr": "__import__('os').system('touch /tmp/reconkin-pwned')"},
        {"class": "wrist", "condition": "sin(q5) = 0", "expr": "sin(q5)"}]}}
    e3 = evaluate(m, Ts, q0=Q[0], conditions=row)       # text read safely, or refused
    assert "condition text" in e3.skipped[0]
    assert not os.path.exists("/tmp/reconkin-pwned")
    assert e3.condition_distance == {"wrist: sin(q5) = 0": pytest.approx(
        float(np.abs(np.sin(e.q[:, 4])).min()), rel=1e-12)}
    e4 = evaluate(m, Ts, q0=Q[0], conditions=["sin(q5)"])
    assert e4.condition_distance == {} and "text is never parsed" in e4.skipped[0]


def test_limits_make_a_path_infeasible(geometry):
    Q, Ts = _pa10_path(6)
    tight = GKMGeometry(geometry.geometry, qlim_R=((-10, 10),) + geometry.qlim_R[1:],
                        qlim_T=geometry.qlim_T)
    e = evaluate(concrete_machine(PA10, tight), Ts, q0=Q[0] * 0)
    assert not e.feasible and e.reach_fraction < 1.0


# --- rank --------------------------------------------------------------------------

def test_a_long_line_needs_translational_axes(geometry):
    line = _line()
    ranked = rank(geometry, line, CODES, task="position")
    by_code = {e.code: e for e in ranked}
    assert set(by_code) == set(CODES)
    assert by_code[GANTRY].feasible
    assert not by_code[PA10].feasible and by_code[PA10].reach_fraction < 1
    assert ranked[0].code == GANTRY and ranked[0].pareto
    feasible = [e.feasible for e in ranked]
    assert feasible == sorted(feasible, reverse=True)         # feasible first
    for e in ranked:                                          # independent of the solver
        if e.feasible:
            m = concrete_machine(e.code, geometry)
            assert _reproduces(m, e.q, line, "position"), e.code
            assert np.all(e.q >= m.limits[:, 0]) and np.all(e.q <= m.limits[:, 1])
    assert [e.code for e in rank(geometry, line, CODES, task="position", top=2)] == \
        [e.code for e in ranked[:2]]


def test_every_feasible_structure_reproduces_a_pose_path(geometry):
    Q, Ts = _pa10_path(8)
    calls = []
    ranked = rank("pa10-modules", Ts, CODES[:3] + ["R90.R0.R0.R90.R90.R0"], q0=Q[0],
                  progress=lambda e, k, n: calls.append((k, n)))
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert PA10 in {e.code for e in ranked if e.feasible}
    assert ranked == sorted(ranked, key=sort_key)       # feasible, then worst condition
    keys = [(not e.feasible, e.worst_condition) for e in ranked if e.feasible]
    assert keys == sorted(keys)
    for e in ranked:
        if e.feasible:
            assert _reproduces(concrete_machine(e.code, geometry), e.q, Ts, "pose")


def test_filters_select_codes(geometry):
    line = _line(5)
    cnc = rank(geometry, line, CODES, task="position", family="cnc", jump_length=2000)
    assert {e.code for e in cnc} == {GANTRY, "T90.T0.T90.R-90.R90.R0"}
    robots = rank(geometry, line, CODES, task="position", types="R",
                  jump_length=2000)
    assert {e.code for e in robots} == {PA10, "R90.T0.T0.R90.R90.R0"}
    with pytest.raises(MachineError):
        rank(geometry, line, CODES, types="X")
    with pytest.raises(MachineError):
        rank(geometry, line, CODES, top=0)


def test_pareto_front_marks_the_non_dominated(geometry):
    line = _line(5)
    ranked = rank(geometry, line, CODES, task="position", jump_length=2000)
    front = pareto_front(ranked)
    assert [e.pareto for e in ranked] == front.tolist() and front.any()
    V = [(e.reach_fraction, e.worst_condition, e.travel) for e in ranked]
    for i, (r, c, t) in enumerate(V):
        dominated = any(r2 >= r and c2 <= c and t2 <= t and (r2, c2, t2) != (r, c, t)
                        for r2, c2, t2 in V)
        assert front[i] == (not dominated)
