"""Sweeps that always complete: a worker that dies, a structure that times out under
load, and a failure of the machine rather than of the structure, in ``reconkin
select`` and ``reconkin catalogue build`` (which share the sweep).

Checked: a structure whose worker dies is tried again in a fresh worker and gets its
real result, and one killed twice is stored as ``error``, the run exits 1 and
``--retry error`` evaluates it again; a timeout is tried again after all the other
structures with twice the limit (stored with it); an exception of the environment
(an OSError such as a library that cannot be loaded, MemoryError, ...) is never
stored, the run says so in one line and exits 1, and the next run evaluates the
structure; a worker killed while it starts is started again, and workers that never
start stop the run the same way (exit 1, nothing stored). Most tests run the sweep on
an in-process executor that wraps the real one, so that a failure happens exactly
where the test wants it; some kill real worker processes with SIGKILL.
"""

from __future__ import annotations

import importlib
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
from reconkin.catalogue import structures, worker
from reconkin.catalogue import sweep as catalogue_sweep
from reconkin.catalogue.worker import job_failure, run_task
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.frames import rotation_to_rpy
from reconkin.select import sweep
from reconkin.select import worker as select_worker

CODES = [s.code for s in list(structures(types="RRR", family="robot"))[:4]]
CNC_CODES = [s.code for s in list(structures(types="TTT", family="cnc"))[:2]]
SWEEP = importlib.import_module("reconkin.select.sweep")     # the module, not the function


def _path_csv(path, n=6):
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.6, 0.8, 1.4, 0.5, 1.1, 0.4], n)
    lines = ["x,y,z,roll,pitch,yaw"]
    for T in reconkin.load("pa10-6c").fkine_batch(Q):
        lines.append(",".join(repr(float(v)) for v in [*T[:3, 3],
                                                        *rotation_to_rpy(T[:3, :3])]))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


class Executor:
    """The local pool's stand-in: runs each task in this process (``run_task``, as a
    worker does), except that ``fail(task, attempt)`` may return a record instead.
    ``calls`` lists the (code, time limit) of every task, in order, per call."""

    def __init__(self, fail):
        self.fail = fail
        self.calls: list[list[tuple[str, float]]] = []
        self.seen: dict[str, int] = {}

    def __call__(self, tasks, workers, grace=5.0):
        self.calls.append([(t["code"], t["time_limit"]) for t in tasks])
        for t in tasks:
            attempt = self.seen[t["code"]] = self.seen.get(t["code"], 0) + 1
            rec = self.fail(t, attempt)
            yield rec if rec is not None else run_task(t)


def _died(task):
    rec = job_failure(task, "error", "the worker process vm:1 was killed by signal 9 "
                      "(SIGKILL) while analysing it", 0.5)
    rec["cause"] = "worker"
    return rec


def _select(capsys, tmp_path, *extra):
    status = main(["select", "--poses", _path_csv(tmp_path / "p.csv"), "--geometry",
                   "pa10-modules", "--types", "RRR", "--family", "robot", "--db",
                   str(tmp_path / "r.sqlite"), "--json", *extra])
    out, err = capsys.readouterr()
    return status, (json.loads(out) if out else None), err


def _rows(db):
    con = sqlite3.connect(db)
    try:
        return dict(con.execute("SELECT code, status FROM evaluations").fetchall())
    finally:
        con.close()


@pytest.fixture
def four(monkeypatch):
    """``select --types RRR --family robot`` takes only the first four structures."""
    monkeypatch.setattr(SWEEP, "selected_codes", lambda codes, types, family: list(CODES))


def _last_line(err, *words):
    line = err.strip().splitlines()[-1]
    assert "Traceback" not in err, err
    for w in words:
        assert w in line, line
    return line


# --- what is the environment's ---------------------------------------------------------

def _raising(exc):
    def evaluate(task):
        raise exc
    return evaluate


def _wrapped_load_error():
    try:
        raise OSError("rk_1.so: file too short")
    except OSError:
        raise MachineError("backend 'c': cannot load the kernel rk_1.so") from None


@pytest.mark.parametrize("exc, environment", [
    (OSError("rk_1.so: file too short"), True),
    (MemoryError(), True),
    (ImportError("cannot import name 'solver'"), True),
    (sqlite3.DatabaseError("file is not a database"), True),
    (reconkin.errors.InternalError("the kernel disagrees with the reference"), True),
    (reconkin.errors.BuildError("backend 'c': cc failed with status 1: no space"), True),
    (MachineError("the geometry has no module for joint 7"), False),
    (ZeroDivisionError("division by zero"), False),
])
def test_an_exception_is_the_structures_result_only_if_not_the_environments(
        monkeypatch, exc, environment):
    monkeypatch.setattr(select_worker, "evaluate_task", _raising(exc))
    rec = run_task({"job": "evaluate", "code": CODES[0], "time_limit": 60})
    assert rec["status"] == "error" and type(exc).__name__ in rec["message"]
    assert (rec.get("cause") == "environment") is environment


def test_a_machine_error_raised_from_a_failed_load_is_the_environments(monkeypatch):
    def evaluate(task):
        _wrapped_load_error()
    monkeypatch.setattr(select_worker, "evaluate_task", evaluate)
    rec = run_task({"job": "evaluate", "code": CODES[0], "time_limit": 60})
    assert rec["cause"] == "environment" and "cannot load the kernel" in rec["message"]


def test_the_machines_failure_is_never_stored_and_the_next_run_evaluates_it(
        monkeypatch, capsys, tmp_path, four):
    broken, real = CODES[1], select_worker.evaluate_task

    def evaluate(task):             # as a damaged library in the kernel cache does
        if task["code"] == broken and not repaired:
            raise OSError("/cache/rk_1.so: file too short")
        return real(task)

    repaired = False
    monkeypatch.setattr(select_worker, "evaluate_task", evaluate)
    run = Executor(lambda task, attempt: None)
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    status, out, err = _select(capsys, tmp_path)
    assert status == 1, err
    _last_line(err, "reconkin: 1 of the 4 selected structures are not evaluated: 1 not "
               "stored (the failure is this machine's, not the structure's: OSError: "
               "/cache/rk_1.so: file too short); run the same command again once the "
               "failure is mended to evaluate them again")
    assert run.seen[broken] == 2                              # tried twice
    assert broken not in _rows(tmp_path / "r.sqlite")         # nothing stored for it
    assert out["not_stored"] == {broken: "OSError: /cache/rk_1.so: file too short"}
    assert sorted(_rows(tmp_path / "r.sqlite").values()) == ["ok"] * 3
    repaired = True
    status, out, err = _select(capsys, tmp_path)
    assert status == 0, err
    assert (out["present"], out["added"], out["not_stored"]) == (3, 1, {})
    assert _rows(tmp_path / "r.sqlite") == {c: "ok" for c in CODES}
    assert run.calls[-1] == [(broken, 60.0)]


# --- a worker that dies -------------------------------------------------------------------

def test_a_worker_that_dies_is_tried_again_in_a_fresh_one(monkeypatch, capsys, tmp_path,
                                                          four):
    run = Executor(lambda t, attempt: _died(t) if t["code"] == CODES[2] and attempt == 1
                   else None)
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    status, out, err = _select(capsys, tmp_path)
    assert status == 0, err
    assert len(run.calls) == 2 and run.calls[1] == [(CODES[2], 60.0)]   # a second pool
    assert _rows(tmp_path / "r.sqlite") == {c: "ok" for c in CODES}
    assert out["retried"] == 1 and out["failed"] == []


def test_a_structure_killed_twice_is_stored_as_error_exit_1_and_retry_evaluates_it(
        monkeypatch, capsys, tmp_path, four):
    killed = CODES[3]
    run = Executor(lambda t, attempt: _died(t) if t["code"] == killed and attempt <= 2
                   else None)
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    status, out, err = _select(capsys, tmp_path)
    assert status == 1, err
    _last_line(err, "reconkin: 1 of the 4 selected structures are not evaluated: 1 stored "
               "as error; run the same command again with --retry error to evaluate them "
               "again")
    (failed,) = out["failed"]
    assert failed["code"] == killed and failed["message"].startswith(
        "tried twice, the second time in a fresh worker process: the worker process vm:1 "
        "was killed by signal 9 (SIGKILL)")
    assert _rows(tmp_path / "r.sqlite")[killed] == "error"
    status, out, err = _select(capsys, tmp_path)          # a plain rerun: kept, still 1
    assert status == 1 and out["added"] == 0 and out["unfinished"] == {"error": 1}
    status, out, err = _select(capsys, tmp_path, "--retry", "error")
    assert status == 0, err
    assert (out["present"], out["added"], out["unfinished"]) == (3, 1, {})
    assert _rows(tmp_path / "r.sqlite") == {c: "ok" for c in CODES}


def test_retry_without_db_is_refused(capsys, tmp_path):
    status = main(["select", "--poses", _path_csv(tmp_path / "p.csv"), "--geometry",
                   "pa10-modules", "--retry", "error"])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err == "reconkin: error: --retry goes with --db (without it, nothing is kept " \
                  "between runs)\n"


# --- timeouts ---------------------------------------------------------------------------

def _slow(code, limit):
    """A stand-in for load: ``code`` times out under a time limit up to ``limit``."""
    def fail(task, attempt):
        if task["code"] == code and task["time_limit"] <= limit:
            return job_failure(task, "timeout", f"exceeded the time limit of "
                               f"{task['time_limit']:g} s", task["time_limit"])
        return None
    return fail


def test_a_timeout_is_tried_again_at_the_end_with_a_longer_limit(monkeypatch, tmp_path):
    run = Executor(_slow(CODES[0], 30.0))
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    r = sweep("pa10-modules", reconkin.load("pa10-6c").fkine_batch(np.zeros((3, 6))),
              "pose", CODES, workers=1, db=tmp_path / "r.sqlite", time_limit=30.0,
              progress=False)
    first, second = run.calls
    assert sorted(first) == sorted((c, 30.0) for c in CODES)
    assert second == [(CODES[0], 60.0)]          # after all the others, twice the limit
    assert r.failed == [] and r.summary.statuses == {"ok": 4} and r.summary.retried == 1


def _catalogue_rows(db):
    con = sqlite3.connect(db)
    try:
        return {r[0]: r[1:] for r in con.execute(
            "SELECT code, status, time_limit, message FROM structures")}
    finally:
        con.close()


def test_a_catalogue_timeout_is_tried_again_and_stored_with_its_limit(monkeypatch, capsys,
                                                                      tmp_path):
    db, slow = tmp_path / "c.sqlite", CNC_CODES[1]
    argv = ["catalogue", "build", "--db", str(db), "--types", "TTT", "--family", "cnc",
            "--limit", "2", "--workers", "1", "--no-progress"]
    run = Executor(_slow(slow, 1e9))                  # times out whatever the limit
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    assert main(argv) == 1
    out, err = capsys.readouterr()
    assert run.calls[1] == [(slow, 120.0)] and "; 1 tried twice" in out
    _last_line(err, "1 of the 2 selected structures are not analysed: 1 stored as "
               "timeout", "--retry timeout")
    rows = _catalogue_rows(db)
    assert rows[CNC_CODES[0]][:2] == ("ok", 60.0)
    assert rows[slow][:2] == ("timeout", 120.0) and rows[slow][2].startswith(
        "tried twice, the second time with 2 times the time limit: exceeded the time "
        "limit of 120 s")
    run = Executor(_slow(slow, 60.0))                 # a passing load: fine at 120 s
    monkeypatch.setattr(catalogue_sweep, "run_local", run)
    assert main([*argv, "--retry", "timeout", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["added"], summary["statuses"], summary["retried"]) == (1, {"ok": 1}, 1)
    assert _catalogue_rows(db)[slow] == ("ok", 120.0, None)


# --- a real worker killed ----------------------------------------------------------------

_SWEEP = """
import json, sys
import numpy as np
from reconkin.frames import pose_from_xyzrpy
from reconkin.select import sweep
y = np.linspace(-1400, 1400, 2000)           # each structure busy for a while
line = pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)
r = sweep("pa10-modules", line, "position", json.loads(sys.argv[2]), workers=2,
          db=sys.argv[1], progress=False)
print(json.dumps(r.summary.to_json()))
"""


def _children(pid):
    out = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{task}/children") as f:
                out += [int(p) for p in f.read().split()]
        except OSError:
            pass
    return out


def _state(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return ""


@pytest.mark.slow
@pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="needs Linux /proc")
def test_kill_9_of_a_busy_worker_is_retried_and_every_structure_gets_its_result(tmp_path):
    db = tmp_path / "r.sqlite"
    codes = [s.code for s in list(structures(types="RRR", family="robot"))[:8]]
    proc = subprocess.Popen([sys.executable, "-c", _SWEEP, str(db), json.dumps(codes)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.monotonic() + 120
    try:
        while killed is None and time.monotonic() < deadline and proc.poll() is None:
            if db.exists() and _safe_count(db) >= 1:        # both workers are ready
                busy = [p for p in _children(proc.pid) if _state(p) == "R"]
                if busy:
                    killed = busy[0]
                    os.kill(killed, signal.SIGKILL)          # as the OOM killer does
            time.sleep(0.01)
        out, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert killed is not None, "no worker was caught evaluating"
    assert proc.returncode == 0, err
    summary = json.loads(out)
    assert summary["retried"] == 1 and summary["statuses"] == {"ok": 8}
    con = sqlite3.connect(db)
    try:
        rows = con.execute("SELECT status, worker FROM evaluations").fetchall()
    finally:
        con.close()
    assert sorted(s for s, _ in rows) == ["ok"] * 8


def _safe_count(db):
    try:
        return len(_rows(db))
    except sqlite3.Error:
        return 0


# --- a worker that dies while it starts ----------------------------------------------------

_DIES_AT_START = """
import os, sys
for k in range(int(os.environ["RK_TEST_DEATHS"])):   # the first N children to start die
    try:
        os.close(os.open(os.path.join(os.environ["RK_TEST_DIR"], f"start-{k}"),
                         os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        continue
    os.kill(os.getpid(), 9)                  # as kill -9 of a worker while it starts
""" + worker._CHILD


def _deaths_at_start(monkeypatch, tmp_path, n):
    """The first ``n`` worker processes to start are killed (SIGKILL) before they are
    ready; the start-* files count them."""
    folder = tmp_path / "starts"
    folder.mkdir()
    monkeypatch.setattr(worker, "_CHILD", _DIES_AT_START)
    monkeypatch.setenv("RK_TEST_DIR", str(folder))
    monkeypatch.setenv("RK_TEST_DEATHS", str(n))
    return folder


@pytest.mark.parametrize("deaths", [1, 3])
def test_a_worker_killed_while_it_starts_is_started_again(monkeypatch, capsys, tmp_path,
                                                           four, deaths):
    folder = _deaths_at_start(monkeypatch, tmp_path, deaths)
    status, out, err = _select(capsys, tmp_path, "--workers", "2")
    assert status == 0, err
    assert len(list(folder.iterdir())) == deaths            # they did die
    assert _rows(tmp_path / "r.sqlite") == {c: "ok" for c in CODES}
    assert (out["added"], out["not_stored"], out["failed"]) == (4, {}, [])


def test_workers_that_never_start_stop_the_run_with_exit_1_and_nothing_stored(
        monkeypatch, capsys, tmp_path, four):
    folder = _deaths_at_start(monkeypatch, tmp_path, 10 ** 6)     # every start
    status, out, err = _select(capsys, tmp_path, "--workers", "2")
    assert status == 1, err
    assert "error:" not in err                    # not bad input (exit 2): one line
    _last_line(err, "reconkin: 4 of the 4 selected structures are not evaluated: 4 not "
               "stored (the failure is this machine's, not the structure's: no worker "
               "process started (2 tries each): catalogue worker did not start (was killed "
               "by signal 9 (SIGKILL))); run the same command again once the failure is "
               "mended to evaluate them again")
    # two pools (the second one: "once more" at the end), each two workers tried twice
    assert len(list(folder.iterdir())) == 8
    assert out["added"] == 0 and sorted(out["not_stored"]) == sorted(CODES)
    assert _rows(tmp_path / "r.sqlite") == {}                 # nothing stored as error
    monkeypatch.setenv("RK_TEST_DEATHS", "0")                # mended: a rerun does all
    status, out, err = _select(capsys, tmp_path, "--workers", "2")
    assert status == 0, err
    assert (out["present"], out["added"], out["not_stored"]) == (0, 4, {})
    assert _rows(tmp_path / "r.sqlite") == {c: "ok" for c in CODES}


def test_a_catalogue_build_whose_workers_never_start_exits_1(monkeypatch, capsys, tmp_path):
    _deaths_at_start(monkeypatch, tmp_path, 10 ** 6)
    db = tmp_path / "c.sqlite"
    assert main(["catalogue", "build", "--db", str(db), "--types", "TTT", "--family", "cnc",
                 "--limit", "2", "--workers", "1", "--no-progress"]) == 1
    out, err = capsys.readouterr()
    _last_line(err, "reconkin: 2 of the 2 selected structures are not analysed: 2 not "
               "stored", "catalogue worker did not start (was killed by signal 9",
               "run the build again once the failure is mended")
    assert _catalogue_rows(db) == {}
    assert "0 added in" in out and "nothing to do" not in out, out
