"""Catalogue files from strangers: damaged, special or unwritable files, interrupted and
failing builds, extreme options, strict JSON.

Every refusal is one line on stderr (``reconkin: error: ...``), exit status 2, no
traceback, and no file but the stated output changes. Nothing here runs a full build:
refusals happen before any analysis, and the builds that run take one or a few of the
cheapest structures (translational first joints).
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import sqlite3
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reconkin import MachineError
from reconkin.catalogue import analyse, parse_code, structures
from reconkin.catalogue.store import APPLICATION_ID, SCHEMA_VERSION, Catalogue
from reconkin.catalogue.worker import Sandbox, failure_record
from reconkin.cli import main
from reconkin.support.progress import RateEstimate, progress_bar

CNC = "T90.T90.T0.R-90.R90.R0"
FLAT = "T90.T0.T0.R90.R90.R0"          # singular everywhere, analysed in ~0.1 s
PA10 = "R-90.R0.R90.R-90.R90.R0"
BUILD = ["--types", "TTT", "--family", "cnc", "--limit", "1", "--workers", "1",
         "--no-progress"]


# --- helpers ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def good_db(tmp_path_factory) -> bytes:
    """The bytes of a small valid catalogue: two analysed rows and a timeout row."""
    path = tmp_path_factory.mktemp("good") / "c.sqlite"
    timeout = failure_record({"code": "T90.T90.T90.R90.R90.R0", "model": "cnc-r"},
                             "timeout", "exceeded the time limit of 60 s", 60.5)
    with Catalogue.open(path, create=True) as cat:
        cat.insert([analyse(parse_code(FLAT)), analyse(parse_code(CNC)), timeout],
                   time_limit=60)
    return path.read_bytes()


def _snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: kind, mode and content (files)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        st = os.lstat(p)
        content = p.read_bytes() if stat.S_ISREG(st.st_mode) else None
        out[str(p.relative_to(folder))] = (stat.S_IFMT(st.st_mode), st.st_mode & 0o7777,
                                           content)
    return out


def _cli(capsys, *argv) -> tuple[int, str, str]:
    status = main(["catalogue", *map(str, argv)])
    out, err = capsys.readouterr()
    return status, out, err


def _one_line(err: str, *words: str) -> None:
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err, err
    for w in words:
        assert w in err, err


def _assert_refused(capsys, folder: Path, argv_list, *words) -> None:
    """Each command line of ``argv_list``: exit 2, one line, ``folder`` unchanged."""
    before = _snapshot(folder)
    for argv in argv_list:
        status, out, err = _cli(capsys, *argv)
        assert status == 2, (argv, out, err)
        assert out == "", (argv, out)
        _one_line(err, "reconkin: error:", *words)
        assert _snapshot(folder) == before, argv


def _three(db: Path) -> list[list]:
    """query, show and build on ``db``."""
    return [["query", "--db", db], ["query", "--db", db, "--json"],
            ["show", CNC, "--db", db], ["build", "--db", db, *BUILD]]


@contextlib.contextmanager
def _read_only(*paths: Path):
    """Make files or folders unwritable, also for root (chattr +i); skip if impossible."""
    done = []
    try:
        for p in paths:
            if os.geteuid() == 0:
                r = subprocess.run(["chattr", "+i", str(p)], capture_output=True)
                if r.returncode != 0:
                    pytest.skip(f"cannot make {p} read-only as root: {r.stderr!r}")
                done.append(("chattr", p))
            else:
                mode = stat.S_IMODE(os.stat(p).st_mode)
                os.chmod(p, mode & ~0o222)
                done.append((mode, p))
        yield
    finally:
        for how, p in reversed(done):
            if how == "chattr":
                subprocess.run(["chattr", "-i", str(p)], check=True)
            else:
                os.chmod(p, how)


# --- damaged and special files --------------------------------------------------------

def _truncated(db: Path) -> None:
    data = db.read_bytes()
    db.write_bytes(data[:len(data) // 2])


def _corrupted(db: Path) -> None:
    data = bytearray(db.read_bytes())
    page = 4096
    for k in range(page, len(data), page):       # the first bytes of every page but 1
        data[k:k + 16] = b"\xab" * 16
    db.write_bytes(bytes(data))


def _no_tables(db: Path) -> None:
    db.unlink()
    con = sqlite3.connect(db)
    con.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    con.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
    con.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
    con.execute("INSERT INTO meta VALUES ('format', 'reconkin-catalogue')")
    con.commit()
    con.close()


def _header_only(db: Path) -> None:
    db.unlink()
    con = sqlite3.connect(db)
    con.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    con.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
    con.commit()
    con.close()


def _garbage_journal(db: Path) -> None:
    Path(f"{db}-journal").write_bytes(b"these are my notes, not a journal\n" * 40)


def _bad_row(db: Path) -> None:
    con = sqlite3.connect(db)
    con.execute("UPDATE structures SET twists = 'not json', wall_time = 'slow'")
    con.commit()
    con.close()


@pytest.mark.parametrize("damage, words", [
    (_truncated, ["damaged"]),
    (_corrupted, ["damaged"]),
    (_no_tables, ["no table 'structures'"]),
    (_header_only, ["no table 'meta'"]),
    (_garbage_journal, ["-journal", "not a SQLite journal"]),
])
def test_damaged_catalogue_is_refused_by_query_show_and_build(tmp_path, capsys, good_db,
                                                             damage, words):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    damage(db)
    _assert_refused(capsys, tmp_path, _three(db), str(db), *words)


def test_a_row_of_the_wrong_types_is_refused_naming_it(tmp_path, capsys, good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    _bad_row(db)
    _assert_refused(capsys, tmp_path, [["query", "--db", db], ["show", CNC, "--db", db]],
             "column twists")


def test_a_fifo_as_db_is_refused_without_opening_it(tmp_path):
    fifo = tmp_path / "c.sqlite"
    os.mkfifo(fifo)
    for argv in _three(fifo):          # opening it would block for ever: the timeout
        r = subprocess.run([sys.executable, "-m", "reconkin", "catalogue", *map(str, argv)],
                           capture_output=True, text=True, timeout=120,
                           stdin=subprocess.DEVNULL)
        assert r.returncode == 2 and r.stdout == "", (argv, r)
        _one_line(r.stderr, "not a regular file", "FIFO")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and sorted(os.listdir(tmp_path)) == [
        "c.sqlite"]


def test_a_journal_that_is_not_a_file_is_refused(tmp_path, capsys, good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    os.mkfifo(f"{db}-journal")
    _assert_refused(capsys, tmp_path, _three(db), "-journal", "not a regular file")


def _csv(path: Path) -> Path:
    """A two-position path for ``select``."""
    path.write_text("x,y,z\n500,0,500\n510,0,500\n")
    return path


@pytest.mark.parametrize("name, plant", [
    ("-journal", os.mkfifo),
    ("-journal", lambda p: Path(p).write_text("my notes, not a journal\n")),
    ("-wal", lambda p: Path(p).write_bytes(b"\x37\x7f\x06\x82" + bytes(60))),
    ("-wal", os.mkfifo),
])
def test_a_journal_or_log_beside_a_missing_db_is_refused_not_deleted(tmp_path, capsys,
                                                                     name, plant):
    db = tmp_path / "new.sqlite"
    plant(f"{db}{name}")
    poses = _csv(tmp_path / "p.csv")
    for argv in (["catalogue", "build", "--db", db, *BUILD],
                 ["select", "--poses", poses, "--geometry", "pa10-modules", "--db", db,
                  "--types", "TTT", "--workers", "1"]):
        before = _snapshot(tmp_path)
        status = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        assert status == 2 and out == "", (argv, err)
        _one_line(err, "reconkin: error:", f"new.sqlite{name}: beside the",
                  f"refusing to use {db}")
        assert _snapshot(tmp_path) == before and not db.exists(), argv


def test_a_log_beside_a_catalogue_is_refused_not_applied(tmp_path, capsys, good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    Path(f"{db}-wal").write_bytes(b"\x37\x7f\x06\x82" + bytes(60))
    _assert_refused(capsys, tmp_path, [["build", "--db", db, *BUILD]], "c.sqlite-wal",
                    "write-ahead log")


_INTERRUPTED_WRITE = """
import os, sqlite3, sys
con = sqlite3.connect(sys.argv[1], isolation_level=None)
con.execute("PRAGMA cache_size = 1")        # spill the changes into the file at once
con.execute("BEGIN IMMEDIATE")
for i in range(500):
    con.execute("INSERT INTO meta VALUES (?, ?)", (f"junk{i}", "x" * 400))
os._exit(0)                                  # killed mid-transaction: a hot journal
"""


def test_an_interrupted_write_is_recovered_by_build_and_not_read_meanwhile(tmp_path, capsys,
                                                                          good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    subprocess.run([sys.executable, "-c", _INTERRUPTED_WRITE, str(db)], check=True,
                   timeout=60)
    journal = Path(f"{db}-journal")
    assert journal.read_bytes()[:8] == bytes.fromhex("d9d505f920a163d7")
    _assert_refused(capsys, tmp_path, [["query", "--db", db], ["show", CNC, "--db", db]],
             "interrupted write", f"reconkin catalogue build --db {db}")
    status, out, err = _cli(capsys, "build", "--db", db, "--types", "TTT", "--limit", "0",
                            "--no-progress")
    assert status == 0, err
    assert not journal.exists()                     # rolled back, as SQLite does
    status, out, err = _cli(capsys, "query", "--db", db, "--json")
    assert status == 0 and json.loads(out)["count"] == 3
    con = sqlite3.connect(db)
    assert con.execute("SELECT count(*) FROM meta WHERE key LIKE 'junk%'").fetchone() == (0,)
    con.close()


def test_read_only_folder_or_file_is_refused_before_any_analysis(tmp_path, capsys, good_db,
                                                                  monkeypatch):
    launched = []

    def launch(box):                               # no worker may start: nothing analysed
        launched.append(box)
        raise AssertionError("a worker was started")

    monkeypatch.setattr(Sandbox, "launch", launch)
    folder = tmp_path / "ro"
    folder.mkdir()
    with _read_only(folder):                       # a new catalogue in a read-only folder
        _assert_refused(capsys, tmp_path, [["build", "--db", folder / "new.sqlite", *BUILD]],
                 "not writable")
        assert launched == []                      # refused, not analysed and lost
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    with _read_only(db):                           # an existing, read-only catalogue
        _assert_refused(capsys, tmp_path, [["build", "--db", db, *BUILD]], "read-only")
        status, out, err = _cli(capsys, "query", "--db", db, "--json")   # reading works
        assert status == 0 and json.loads(out)["count"] == 3
    assert launched == []


# --- builds that fail, time out or are interrupted --------------------------------

def test_killed_or_failing_worker_leaves_its_real_error(tmp_path):
    task = {"code": PA10, "model": "cnc-r", "template": json.dumps(
        {"zero": ["a4", "a5", "d5"], "theta_offsets": False, "d_offsets": False}),
        "time_limit": 60}
    box = Sandbox(grace=1)
    box.start()
    try:
        def record():
            while True:
                if box.has_line() or box._wait_readable(box.deadline):
                    rec = box.poll()
                    if rec is not None:
                        return rec
                assert time.monotonic() < box.deadline

        box.submit(task)
        os.kill(box.proc.pid, signal.SIGKILL)
        rec = record()
        assert rec["status"] == "error"
        assert "was killed by signal 9 (SIGKILL)" in rec["message"]
        assert "RuntimeWarning" not in rec["message"]     # no noise as its last line
        assert "'reconkin catalogue build --retry error'" in rec["message"]
        box.start()                                   # a task the child dies of
        box.task, box.started = task, time.monotonic()
        box.deadline = box.started + 30
        box.proc.stdin.write((json.dumps(dict(task, time_limit="soon")) + "\n").encode())
        rec = record()
        assert rec["status"] == "error" and "exited with status 1" in rec["message"]
        assert "ValueError: could not convert string to float: 'soon'" in rec["message"]
        assert "\n" not in rec["message"]
    finally:
        box.close()


def test_worker_that_cannot_start_is_one_line_with_its_error(tmp_path, monkeypatch):
    fake = tmp_path / "fake" / "reconkin"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise RuntimeError('no SymPy here')\n")
    monkeypatch.setenv("PYTHONPATH", str(fake.parent))
    box = Sandbox(start_timeout=60)
    with pytest.raises(MachineError) as info:
        box.start()
    message = str(info.value)
    assert message.startswith("catalogue worker did not start (exited with status 1: ")
    assert "RuntimeError: no SymPy here" in message and "\n" not in message
    assert box.proc is None


def test_timeout_rows_make_the_build_say_so_and_exit_1(tmp_path, capsys):
    db = tmp_path / "c.sqlite"
    argv = ["build", "--db", db, "--types", "TTT", "--family", "cnc", "--limit", "2",
            "--workers", "1", "--time-limit", "0.001"]
    status, out, err = _cli(capsys, *argv)
    assert status == 1, err
    lines = err.splitlines()
    assert "Traceback" not in err
    assert lines[-1].startswith("reconkin: 2 of the 2 selected structures are not analysed: "
                                "2 stored as timeout") and "--retry timeout" in lines[-1]
    # no terminal: progress as plain lines (here the last one only: a short build)
    assert lines[0].startswith("catalogue: 2/2 structures (100%)") and "ETA" in lines[0]
    assert "2 added (2 timeout)" in out
    # run again: nothing to do, the timeout rows are still there: still exit 1
    status, out, err = _cli(capsys, *argv[:-2], "--no-progress", "--json")
    assert status == 1 and json.loads(out)["unfinished"] == {"timeout": 2}
    _one_line(err, "--retry timeout")


class _InterruptAfterCommit:
    """A connection whose COMMIT completes and is then interrupted (Ctrl-C)."""

    def __init__(self, con):
        self._con = con

    def __getattr__(self, name):
        return getattr(self._con, name)

    def execute(self, sql, *args):
        cur = self._con.execute(sql, *args)
        if sql == "COMMIT":
            raise KeyboardInterrupt
        return cur


def test_interrupt_right_after_commit_is_an_interrupt_not_a_rollback_error(tmp_path):
    db = tmp_path / "c.sqlite"
    rec = failure_record({"code": CNC, "model": "cnc-r"}, "timeout", "slow", 1.0)
    with Catalogue.open(db, create=True) as cat:
        con = cat._con
        cat._con = _InterruptAfterCommit(con)
        with pytest.raises(KeyboardInterrupt):
            cat.insert([rec], time_limit=1)
        cat._con = con
        assert cat.codes() == {CNC}                    # committed, and kept


def test_ctrl_c_during_build_exits_130_saying_what_is_stored(tmp_path):
    db = tmp_path / "c.sqlite"
    cmd = [sys.executable, "-m", "reconkin", "catalogue", "build", "--db", str(db),
           "--types", "RRT", "--limit", "30", "--workers", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    n = 0
    try:
        while time.monotonic() < deadline and proc.poll() is None and n < 1:
            time.sleep(0.05)
            try:
                con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
                try:
                    n = con.execute("SELECT count(*) FROM structures").fetchone()[0]
                finally:
                    con.close()
            except sqlite3.Error:
                n = 0
        os.killpg(proc.pid, signal.SIGINT)              # Ctrl-C: the whole group
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert n >= 1, "the build should have stored rows before the interrupt"
    assert proc.returncode == 130, err
    _one_line(err, "interrupted:", "run the same command again to resume")
    con = sqlite3.connect(db)
    stored = con.execute("SELECT count(*) FROM structures").fetchone()[0]
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    con.close()
    assert f"holds {stored} structures ({stored} added by this run)" in err
    assert 1 <= stored < 30


# --- the cause of a short structure stored as timeout --------------------------------

def test_analysis_draws_the_same_random_numbers_whatever_the_process_did_before(
        monkeypatch):
    """SymPy's EEZ factorisation takes its evaluation points from a process-wide
    generator; unseeded, a structure's time depended on the worker's history."""
    import sympy.core.random as sr
    real = sr.randint
    draws: list[int] = []
    monkeypatch.setattr(sr, "randint", lambda a, b: draws.append(real(a, b)) or draws[-1])
    runs = []
    for history in (1, 2):
        sr.seed(history)
        state = sr.rng.getstate()
        draws.clear()
        analyse(parse_code(PA10))
        runs.append(list(draws))
        assert sr.rng.getstate() == state              # the caller's generator restored
    assert runs[0] and runs[0] == runs[1]


# --- progress and ETA -------------------------------------------------------------

def test_eta_is_the_recent_rate_not_the_start_up():
    clock = [0.0]
    est = RateEstimate(1000, clock=lambda: clock[0])
    assert est.eta() is None
    clock[0] = 60.0                                 # a minute of start-up
    for _ in range(100):                            # then two structures a second
        clock[0] += 0.5
        est.advance()
    assert est.rate() == pytest.approx(2.0) and est.eta() == pytest.approx(450.0)
    for _ in range(100):                            # a slow stretch: ten times slower
        clock[0] += 5.0
        est.advance()
    assert est.rate() == pytest.approx(0.2)


def test_progress_lines_without_a_terminal(capsys):
    with progress_bar(3, "work", unit="items", lines_every=0.0) as bar:
        for _ in range(3):
            bar.advance()
    lines = capsys.readouterr().err.splitlines()
    assert [x.split(",")[0] for x in lines] == ["work: 1/3 items (33%)",
                                                "work: 2/3 items (66%)",
                                                "work: 3/3 items (100%)"]
    assert all("elapsed" in x and "ETA" in x for x in lines)
    with progress_bar(3, "work", unit="items") as bar:      # no lines asked: silent
        bar.advance(3)
    assert capsys.readouterr().err == ""


# --- extreme options, strict JSON, broken pipes -----------------------------------------

def test_extreme_numbers_are_one_line_or_work(tmp_path, capsys, good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    before = _snapshot(tmp_path)
    for argv in (["query", "--db", db, "--max-ops", "1e23"],
                 ["query", "--db", db, "--limit", "1e3"],
                 ["build", "--db", db, *BUILD[:-3], "--workers", str(10**9)],
                 ["build", "--db", db, *BUILD, "--time-limit", "inf"],
                 ["build", "--db", db, *BUILD, "--time-limit", "1e400"],
                 ["build", "--db", db, *BUILD, "--time-limit", "nan"],
                 ["build", "--db", db, *BUILD, "--time-limit", "-1"],
                 ["build", "--db", db, *BUILD, "--time-limit", "1e300"],
                 ["build", "--db", db, *BUILD, "--dask", "local", "--connect-timeout",
                  "1e300"],
                 ["build", "--db", tmp_path / "nowhere" / "c.sqlite", "--types", "TTT",
                  "--limit", str(10**30)]):
        status, out, err = _cli(capsys, *argv)
        assert status == 2 and out == "", (argv, out, err)
        _one_line(err, "reconkin: error:")
    for big, count in ((str(10**30), 3), (str(-10**30), 0), (str(2**63), 3)):
        status, out, err = _cli(capsys, "query", "--db", db, "--max-ops", big, "--json")
        assert status == 0, err
        assert json.loads(out)["count"] == (2 if count == 3 else 0)   # the timeout row
    status, out, err = _cli(capsys, "query", "--db", db, "--limit", str(10**30), "--json")
    assert status == 0 and json.loads(out)["count"] == 3
    assert _snapshot(tmp_path) == before


def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_json_has_null_for_infinity_and_nan(tmp_path, capsys, good_db):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    con = sqlite3.connect(db)
    con.execute("UPDATE structures SET wall_time = 9e999, time_limit = -9e999")
    sing = json.loads(con.execute("SELECT singularity FROM structures WHERE code = ?",
                                  (CNC,)).fetchone()[0])
    con.execute("UPDATE structures SET singularity = ? WHERE code = ?",
                (json.dumps(dict(sing, extra=[float("nan"), float("inf")])), CNC))
    con.commit()
    con.close()
    status, out, err = _cli(capsys, "query", "--db", db, "--json")
    assert status == 0, err
    rows = _strict(out)["structures"]
    assert all(r["wall_time"] is None and r["time_limit"] is None for r in rows)
    assert [r["singularity"]["extra"] for r in rows if r["code"] == CNC] == [[None, None]]
    status, out, err = _cli(capsys, "show", CNC, "--db", db, "--json")
    assert status == 0 and _strict(out)["singularity"]["extra"] == [None, None]
    status, out, err = _cli(capsys, "show", CNC, "--db", db)
    assert status == 0 and "wall time         - (limit -" in out


def test_broken_pipe_is_not_turned_into_an_error(tmp_path):
    db = tmp_path / "c.sqlite"
    rows = [failure_record({"code": s.code, "model": "cnc-r"}, "error", "x" * 40, 0.1)
            for s in structures()]
    with Catalogue.open(db, create=True) as cat:
        cat.insert(rows, time_limit=60)
    proc = subprocess.Popen([sys.executable, "-m", "reconkin", "catalogue", "query", "--db",
                             str(db)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)
    try:
        first = proc.stdout.readline()
        proc.stdout.close()                        # like `| head -1`
        err = proc.stderr.read().decode()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert first.startswith(b"code")
    assert "reconkin: error" not in err and proc.returncode != 2, err
    assert "Traceback" not in err, err


# --- fuzz -----------------------------------------------------------------------------

CASES = 150          # seeded byte changes: about 3 s


@pytest.mark.slow
def test_fuzzed_catalogue_bytes_give_exit_0_or_one_line(tmp_path, capsys, good_db):
    """Random byte changes (and truncations) of a valid catalogue: ``query``, ``show``
    and a ``build`` with nothing to analyse answer or refuse in one line, never a
    traceback, and never change the file; seeded, the same cases every run."""
    rng = random.Random(20140101)
    db = tmp_path / "c.sqlite"
    outcomes = {0: 0, 2: 0}
    for i in range(CASES):
        data = bytearray(good_db)
        kind = rng.random()
        if kind < 0.1:
            data = data[:rng.randrange(len(data))]
        else:
            for _ in range(rng.choice((1, 2, 4, 16))):
                pos = (rng.randrange(100) if rng.random() < 0.2
                       else rng.randrange(len(data)))
                data[pos] = rng.randrange(256)
        db.write_bytes(bytes(data))
        for argv in (["query", "--db", db, "--json"], ["query", "--db", db],
                     ["show", CNC, "--db", db],
                     ["build", "--db", db, "--types", "TTT", "--limit", "0", "--no-progress"]):
            try:
                status, out, err = _cli(capsys, *argv)
            except Exception as exc:                 # the case, to reproduce it
                (tmp_path / f"case{i}.sqlite").write_bytes(bytes(data))
                raise AssertionError(f"case {i} {argv[0]}: {type(exc).__name__}: {exc}")
            assert status in (0, 2), (i, argv, err)
            if status == 2:
                _one_line(err, "reconkin: error:")
                assert out == ""
            elif argv[-1] == "--json":
                _strict(out)
            outcomes[status] += 1
            assert db.read_bytes() == data, (i, argv)         # read, never written
        for extra in ("c.sqlite-journal", "c.sqlite-wal"):
            assert not (tmp_path / extra).exists()
    assert outcomes[0] and outcomes[2], outcomes


@pytest.mark.parametrize("column, value, words", [
    ("ops_frames", "[1, 2", "column ops_frames: not valid JSON"),
    ("ops_frames", "[1, 2, 3]", "column ops_frames: expected 7 integers"),
    ("ops_frames", '["a", 1, 1, 1, 1, 1, 1]', "column ops_frames: expected 7 integers"),
    ("cheapest_frame", 6, "column cheapest_frame"),
    ("cheapest_frame", "three", "column cheapest_frame"),
])
def test_damaged_frame_counts_are_refused_naming_the_column(tmp_path, capsys, good_db,
                                                           column, value, words):
    db = tmp_path / "c.sqlite"
    db.write_bytes(good_db)
    con = sqlite3.connect(db)
    con.execute(f"UPDATE structures SET {column} = ? WHERE code = ?", (value, CNC))
    con.commit()
    con.close()
    _assert_refused(capsys, tmp_path, [["show", CNC, "--db", db]], words)
