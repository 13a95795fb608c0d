"""The configuration catalogue: enumeration, analysis, storage, sweeps (local and Dask).

References: the structure count of the paper's Tables 1–2 (8 · 2·4·4·2·2·3 = 3072); the
PA10-6C determinants of the issue (det J11 = a2·(a3 s3 − d4 c3)·(a1 + a2 c2 + a3 c23 +
d4 s23), det J22 = ±s5 with θ offsets 0) and the CNC machine's (det J = ±sin q5), each up
to one sign shared by every point (the sign of a determinant is a convention); the core's
numeric Jacobian. Timing is not asserted here (bench/ measures it); the tests of
processes, kills and clusters are marked ``slow``.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import sympy as sp

from reconkin import MachineError, gkm
from reconkin.catalogue import (DEFAULT_TEMPLATE, TEMPLATES, Chain, GeometryTemplate,
                                analyse, count, family_of, jacobians, parse_code)
from reconkin.catalogue import structures
from reconkin.catalogue.analysis import cse_ops, frame_ops, generic_rank
from reconkin.catalogue.store import APPLICATION_ID, Catalogue, check_file
from reconkin.catalogue.sweep import build
from reconkin.catalogue.worker import Sandbox
from reconkin.cli import main

PA10 = "R-90.R0.R90.R-90.R90.R0"
CNC = "T90.T90.T0.R-90.R90.R0"


# --- enumeration ----------------------------------------------------------------

def test_cnc_r_gkm_has_3072_distinct_structures_from_gkm():
    codes = [s.code for s in structures()]
    assert len(codes) == len(set(codes)) == 8 * 2 * 4 * 4 * 2 * 2 * 3 == count()
    assert codes == [c.code for c in gkm.configurations()]      # one source of truth
    assert PA10 in codes and CNC in codes
    assert all(parse_code(c).code == c for c in codes[::97])


@pytest.mark.parametrize("n", [1, 2, 3])
def test_general_chains_are_8_to_the_n_distinct(n):
    codes = [s.code for s in structures(n=n)]
    assert len(codes) == len(set(codes)) == 8 ** n == count(n)
    assert all(t in {0, 90, -90, 180} for s in structures(n=n) for t in s.twists)


def test_filters_by_types_and_family():
    t_first = list(structures(types="T"))
    assert len(t_first) == 1536 and all(s.types[0] == "T" for s in t_first)
    cnc = list(structures(family="cnc"))
    assert len(cnc) == 384 and {s.types for s in cnc} == {"TTTRRR"}
    assert {family_of(s) for s in structures(types="RRR")} == {"robot"}
    assert list(structures(types="RRR", family="cnc")) == []
    assert len(list(structures(types=["RRR", "TTT"]))) == 768
    assert len(list(structures(types="?T?", n=3))) == 256


def test_codes_parse_normalise_and_refuse():
    assert Chain("RT", (90, -180)).code == "R90.T180"
    assert parse_code("R-90.R0.R-180.R-90.R90.R0").code == "R-90.R0.R180.R-90.R90.R0"
    for bad in ["X", "R90.R0", "R45.R0.R0.R90.R90.R0", "R90.R0.R0.T90.R90.R0", "R0"]:
        with pytest.raises(MachineError):
            parse_code(bad)
    with pytest.raises(MachineError, match="twist"):
        parse_code("R45", model="chain")
    with pytest.raises(MachineError, match="types"):
        list(structures(types="RX"))
    with pytest.raises(MachineError, match="family"):
        list(structures(family="robot", n=2))


# --- analysis of one structure ------------------------------------------------------

def _det_at(J, rng, points=4, values=None):
    """det of a symbolic 6x6 J at random values of its symbols: [(det, values by name)]."""
    syms = sorted(J.free_symbols, key=str)
    f = sp.lambdify(syms, J, "numpy")
    out = []
    for _ in range(points):
        vals = values or {s.name: rng.uniform(-2, 2) for s in syms}
        out.append((np.linalg.det(np.array(f(*[vals[s.name] for s in syms]), dtype=float)),
                    vals))
    assert len(out) == points >= 1
    return out


def _assert_one_sign(values, refs, rel=1e-9):
    """values = s · refs with one sign s = ±1 for every point (not |values| = |refs|)."""
    values, refs = np.asarray(values, dtype=float), np.asarray(refs, dtype=float)
    assert values.size >= 2 and values.shape == refs.shape
    k = np.abs(refs).argmax()
    sign = np.sign(values[k] / refs[k])
    np.testing.assert_allclose(values, sign * refs, rtol=rel, atol=rel * np.abs(refs).max())


def test_pa10_template_determinant_is_the_issues_calibration():
    Jv, Jn = jacobians(parse_code(PA10))
    rng = np.random.default_rng(1)
    dets, want = [], []
    for det, v in _det_at(Jv, rng, points=6):
        s3, c2, c3 = np.sin(v["q3"]), np.cos(v["q2"]), np.cos(v["q3"])
        s23, c23 = np.sin(v["q2"] + v["q3"]), np.cos(v["q2"] + v["q3"])
        det11 = v["a2"] * (v["a3"] * s3 - v["d4"] * c3) * (
            v["a1"] + v["a2"] * c2 + v["a3"] * c23 + v["d4"] * s23)
        dets.append(det)
        want.append(det11 * np.sin(v["q5"]))
        # Newton-Euler, end-effector frame: det diag(R, R) = 1, the same determinant
        (det_ne, _), = _det_at(Jn, rng, points=1, values=v)
        assert det_ne == pytest.approx(det, rel=1e-9, abs=1e-12)
    _assert_one_sign(dets, want)
    # every symbol of Table 1 but a4 = a5 = d5 = 0 (d1 only shifts the chain along z0)
    assert {s.name for s in Jv.free_symbols} == {
        "q1", "q2", "q3", "q4", "q5", "q6", "a1", "a2", "a3", "a6", "d2", "d3", "d4", "d6"}


def test_cnc_structure_determinant_is_plus_minus_sin_q5():
    # det [z0 z1 z2] = sin θ2 for α1 = α2 = 90°: with the paper's θ2 = 90°, det J = ±sin q5
    Jv, _ = jacobians(parse_code(CNC))
    points = _det_at(Jv, np.random.default_rng(2), points=6)
    _assert_one_sign([det for det, _ in points],
              [np.sin(v["theta2"]) * np.sin(v["q5"]) for _, v in points])


def test_analyse_records_rank_and_op_counts():
    r = analyse(parse_code(PA10))
    assert r["status"] == "ok" and r["generic_rank"] == 6 and r["family"] == "robot"
    Jv, Jn = jacobians(parse_code(PA10))
    assert r["ops_vector"] == cse_ops(Jv)[0] > 50
    assert r["ops_newton_euler"] == cse_ops(Jn)[0] > 50
    # the Jacobian in every DH frame k: counted like the base frame's, frame 0 is it,
    # an intermediate frame is cheaper (Khalil and Renaud), and the cheapest is named
    ops = r["ops_frames"]
    assert len(ops) == 7 and ops[0] == r["ops_vector"]
    # frame 0 derived by chain_from counts as the base-frame Jacobian of jacobians()
    for code in (PA10, "T90.T90.T0.R-90.R90.R0", "R90.T-90.R0.R90.R-90.R90"):
        assert frame_ops(parse_code(code))[0] == cse_ops(jacobians(parse_code(code))[0])[0]
    assert r["cheapest_frame"] == ops.index(min(ops)) and min(ops) < 0.7 * ops[0]
    # what is counted is the Jacobian in frame k: against the core's m.jacobian(q, frame=k)
    from reconkin.algebra import sympy_algebra
    from reconkin.catalogue.structures import structure_machine, template_links
    from reconkin.kinematics import jacobian_columns
    from reconkin.transforms import joint_symbols, joint_weights
    st = parse_code(PA10)
    values = {"d1": 0.3, "d3": 0.45, "d4": 0.05, "d6": 0.08, "a2": 0.1, "a3": 0.2}
    m = structure_machine(st, values)
    k = r["cheapest_frame"]
    cols, _ = jacobian_columns(template_links(st), joint_weights(m), sympy_algebra(),
                               "vector", frame=k)
    q = [0.3, -0.7, 1.1, 0.2, -1.3, 0.5]
    subs = {**{sp.Symbol(n, real=True): v for n, v in values.items()},
            **dict(zip(joint_symbols(6), q))}
    J = sp.Matrix(cols).T.subs(subs)
    J = np.array(J.subs({s: 0 for s in J.free_symbols}), dtype=float)   # the others: 0
    np.testing.assert_allclose(J, m.jacobian(q, frame=k), atol=1e-12)
    # the singularity module's conditions, as the issue's calibration (θ offsets 0)
    sing = r["singularity"]
    assert sing["complete"] and not sing["singular_everywhere"]
    assert sing["method"] == "wrist-decoupled" and set(r["classes"]) >= {"wrist", "elbow"}
    det = sp.sympify(sing["determinant"], locals={n: sp.Symbol(n, real=True) for n in
                                                   ("a1", "a2", "a3", "d4", "q2", "q3", "q5")})
    a1, a2, a3, d4, q2, q3, q5 = sorted(det.free_symbols, key=lambda x: "a1 a2 a3 d4 q2 q3 q5"
                                        .split().index(x.name))
    want = a2 * (a3 * sp.sin(q3) - d4 * sp.cos(q3)) * (
        a1 + a2 * sp.cos(q2) + a3 * sp.cos(q2 + q3) + d4 * sp.sin(q2 + q3)) * sp.sin(q5)
    f, g = (sp.lambdify([a1, a2, a3, d4, q2, q3, q5], e) for e in (det, want))
    X = np.random.default_rng(3).uniform(-2, 2, (6, 7))
    _assert_one_sign([f(*x) for x in X], [g(*x) for x in X])
    # parallel translations along z1 = z2: generic rank 5, det J identically zero
    r = analyse(parse_code("T90.T0.T0.R90.R90.R0"))
    assert r["generic_rank"] == 5 and r["singularity"]["singular_everywhere"]
    assert generic_rank(Chain("TT", (0, 0)), TEMPLATES["general"]) == 1
    assert generic_rank(Chain("RRRR", (0, 0, 0, 0)), TEMPLATES["general"]) == 3  # planar


def test_template_options():
    s = parse_code(PA10)
    off = GeometryTemplate(theta_offsets=True)
    Jv, _ = jacobians(s, off)
    assert {"theta4", "theta5"} <= {x.name for x in Jv.free_symbols}
    assert generic_rank(s, off) == 6
    Jg, _ = jacobians(s, TEMPLATES["general"])
    assert {"a4", "a5", "d5"} <= {x.name for x in Jg.free_symbols}
    with pytest.raises(MachineError, match="a4 does not exist"):
        jacobians(Chain("RR", (0, 0)), DEFAULT_TEMPLATE)
    with pytest.raises(MachineError):
        GeometryTemplate(zero=("b4",))
    assert GeometryTemplate.from_json(off.to_json()) == off


# --- storage ------------------------------------------------------------------------

def _record(code="R0", status="ok"):
    return {"code": code, "model": "chain", "n": 1, "types": "R", "twists": [0],
            "family": None, "status": status, "generic_rank": 1, "ops_vector": 1,
            "ops_newton_euler": 1, "ops_frames": [1, 1], "cheapest_frame": 0, "singularity": {"singular_everywhere": False,
                                                   "complete": True, "factors": []},
            "classes": [], "message": None, "wall_time": 0.1}


def test_foreign_files_are_refused_and_left_untouched(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_bytes(b"precious notes\n" * 20)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    before = {p: p.read_bytes() for p in (text, other)}
    for p in (text, other):
        with pytest.raises(MachineError, match="refusing"):
            Catalogue.open(p, create=True)
        with pytest.raises(MachineError):
            build(p, limit=1, workers=1, progress=False)
        assert main(["catalogue", "build", "--db", str(p), "--limit", "1"]) == 2
        assert main(["catalogue", "query", "--db", str(p)]) == 2
    assert {p: p.read_bytes() for p in (text, other)} == before
    with pytest.raises(MachineError, match="directory"):
        check_file(tmp_path, create=True)
    with pytest.raises(MachineError, match="no such catalogue"):
        Catalogue.open(tmp_path / "missing.sqlite", readonly=True)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file_is_refused(tmp_path):
    p = tmp_path / "locked.sqlite"
    p.write_bytes(b"x")
    p.chmod(0)
    with pytest.raises(MachineError, match="cannot read"):
        Catalogue.open(p, create=True)


def test_store_is_idempotent_and_checks_template(tmp_path):
    p = tmp_path / "c.sqlite"
    p.write_bytes(b"")                                     # an empty file may become one
    with Catalogue.open(p, create=True, model="chain") as cat:
        assert cat.insert([_record()], time_limit=1) == 1
        assert cat.insert([_record(status="timeout")], time_limit=1) == 0   # kept as is
        assert cat.get("R0")["status"] == "ok"
        assert cat.insert([_record(status="timeout")], time_limit=1, replace=True) == 1
        assert cat.counts() == {"timeout": 1}
    header = p.read_bytes()[:100]
    assert int.from_bytes(header[68:72], "big") == APPLICATION_ID
    with pytest.raises(MachineError, match="template"):
        Catalogue.open(p, create=True, model="chain", template=TEMPLATES["general"])
    with pytest.raises(MachineError, match="model"):
        Catalogue.open(p, create=True, model="cnc-r")
    with Catalogue.open(p, readonly=True) as cat:
        with pytest.raises(MachineError, match="read-only"):
            cat.insert([_record()], time_limit=1)


# --- sweeps -------------------------------------------------------------------------

def _rows(db):
    con = sqlite3.connect(db)
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        return con.execute("SELECT code, status, generic_rank, ops_vector, ops_newton_euler "
                           "FROM structures").fetchall()
    finally:
        con.close()


@pytest.mark.slow
def test_local_build_resumes_and_times_out_then_retries(tmp_path):
    db = tmp_path / "c.sqlite"
    s = build(db, types="TTT", limit=3, workers=2, time_limit=1e-6, progress=False)
    assert s.added == 3 and s.statuses == {"timeout": 3}
    s = build(db, types="TTT", limit=4, workers=2, progress=False)
    assert (s.present, s.added, s.statuses) == (3, 1, {"ok": 1})
    s = build(db, types="TTT", limit=4, workers=2, retry=["timeout"], progress=False)
    assert (s.present, s.added, s.statuses) == (1, 3, {"ok": 3})
    rows = _rows(db)
    want = [x.code for x in list(structures(types="TTT"))[:4]]
    assert sorted(r[0] for r in rows) == sorted(want)
    assert all(r[1] == "ok" and None not in r for r in rows)


@pytest.mark.slow
def test_sandbox_kills_a_worker_that_does_not_answer_and_goes_on():
    box = Sandbox(grace=0.3)
    box.start()
    try:
        task = {"code": PA10, "model": "cnc-r", "template": DEFAULT_TEMPLATE.to_json(),
                "time_limit": 0.3}
        os.kill(box.proc.pid, signal.SIGSTOP)        # the soft limit cannot fire
        rec = box.run(task)                          # returns: the stopped child was killed
        assert rec["status"] == "timeout" and "killed" in rec["message"]
        rec = box.run(dict(task, time_limit=60))      # a fresh child takes over
        assert rec["status"] == "ok" and rec["generic_rank"] == 6
    finally:
        box.close()


@pytest.mark.slow
def test_kill_9_mid_build_then_resume(tmp_path):
    db = tmp_path / "c.sqlite"
    cmd = [sys.executable, "-m", "reconkin", "catalogue", "build", "--db", str(db),
           "--types", "RRR", "--limit", "20", "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    n = 0
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            n = len(_rows(db)) if db.exists() else 0
        except sqlite3.OperationalError:          # locked or not created yet
            n = 0
        if n >= 1:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert 1 <= n < 20, "the build should have been killed mid-sweep"
    before = _rows(db)
    assert before and all(r[1] == "ok" and None not in r for r in before)  # no half rows
    out = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["present"] == len(before) and summary["added"] == 20 - len(before)
    rows = _rows(db)
    assert len(rows) == len({r[0] for r in rows}) == 20
    assert all(r[1] == "ok" for r in rows)


@pytest.mark.slow
def test_dask_local_cluster_survives_a_killed_worker(tmp_path):
    distributed = pytest.importorskip("distributed")
    db = tmp_path / "c.sqlite"
    codes = [s.code for s in list(structures(types="TT"))[:24]]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=50) as cluster, \
            distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        seen = {}

        def killer():
            try:
                t = time.monotonic() + 60
                while time.monotonic() < t:
                    try:
                        k = len(_rows(db)) if db.exists() else 0
                    except sqlite3.OperationalError:
                        k = 0
                    if k >= 1:
                        seen["rows"] = k
                        os.kill(pids[0], signal.SIGKILL)
                        return
                    time.sleep(0.05)
            except BaseException as exc:   # shown by the assertion below
                seen["error"] = repr(exc)

        th = threading.Thread(target=killer)
        th.start()
        s = build(db, types="TT", limit=24, dask=cluster.scheduler_address, progress=False,
                  batch_seconds=0.1)
        th.join()
    assert 1 <= seen.get("rows", 0) < 24, f"the worker should have died mid-sweep: {seen}"
    rows = _rows(db)
    assert sorted(r[0] for r in rows) == sorted(codes), s.to_json()
    assert len(rows) == len({r[0] for r in rows}) == 24
    con = sqlite3.connect(db)
    bad = con.execute("SELECT code, status, message FROM structures WHERE status != 'ok'"
                      ).fetchall()
    con.close()
    assert not bad
    assert s.executor.startswith("dask:")


@pytest.mark.slow
def test_scheduler_that_does_not_answer_is_a_clear_error(tmp_path):
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen()
    db = tmp_path / "c.sqlite"
    try:
        with pytest.raises(MachineError, match="no Dask scheduler answered within 2 s"):
            build(db, dask=f"tcp://127.0.0.1:{silent.getsockname()[1]}", connect_timeout=2,
                  progress=False)
    finally:
        silent.close()
    assert not db.exists()
    with pytest.raises(MachineError, match="--workers"):
        build(db, dask="tcp://127.0.0.1:1", workers=2, progress=False)


# --- command line -------------------------------------------------------------------

def test_cli_query_show_and_empty_results(tmp_path, capsys):
    db = str(tmp_path / "c.sqlite")
    assert main(["catalogue", "build", "--db", db, "--types", "RRR", "--limit", "2",
                 "--workers", "1", "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["catalogue", "query", "--db", db, "--family", "cnc", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"db": db, "count": 0, "structures": []}
    assert main(["catalogue", "query", "--db", db, "--types", "T"]) == 0
    out = capsys.readouterr()
    assert out.out == "" and "no structure matches" in out.err
    assert main(["catalogue", "query", "--db", db, "--types", "R?R", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["structures"]
    assert len(rows) == 2 and all(r["generic_rank"] is not None for r in rows)
    small = min(r["ops_vector"] for r in rows)
    assert main(["catalogue", "query", "--db", db, "--max-ops", str(small), "--json"]) == 0
    found = json.loads(capsys.readouterr().out)["structures"]
    assert found and all(r["ops_vector"] <= small for r in found)
    assert len(found) == sum(r["ops_vector"] <= small for r in rows)
    code = rows[0]["code"]
    assert main(["catalogue", "show", code, "--db", db]) == 0
    assert code in capsys.readouterr().out
    assert main(["catalogue", "show", code, "--db", db, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["code"] == code
    assert main(["catalogue", "show", PA10, "--db", db]) == 2      # valid, not built
    assert main(["catalogue", "show", "R1", "--db", db]) == 2       # malformed
    assert main(["catalogue", "query", "--db", db, "--singularity-class", "wrst"]) == 2
    assert "reconkin: error:" in capsys.readouterr().err


def test_cli_questions_by_singularity_class(tmp_path, capsys):
    db = str(tmp_path / "c.sqlite")
    # the PA10 structure (robot family) and the CNC machine's (cnc family)
    with Catalogue.open(db, create=True) as cat:
        cat.insert([analyse(parse_code(PA10)), analyse(parse_code(CNC))], time_limit=60)

    def codes(*argv):
        assert main(["catalogue", "query", "--db", db, "--json", *argv]) == 0
        return [r["code"] for r in json.loads(capsys.readouterr().out)["structures"]]

    assert codes("--singularity-class", "shoulder") == [PA10]
    assert codes("--singularity-class", "wrist") == sorted([PA10, CNC])
    assert codes("--types", "T", "--no-singularity-class", "shoulder") == [CNC]
    assert codes("--no-singularity-class", "wrist") == []
    with Catalogue.open(db, create=True) as cat:     # a structure singular everywhere
        cat.insert([analyse(parse_code("T90.T0.T0.R90.R90.R0"))], time_limit=60)
    assert codes("--types", "T", "--no-singularity-class", "shoulder") == sorted(
        [CNC, "T90.T0.T0.R90.R90.R0"])
    assert codes("--types", "T", "--full-rank") == [CNC]
    assert main(["catalogue", "query", "--db", db, "--types", "TTT"]) == 0
    assert "singular everywhere" in capsys.readouterr().out
    assert main(["catalogue", "show", PA10, "--db", db]) == 0
    out = capsys.readouterr().out
    assert "sin(q5) = 0" in out and "wrist" in out and "det J by wrist-decoupled" in out


def test_progress_bar_shows_rate_and_eta(capsys):
    from reconkin.support.progress import progress_bar
    with progress_bar(4, "work", enabled=True, unit="items") as bar:
        for _ in range(4):
            bar.advance()
            time.sleep(0.01)
    err = capsys.readouterr().err
    assert "4/4" in err and "ETA" in err and "/s" in err


@pytest.mark.slow
def test_dask_task_failures_are_submitted_again(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from reconkin.catalogue import cluster as dask_path, sweep
    real = dask_path.dask_task

    def flaky(task, grace):            # (tasks are pickled: count calls in files)
        with open(tmp_path / task["code"], "a") as f:
            f.write("x")
        if (tmp_path / task["code"]).read_text() == "x":
            raise OSError("simulated lost connection")
        return real(task, grace)

    monkeypatch.setattr(dask_path, "dask_task", flaky)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None, silence_logs=50) as cluster, \
            distributed.Client(cluster) as client:
        recs = list(dask_path.run_dask([sweep._task(s, DEFAULT_TEMPLATE, 60) for s in
                                        list(structures(types="TTT"))[:3]], client))
        assert sorted(r["status"] for r in recs) == ["ok"] * 3
        assert sorted((tmp_path / r["code"]).read_text() for r in recs) == ["xx"] * 3
        monkeypatch.setattr(dask_path, "dask_task", lambda task, grace: 1 / 0)
        (rec,) = dask_path.run_dask([sweep._task(parse_code(CNC), DEFAULT_TEMPLATE, 60)],
                                    client, resubmit=1)
        assert rec["status"] == "error" and "ZeroDivisionError" in rec["message"]
        assert "after 2 attempts" in rec["message"]


@pytest.mark.parametrize("argv, message", [
    (["build", "--connect-timeout", "2"], "--connect-timeout goes with --dask"),
    (["build", "--connect-timeout", "-1", "--dask", "127.0.0.1:1"],
     "--connect-timeout must be a positive number"),
    (["query", "--ops-method", "newton-euler"], "--ops-method goes with --max-ops"),
    (["query", "--limit", "-1"], "--limit must be 0 or more"),
    (["query", "--max-ops", "1.5"], "catalogue query: argument --max-ops: invalid int"),
])
def test_options_that_would_be_ignored_are_refused(tmp_path, capsys, argv, message):
    from reconkin.cli import main
    db = tmp_path / "cat.sqlite"
    status = main(["catalogue", argv[0], "--db", str(db), *argv[1:]])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1 and message in err
    assert not db.exists()
