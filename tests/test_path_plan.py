"""The global plan of reconkin.path.follow: every branch tracked, the sequence chosen
over the whole path; its events; --plan, --q0 and --branch of the command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import reconkin
from reconkin import gkm
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.frames import rotation_to_rpy
from reconkin.path import follow
from reconkin.path_events import events
from reconkin.select.ranking import evaluate_code

PA10 = "R-90.R0.R90.R-90.R90.R0"
#: A smooth joint motion of the PA10-6C; the first pose's solution nearest the seed
#: table is the flipped wrist and shoulder (q1 ≈ -174°), whose q6 runs into its ±180°
#: limit on the way, so the greedy follower jumps there.
START = [0.1, 0.5, 1.0, 0.2, 0.7, 0.1]
END = [0.3, 0.6, 1.2, -0.4, 0.9, -0.4]


@pytest.fixture(scope="module")
def pa10():
    g = gkm.load_geometry("pa10-modules")
    m = gkm.concrete_machine(PA10, g)
    Q = np.linspace(START, END, 200)
    return g, m, Q, m.fkine_batch(Q, backend="reference")


@pytest.fixture(scope="module")
def pa10_csv(tmp_path_factory, pa10):
    _, _, _, Ts = pa10
    path = tmp_path_factory.mktemp("plan") / "pa10.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "roll", "pitch", "yaw"])
        for T in Ts:
            w.writerow([repr(float(v)) for v in [*T[:3, 3], *rotation_to_rpy(T[:3, :3])]])
    return str(path)


def test_greedy_jumps_on_the_pa10_path(pa10):
    _, m, _, Ts = pa10
    r = follow(m, Ts, plan="greedy")
    assert r.plan == "greedy" and r.jumps                 # the case the plan is for
    assert [e.kind for e in r.events if e.pose in r.jumps] == ["branch-change"]


def test_global_follows_the_pa10_path_without_a_jump(pa10):
    _, m, Q, Ts = pa10
    r = follow(m, Ts)
    assert r.plan == "global" and r.reached.all() and r.jumps == []
    assert not [e for e in r.events if e.kind in ("branch-change", "rewind")]
    assert np.abs(r.q - Q).max() < 1e-6                 # the motion that made the path
    assert len(r.starts) >= 2                             # several branches were tracked
    assert np.abs(r.residual_position).max() < 1e-6 * 1317   # L of the structure


def test_start_at_q0_or_at_a_branch(pa10):
    _, m, Q, Ts = pa10
    every = follow(m, Ts[:20])
    for i in range(len(every.starts)):
        r = follow(m, Ts[:20], branch=np.int64(i))
        assert np.abs(r.q[0] - every.starts[i]).max() < 1e-4
    flipped = every.starts[np.argmax(np.abs(every.starts - Q[0]).max(axis=1))]
    r = follow(m, Ts[:20], q0=flipped + 0.01)
    assert np.abs(r.q[0] - flipped).max() < 1e-4
    with pytest.raises(MachineError, match="branch 99: the first pose has"):
        follow(m, Ts[:5], branch=99)
    with pytest.raises(MachineError, match="q0 or branch"):
        follow(m, Ts[:5], q0=Q[0], branch=0)
    with pytest.raises(MachineError, match="branch goes with the global plan"):
        follow(m, Ts[:5], branch=0, plan="greedy")
    with pytest.raises(MachineError, match="q0 must be 6"):
        follow(m, Ts[:5], q0=[1.0, 2.0])


def test_selection_calls_the_pa10_feasible_on_its_own_path(pa10):
    g, _, _, Ts = pa10
    e = evaluate_code(PA10, g, Ts, "pose")
    assert e.feasible and e.jumps == [] and e.reach_fraction == 1.0
    assert not evaluate_code(PA10, g, Ts, "pose", plan="greedy").feasible


def test_unreached_poses_keep_the_best_attempt(pa10):
    g, _, _, Ts = pa10
    other = gkm.concrete_machine("R90.R0.R0.R90.R90.R0", g)   # cannot follow the path
    r = follow(other, Ts[:10])
    assert not r.reached.any() and len(r.starts) == 0
    at_zero = np.linalg.norm(other.fkine_batch(np.zeros((10, 6)))[:, :3, 3]
                             - Ts[:10, :3, 3], axis=1)
    assert (r.residual_position < at_zero / 2).all()     # the solver's best, not a filler


def _cli(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_path_plans_and_events(pa10_csv, capsys):
    base = ["path", PA10, "--geometry", "pa10-modules", "--poses", pa10_csv]
    status, out, err = _cli(capsys, *base, "--json")
    assert status == 0, err
    doc = json.loads(out)
    assert doc["plan"] == "global" and doc["summary"]["jumps"] == [] and doc["events"] == []
    assert doc["pose_base"] == 1 and len(doc["starts"]) >= 2
    status, out, err = _cli(capsys, *base, "--json", "--plan", "greedy")
    doc = json.loads(out)
    jump = doc["summary"]["jumps"]
    assert len(jump) == 1 and doc["plan"] == "greedy"
    assert [(e["pose"], e["kind"]) for e in doc["events"]] == [(jump[0], "branch-change")]
    status, out, _ = _cli(capsys, *base, "--plan", "greedy")
    assert status == 0 and f"pose {jump[0]}: branch-change" in out and "(pose 1 = first)" in out
    assert f"jumps at poses: {jump[0]}" in out


@pytest.mark.parametrize("extra, words", [
    (["--q0", "1,2"], ["--q0", "expected 6 values, got 2"]),
    (["--q0", "1,2,3,4,5,x"], ["--q0"]),
    (["--branch", "99"], ["branch 99", "8 solution"]),
    (["--branch", "-1"], ["--branch must be 0 or more"]),
    (["--branch", "0", "--plan", "greedy"], ["--branch goes with --plan global"]),
    (["--branch", "0", "--q0", "0,0,0,0,0,0"], ["--q0 and --branch"]),
])
def test_cli_bad_starts(pa10_csv, capsys, tmp_path, extra, words):
    out_csv = tmp_path / "out.csv"
    status, _, err = _cli(capsys, "path", PA10, "--geometry", "pa10-modules", "--poses",
                          pa10_csv, "--csv", out_csv, *extra)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), err
    assert not out_csv.exists()


def test_select_cli_takes_the_plan_options(pa10_csv, capsys):
    status, _, err = _cli(capsys, "select", "--poses", pa10_csv, "--geometry",
                          "pa10-modules", "--q0", "1,2", "--types", "RRR")
    assert status == 2 and "--q0: expected 6 values, got 2" in err
    assert len(err.strip().splitlines()) == 1


def test_five_axis_turns_c_at_the_pole():
    """A tool axis tilted 60° to one side of the C axis, then to the other: with A in
    [-30°, 120°], C must turn 180° once; the plan turns it at the pole, the greedy
    follower where A runs into its limit, 30° from the pole."""
    m = reconkin.load("five-axis-table-table")
    assert m.joints[1].qlim == (-30, 120)
    N = 200
    Q = np.zeros((N, 5))
    Q[:, 0], Q[:, 1] = np.radians(20), np.radians(np.linspace(60, -60, N))
    Q[:, 2], Q[:, 3], Q[:, 4] = np.linspace(-50, 50, N), 20, -30
    Ts = m.fkine_batch(Q)
    tilt = np.degrees(np.arccos(np.clip(-Ts[:, 2, 2], -1, 1)))   # from the C axis
    greedy = follow(m, Ts, task="tool-axis", plan="greedy")
    planned = follow(m, Ts, task="tool-axis")
    assert greedy.reached.all() and planned.reached.all()
    assert len(greedy.jumps) == 1 and tilt[greedy.jumps[0]] > 25
    assert len(planned.jumps) == 1 and tilt[planned.jumps[0]] < 2
    k = planned.jumps[0]
    assert abs(abs(planned.q[k, 0] - planned.q[k - 1, 0]) - np.pi) < 1e-6    # C by 180°
    assert abs(planned.q[k, 1] - planned.q[k - 1, 1]) < np.radians(2)          # A hardly


def test_events_of_joint_values():
    rot = np.array([True, True, False])
    threshold = np.array([0.5, 0.5, 10.0])
    q = np.zeros((6, 3))
    q[2:, 0] = 2 * np.pi                              # q1 unwinds a turn into pose 2
    q[4:, 1] = 1.0                                    # q2 reconfigures into pose 4
    q[5, 2] = 3.0
    margin = np.full((6, 3), 5.0)
    margin[3, 2] = 0.0                                # q3 at its limit at pose 3
    smin = np.array([1.0, 0.5, 0.2, 1e-5, 0.3, 0.6])
    q[3, 1] = 0.3                                     # fast but continuous into pose 3
    found = [(e.pose, e.kind, e.joints) for e in events(q, margin, smin, threshold, rot)]
    assert found == [(2, "rewind", (1,)), (3, "fast-swing", (2,)), (3, "limit", (3,)),
                     (3, "singular-crossing", ()), (4, "branch-change", (2,))]
    far = events(q, margin, np.ones(6), threshold, rot)   # away from singularities:
    assert "fast-swing" not in [e.kind for e in far]       # a fast move, no swing


def test_five_axis_spiral_rewinds_only_as_the_range_forces():
    """9.75 turns of C within ±360°: each stretch covers at most 720°, so
    ceil(3510 / 720) - 1 = 4 rewinds are forced; the greedy follower makes 9."""
    m = reconkin.load("five-axis-table-table")
    assert m.joints[0].qlim == (-360, 360)
    N = 800
    Q = np.zeros((N, 5))
    Q[:, 0], Q[:, 1] = np.radians(np.linspace(0, 9.75 * 360, N)), np.radians(30)
    Q[:, 2], Q[:, 3], Q[:, 4] = 40, 10, -30
    Ts = m.fkine_batch(Q)
    greedy = follow(m, Ts, task="tool-axis", plan="greedy")
    planned = follow(m, Ts, task="tool-axis")
    assert greedy.reached.all() and planned.reached.all()
    assert len(greedy.jumps) == 9
    rewinds = [e for e in planned.events if e.kind == "rewind"]
    assert len(planned.jumps) == 4 and [e.pose for e in rewinds] == planned.jumps
    assert all(e.joints == (1,) for e in rewinds)
    steps = np.diff(planned.q[:, 0])[np.array(planned.jumps) - 1]
    turns = np.round(steps / (2 * np.pi))
    assert (turns != 0).all() and (np.abs(steps - 2 * np.pi * turns) < np.radians(30)).all()


def test_a_branch_by_its_label(pa10):
    """--branch and branch= take the label of ikine_all: the path starts in that
    configuration; an unknown label is one line naming the ones there are."""
    _, m, Q, Ts = pa10
    first = m.ikine_all(Ts[0])
    for label in first.branch[:3]:
        r = follow(m, Ts[:10], branch=label)
        k = first.branch.index(label)
        assert np.allclose(r.q[0], first.q[k], atol=1e-6), label
    with pytest.raises(MachineError, match=r"branch 'XYZ': .* \(it has: .*RUN"):
        follow(m, Ts[:5], branch="XYZ")


def test_selection_starts_at_a_branch_label_where_a_structure_has_it(pa10):
    """``select --branch LABEL``: each structure starts at its first pose's solution of
    that label; one without it starts where its plan chooses, and says so."""
    from reconkin.ik.labels import labels
    from reconkin.select import evaluate
    g, m, Q, Ts = pa10
    first = m.ikine_all(Ts[0])
    for label in first.branch[:2]:
        e = evaluate(m, Ts[:20], branch=label)
        assert labels(m, e.path.q[:1])[0] == label and not e.skipped
    other = gkm.concrete_machine("T90.T90.T0.R-90.R90.R0", g)    # no shoulder, no "RUN"
    e = evaluate(other, other.fkine_batch(np.zeros((5, 6))), branch="RUN")
    assert e.skipped and e.skipped[0].startswith("branch 'RUN': the first pose has no")
