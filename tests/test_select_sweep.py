"""The sweep: ``reconkin select`` and ``reconkin.select.sweep`` on worker processes.

Checked: the PA10-6C's structure is feasible on a path made by the PA10-6C's forward
kinematics; a long line out of any rotational arm's reach is feasible only for
structures with translational axes; every structure reported feasible reproduces
every pose by ``m.fkine`` of its reported joint values, pose by pose (apart from the
solver and its batch routines); an interrupted sweep (Ctrl-C, kill -9) resumes and
stores each structure once, with the result of an uninterrupted run; a database of
another task or geometry is refused and left as it was; bad input is one line.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

import reconkin
from reconkin import gkm
from reconkin.catalogue import structures
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.frames import pose_from_xyzrpy, rotation_to_rpy
from reconkin.select import SweepInterrupted, sweep

PA10 = "R-90.R0.R90.R-90.R90.R0"
GANTRY = "T90.T90.T0.R-90.R90.R0"


@pytest.fixture(scope="module")
def geometry():
    return gkm.load_geometry("pa10-modules")


def _pa10_path(n=12):
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.6, 0.8, 1.4, 0.5, 1.1, 0.4], n)
    return reconkin.load("pa10-6c").fkine_batch(Q)


def _line(n=29):
    """2.8 m along y; its ends are ~1.5 m from the PA10's shoulder (reach 1 m)."""
    y = np.linspace(-1400, 1400, n)
    return pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)


def _write_csv(path, poses, task="pose"):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow({"pose": ["x", "y", "z", "roll", "pitch", "yaw"],
                    "position": ["x", "y", "z"]}[task])
        for T in poses:
            extra = list(rotation_to_rpy(T[:3, :3])) if task == "pose" else []
            w.writerow([repr(float(v)) for v in [*T[:3, 3], *extra]])
    return str(path)


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def _assert_one_line(err, *words):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], err


def _assert_reproduces(geometry, code, q, poses, task):
    """FK of each reported joint vector, one pose at a time (``m.fkine``)."""
    m = gkm.concrete_machine(code, geometry)
    assert q.shape == (len(poses), 6)
    for qk, T in zip(q, poses):
        F = m.fkine(qk)
        assert np.abs(F[:3, 3] - T[:3, 3]).max() < 1e-3, code          # mm
        if task == "pose":
            assert np.abs(F[:3, :3] - T[:3, :3]).max() < 1e-6, code
        for j, v in zip(m.joints, qk):
            if j.qlim is not None:
                assert j.qlim[0] - 1e-9 <= v <= j.qlim[1] + 1e-9, code


def _rows(db):
    con = sqlite3.connect(db)
    try:
        return con.execute("SELECT code FROM evaluations").fetchall()
    finally:
        con.close()


# --- the command, end to end ----------------------------------------------------------

@pytest.fixture(scope="module")
def pa10_run(tmp_path_factory, geometry):
    tmp = tmp_path_factory.mktemp("select")
    poses = _pa10_path()
    path = _write_csv(tmp / "pa10.csv", poses)
    db, png = tmp / "r.sqlite", tmp / "ranking.png"
    status = main(["select", "--poses", path, "--geometry", "pa10-modules", "--types",
                   "RRR", "--family", "robot", "--workers", "2", "--db", str(db),
                   "--json", "-o", str(png)])
    return status, tmp, path, db, png, poses


def test_cli_json_pa10_path_feasible_for_pa10(pa10_run, capsys, geometry):
    status, tmp, path, db, png, poses = pa10_run
    assert status == 0
    status, out, err = run(capsys, "select", "--poses", path, "--geometry",
                           "pa10-modules", "--types", "RRR", "--family", "robot",
                           "--db", db, "--json", "--top", "400")
    assert status == 0, err
    doc = json.loads(out)
    n = len(list(structures(types="RRR", family="robot")))
    assert doc["task"] == "pose" and doc["selected"] == n == doc["evaluated"]
    assert doc["present"] == n and doc["added"] == 0          # all from the database
    by_code = {e["code"]: e for e in doc["structures"]}
    assert len(by_code) == n and by_code[PA10]["feasible"]
    assert doc["feasible"] == sum(e["feasible"] for e in doc["structures"]) > 0
    ranked = [r["code"] for r in doc["ranking"]]
    assert PA10 in ranked and len(ranked) == doc["feasible"]
    for r in doc["ranking"]:                       # every feasible one, independently
        _assert_reproduces(geometry, r["code"], np.array(r["q"]), poses, "pose")
    assert png.stat().st_size > 0 and png.read_bytes()[:4] == b"\x89PNG"


def test_cli_table(pa10_run, capsys):
    _, tmp, path, db, _, _ = pa10_run
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRR", "--family", "robot", "--db", db, "--top", "3",
                           "-o", tmp / "r.svg")
    assert status == 0
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["rank", "code", "types"] and len(lines) == 4
    assert "384 evaluated" in err and "feasible" in err
    assert (tmp / "r.svg").read_text().lstrip().startswith("<?xml")


def _json(capsys, pa10_run, *extra):
    _, _, path, db, _, _ = pa10_run
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRR", "--family", "robot", "--db", db, "--json",
                           "--top", "400", *extra)
    assert status == 0, err
    return json.loads(out)


def _close(a, b, rtol=1e-6):
    finite = np.isfinite(a) and np.isfinite(b)
    return a == b or (finite and abs(a - b) <= rtol * max(abs(a), abs(b)))


def test_cli_rank_by_orders_ranks_and_marks_the_front(pa10_run, capsys):
    default = _json(capsys, pa10_run)
    doc = _json(capsys, pa10_run, "--rank-by", "manipulability,range-use")
    assert default["rank_by"] == ["reach", "condition", "travel", "jumps"]
    assert doc["rank_by"] == ["manipulability", "range-use"]
    rows = doc["structures"]
    assert [r["code"] for r in rows] != [r["code"] for r in default["structures"]]
    inf = float("inf")                          # null in the JSON: no pose reached
    cost = lambda r: (inf if r["min_manipulability"] is None else -r["min_manipulability"],
                      inf if r["range_use"] is None else r["range_use"])
    feasible = [r for r in rows if r["feasible"]]
    assert rows[:len(feasible)] == feasible                      # feasible first
    assert len({round(r["min_manipulability"], 4) for r in feasible}) > 1
    for a, b in zip(feasible, feasible[1:]):                     # independently
        ca, cb = cost(a), cost(b)
        if _close(ca[0], cb[0]) and _close(ca[1], cb[1]):
            assert b["rank"] == a["rank"] and a["tie"] and b["tie"] and a["code"] < b["code"]
        else:
            assert b["rank"] == feasible.index(b) + 1
            assert ca[0] < cb[0] or (_close(ca[0], cb[0]) and ca[1] < cb[1])
    assert any(r["tie"] for r in feasible)      # mirror structures tie
    costs = [cost(r) for r in rows]
    for r, c in zip(rows, costs):               # the front over the chosen criteria
        dominated = any(all(x <= y or _close(x, y) for x, y in zip(o, c)) and
                        not all(_close(x, y) for x, y in zip(o, c)) for o in costs)
        assert r["pareto"] == (not dominated), r["code"]
    top = doc["ranking"]
    assert [(t["code"], t["rank"], t["tie"], t["pareto"]) for t in top] == \
        [(r["code"], r["rank"], r["tie"], r["pareto"]) for r in feasible]


def test_cli_table_with_rank_by(pa10_run, capsys):
    _, _, path, db, _, _ = pa10_run
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRR", "--family", "robot", "--db", db, "--top", "4",
                           "--rank-by", "range-use,size")
    assert status == 0
    lines = out.splitlines()
    assert lines[0].split()[-5:] == ["jumps", "range", "use", "size", "pareto"]
    doc = _json(capsys, pa10_run, "--rank-by", "range-use,size")
    best = [r for r in doc["structures"] if r["feasible"]][:4]
    assert [l.split()[1] for l in lines[1:]] == [r["code"] for r in best]
    assert [l.split()[0] for l in lines[1:]] == [str(r["rank"]) for r in best]
    assert "Pareto front over range-use, size" in err


def test_cli_json_events_counted_from_one(pa10_run, capsys):
    _, _, _, db, _, poses = pa10_run
    doc = _json(capsys, pa10_run)
    assert doc["pose_base"] == 1
    con = sqlite3.connect(db)
    try:                          # what the workers stored: the library's 0-based events
        stored = {c: json.loads(t) for c, t in
                  con.execute("SELECT code, summary FROM evaluations")}
    finally:
        con.close()
    with_events = [r for r in doc["structures"] if r["events"]]
    assert with_events and all(r["pose_base"] == 1 for r in doc["structures"])
    for r in doc["structures"]:
        s = stored[r["code"]]
        assert s["pose_base"] == 0
        assert r["events"] == [dict(v, pose=v["pose"] + 1) for v in s["events"]]
        assert r["jumps"] == [j + 1 for j in s["jumps"]]
        assert all(1 <= v["pose"] <= len(poses) for v in r["events"])
    kinds = {v["kind"] for r in with_events for v in r["events"]}
    assert "branch-change" in kinds


def test_bad_rank_by_names_the_criterion(capsys, tmp_path):
    path = _write_csv(tmp_path / "p.csv", _pa10_path(3))
    before = sorted(os.listdir(tmp_path))
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "TTT", "--rank-by", "reach,speed", "--db",
                           tmp_path / "r.sqlite", "-o", tmp_path / "r.png", "--json")
    assert status == 2 and out == ""
    _assert_one_line(err, "--rank-by", "'speed'", "reach, condition, travel, jumps, "
                     "range-use, size, manipulability")
    assert sorted(os.listdir(tmp_path)) == before


def test_db_of_the_previous_schema_is_refused(capsys, tmp_path):
    poses = _pa10_path(3)
    path = _write_csv(tmp_path / "p.csv", poses)
    db = tmp_path / "old.sqlite"
    sweep("pa10-modules", poses, "pose", [PA10], workers=1, db=db, progress=False)
    con = sqlite3.connect(db)
    con.execute("PRAGMA user_version = 1")
    con.commit()
    con.close()
    before = _digest(db)
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRR", "--db", db)
    assert status == 2 and out == ""
    _assert_one_line(err, str(db), "schema version 1", "version 2")
    assert _digest(db) == before


def test_line_out_of_reach_feasible_only_with_translational_axes(geometry):
    codes = [s.code for block in ("RRR", "TTT", "RTT", "TRR")
             for s in list(structures(types=block))[:6]] + [PA10, GANTRY]
    r = sweep(geometry, _line(), "position", codes, workers=2, progress=False)
    assert r.evaluated == len(codes)
    feasible = [e["code"] for e in r.ranking if e["feasible"]]
    assert GANTRY in feasible and not any(e["feasible"] for e in r.ranking
                                if "T" not in gkm.Configuration.from_code(e["code"]).types)
    assert set(r.q) == set(feasible)
    for code in feasible:
        _assert_reproduces(geometry, code, r.q[code], _line(), "position")


# --- resume -----------------------------------------------------------------------------

CODES = [s.code for s in list(structures(types="RRR", family="robot"))[:24]]


def test_interrupted_sweep_resumes_each_structure_once(tmp_path, geometry):
    poses, db = _pa10_path(), tmp_path / "r.sqlite"
    calls = []

    def interrupt(rows):
        calls.append(rows)
        if len(calls) == 3:
            raise KeyboardInterrupt

    with pytest.raises(SweepInterrupted) as info:
        sweep(geometry, poses, "pose", CODES, workers=2, db=db, progress=False,
              batch_seconds=0.0, before_commit=interrupt)
    stored = len(_rows(db))
    assert 0 < stored < len(CODES) and info.value.stored == stored
    assert "run the same command again to resume" in info.value.message
    again = sweep(geometry, poses, "pose", CODES, workers=2, db=db, progress=False)
    assert again.summary.present == stored and again.summary.added == len(CODES) - stored
    codes = [c for (c,) in _rows(db)]
    assert sorted(codes) == sorted(CODES)                           # each once
    fresh = sweep(geometry, poses, "pose", CODES, workers=1, progress=False)
    assert _figures(again) == _figures(fresh)
    for code, q in fresh.q.items():
        np.testing.assert_allclose(again.q[code], q, atol=1e-9)


def _figures(r):
    keys = ("code", "feasible", "pareto", "reached", "reach_fraction", "worst_condition",
            "median_condition", "travel", "jumps")
    return [tuple(np.round(e[k], 6) if isinstance(e[k], float) else e[k] for k in keys)
            for e in r.ranking]


@pytest.mark.slow
def test_kill_9_mid_sweep_then_rerun_finishes(tmp_path):
    path = _write_csv(tmp_path / "p.csv", _pa10_path(40))
    db = tmp_path / "r.sqlite"
    argv = [sys.executable, "-m", "reconkin", "select", "--poses", path, "--geometry",
            "pa10-modules", "--types", "RRR", "--family", "robot", "--workers", "2",
            "--db", str(db)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if db.exists() and db.stat().st_size > 0 and len(_safe_rows(db)) >= 20:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = len(_safe_rows(db))
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    codes = [c for (c,) in _rows(db)]
    n = len(list(structures(types="RRR", family="robot")))
    assert len(codes) == len(set(codes)) == n and 0 < partial < n


def _safe_rows(db):
    try:
        return _rows(db)
    except sqlite3.Error:
        return []


# --- refusals ---------------------------------------------------------------------------

def _digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def test_db_of_another_task_or_geometry_is_refused(pa10_run, capsys, tmp_path, geometry):
    _, tmp, path, db, _, poses = pa10_run
    before = _digest(db)
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--task", "position", "--types", "RRR", "--db", db)
    assert status == 2 and out == ""
    _assert_one_line(err, str(db), "task 'pose', not 'position'")
    other = tmp_path / "g.toml"
    g = dataclasses.replace(geometry, name="longer")
    gkm.save_geometry(g, other)
    text = other.read_text().replace("a = 450", "a = 460", 1)
    assert text != other.read_text()
    other.write_text(text)
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", other,
                           "--types", "RRR", "--db", db)
    assert status == 2
    _assert_one_line(err, str(db), "another geometry")
    status, _, err = run(capsys, "select", "--poses", _write_csv(tmp_path / "o.csv",
                         poses[:5]), "--geometry", "pa10-modules", "--types", "RRR",
                         "--db", db)
    assert status == 2
    _assert_one_line(err, "path")
    assert _digest(db) == before


def test_filters_matching_nothing(capsys, tmp_path):
    path = _write_csv(tmp_path / "p.csv", _pa10_path(3))
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRRT")
    assert status == 0 and out == ""
    _assert_one_line(err, "no structure matches")
    status, out, err = run(capsys, "select", "--poses", path, "--geometry", "pa10-modules",
                           "--types", "RRRT", "--json")
    assert status == 0 and json.loads(out)["structures"] == []


@pytest.mark.parametrize("case", ["missing-csv", "bad-header", "odd-name", "no-geometry",
                                  "bad-geometry", "pose-from-xyz", "top", "foreign-db",
                                  "damaged-db", "plot-suffix", "db-is-input", "types",
                                  "workers", "rank-by"])
def test_bad_input_is_one_line_exit_2(case, capsys, tmp_path):
    csv_path = _write_csv(tmp_path / "p.csv", _pa10_path(3))
    xyz = _write_csv(tmp_path / "x.csv", _pa10_path(3), "position")
    argv = ["select", "--poses", csv_path, "--geometry", "pa10-modules", "--types", "TTT"]
    if case == "missing-csv":
        argv[2] = str(tmp_path / "nope.csv")
    elif case == "bad-header":
        (tmp_path / "h.csv").write_text("a,b,c\n1,2,3\n")
        argv[2] = str(tmp_path / "h.csv")
    elif case == "odd-name":
        argv[2] = str(tmp_path / 'we"ird\nname.csv')
    elif case == "no-geometry":
        argv[4] = str(tmp_path / "nope.toml")
    elif case == "bad-geometry":
        (tmp_path / "g.toml").write_text("length_unit = 'mm'\n[[joints]]\ntheta = 0\n")
        argv[4] = str(tmp_path / "g.toml")
    elif case == "pose-from-xyz":
        argv[2] = xyz
        argv += ["--task", "pose"]
    elif case == "top":
        argv += ["--top", "0"]
    elif case == "foreign-db":
        (tmp_path / "f.sqlite").write_text("hello")
        argv += ["--db", str(tmp_path / "f.sqlite")]
    elif case == "damaged-db":
        db = tmp_path / "d.sqlite"
        sweep("pa10-modules", _pa10_path(3), "pose", [PA10], workers=1, db=db,
              progress=False)
        data = bytearray(db.read_bytes())
        data[4096:8192] = b"\xff" * 4096
        db.write_bytes(bytes(data))
        argv += ["--db", str(db)]
    elif case == "plot-suffix":
        argv += ["-o", str(tmp_path / "plot.txt")]
    elif case == "db-is-input":
        argv += ["--db", csv_path]
    elif case == "types":
        argv[-1] = "TXT"
    elif case == "workers":
        argv += ["--workers", "0"]
    elif case == "rank-by":
        argv += ["--rank-by", "size,", "--db", str(tmp_path / "r.sqlite")]
    before = sorted(os.listdir(tmp_path))
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == "", err
    _assert_one_line(err, "reconkin: error:")
    assert "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == before                   # nothing half-written


def test_library_refuses_bad_options(geometry):
    with pytest.raises(MachineError, match="q0"):
        sweep(geometry, _pa10_path(3), "pose", [PA10], workers=1, progress=False,
              q0=object())
