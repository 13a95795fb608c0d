"""Complexity measurement (the paper's Table 3) and ``reconkin compare``."""

import json
import os

import pytest

from reconkin import MachineError
from reconkin.symbolic import complexity, complexity_pass, complexity_report
from reconkin.cli import main


def test_sizes_of_the_unified_model():
    v = complexity.sizes("gkm", "vector")
    ne = complexity.sizes("gkm", "newton-euler")
    for s in (v, ne):
        assert s["ops_cse"] < s["ops_simplified"] < s["ops_raw"]
    assert v["nonzero"] == 33 and ne["nonzero"] == 34


@pytest.mark.parametrize("target", ["gkm", "pa10-6c", "cnc-fig1b"])
def test_methods_agree_through_eq21(target):
    assert complexity.agreement(target, n_points=16) < 1e-8


def test_run_once_reports_the_timed_pass_and_the_traced_peak(monkeypatch):
    """The times are those of the first (timed) pass of the pipeline, the memory peak
    that of the second (traced) pass: a fake pipeline with known times and a known
    16 MiB allocation in its second pass only."""
    calls = []

    def fake(target, method, engine):
        calls.append((target, method, engine))
        if len(calls) == 1:
            return None, None, 1.25, 2.5
        block = bytearray(16 * 2 ** 20)
        del block
        return None, None, 99.0, 99.0
    monkeypatch.setattr(complexity_pass, "pipeline", fake)
    r = complexity.run_once("gkm", "vector", "sympy")
    assert calls == [("gkm", "vector", "sympy")] * 2
    assert set(r) == {"derive_s", "simplify_s", "total_s", "rss_mb", "python_peak_mb"}
    assert (r["derive_s"], r["simplify_s"], r["total_s"]) == (1.25, 2.5, 3.75)
    assert 16 <= r["python_peak_mb"] < 24


def test_compare_json_and_reports(tmp_path, capsys):
    md = tmp_path / "cnc.md"
    assert main(["compare", "cnc-fig1b", "--repeat", "1", "--json", "--report", str(md)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""          # stderr is not a terminal: no progress bar
    out = json.loads(captured.out)
    assert set(out["results"]["sympy"]) == {"vector", "newton-euler"}
    assert out["results"]["sympy"]["vector"]["total_s"]["n"] == 1
    assert out["agreement"] < 1e-8
    text = md.read_text()
    assert "Maple 16, published" in text and "22.26 s" in text and "2.53×" in text
    assert (tmp_path / "cnc.png").read_bytes()[:4] == b"\x89PNG"
    html = tmp_path / "r.html"
    complexity_report.write_report(out, html)
    assert "data:image/png;base64," in html.read_text()


@pytest.mark.parametrize("argv, words", [
    (["compare", "nowhere"], "unknown machine"),
    (["compare", "gkm", "--report", "x.pdf"], ".md or .html"),
    (["compare", "gkm", "--report", "x.MD.pdf"], ".md or .html"),
    (["compare", "gkm", "--engine", "maple"], "invalid choice"),
    (["compare", "gkm", "--repeat", "0"], "--repeat must be 1 to 1000, got 0"),
    (["compare", "gkm", "--repeat", "99999999999999999999"], "--repeat must be 1 to 1000"),
])
def test_compare_bad_input(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_engine_not_installed(monkeypatch, capsys):
    import importlib
    real = importlib.import_module

    def fake(name, *a, **k):
        if name == "symengine":
            raise ImportError("no symengine")
        return real(name, *a, **k)
    monkeypatch.setattr(importlib, "import_module", fake)
    real_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "symengine" else real_spec(name, *a))
    assert main(["compare", "gkm", "--engine", "symengine"]) == 2
    assert "not installed" in capsys.readouterr().err


@pytest.fixture
def no_measure(monkeypatch):
    """Fail the test if anything is measured: the report path must be refused first."""
    def refuse(*a, **k):
        raise AssertionError("measured before the report path was checked")
    monkeypatch.setattr(complexity, "measure", refuse)


@pytest.mark.parametrize("report, words", [
    ("out2/rep.md", ["--report out2/rep.md", "is a directory"]),
    ("out2/rep.html", ["--report out2/rep.html", "is a directory"]),
    ("out2/", ["--report out2/", "is a directory"]),
    ("/nonexistent/x.md", ["--report /nonexistent/x.md", "does not exist"]),
    ("fifo.md", ["--report fifo.md", "not a regular file"]),
    ("chartdir.md", ["chartdir.png", "is a directory"]),
    ("x.pdf", [".md or .html"]),
])
def test_compare_bad_report_path_fails_before_measuring(tmp_path, capsys, monkeypatch,
                                                         no_measure, report, words):
    import os
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out2" / "rep.md").mkdir(parents=True)
    (tmp_path / "out2" / "rep.html").mkdir()
    (tmp_path / "chartdir.png").mkdir()
    os.mkfifo(tmp_path / "fifo.md")
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    assert main(["compare", "cnc-fig1b", "--repeat", "1", "--report", report]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("reconkin: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and captured.out == ""
    for w in words:
        assert w in err, err
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before


@pytest.fixture(scope="module")
def small_result():
    return complexity.measure("cnc-fig1b", repeat=1, progress=False)


def test_report_write_failure_leaves_nothing(tmp_path, small_result, monkeypatch):
    """The chart and the report go to temporary files and are renamed together, the
    report last: a failure writing the report leaves no chart either."""
    from pathlib import Path
    real = Path.write_text

    def full(self, *a, **k):
        if ".tmp" in self.name:
            raise OSError(28, "No space left on device")
        return real(self, *a, **k)
    monkeypatch.setattr(Path, "write_text", full)
    md = tmp_path / "r.md"
    with pytest.raises(complexity.MachineError,
                       match=r"--report .*r\.md: cannot write: No space left"):
        complexity_report.write_report(small_result, md)
    assert list(tmp_path.iterdir()) == []


def test_report_through_a_link_keeps_it(tmp_path, small_result):
    import os
    real = tmp_path / "real.html"
    real.write_text("old")
    os.chmod(real, 0o604)
    (tmp_path / "r.html").symlink_to("real.html")
    written = complexity_report.write_report(small_result, tmp_path / "r.html")
    assert [p.name for p in written] == ["r.html"]
    assert (tmp_path / "r.html").is_symlink() and "data:image/png" in real.read_text()
    assert os.stat(real).st_mode & 0o777 == 0o604
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html", "real.html"]


def test_measure_progress_bar_only_on_a_terminal(capsys, monkeypatch):
    """progress=None (the default) draws no bar when stderr is not a terminal;
    progress=True draws one (on stderr) anyway."""
    complexity.measure("cnc-fig1b", repeat=1)
    assert capsys.readouterr().err == ""
    complexity.measure("cnc-fig1b", repeat=1, progress=True)
    err = capsys.readouterr().err
    assert "measuring" in err and "4/4" in err        # 2 timed passes, 2 traced ones


@pytest.mark.parametrize("fork", [True, False])
def test_server_runs_each_pass_in_a_fresh_process(monkeypatch, fork):
    """The measurement server (and, where there is no fork, a new interpreter a pass)
    gives the figures of a pass in a process of its own: cold caches, so two timed
    passes cost about the same, and the sizes and points asked for."""
    if not fork:
        monkeypatch.delattr(os, "fork")
    with complexity._server() as server:
        a = complexity._run(server, "timed", "cnc-fig1b", "vector", "sympy", sizes=True,
                            points=True)
        b = complexity._run(server, "timed", "cnc-fig1b", "vector", "sympy")
        t = complexity._run(server, "traced", "cnc-fig1b", "vector", "sympy")
    assert {"derive_s", "simplify_s", "total_s", "rss_mb", "sizes", "points"} <= set(a)
    assert "sizes" not in b and "points" not in b
    assert a["sizes"] == complexity.sizes("cnc-fig1b", "vector")
    assert a["points"]["J"].shape == (64, 6, 6) and a["points"]["R"].shape == (64, 3, 3)
    assert 0.2 < b["total_s"] / a["total_s"] < 5          # b did not find a warm cache
    assert set(t) == {"python_peak_mb"} and t["python_peak_mb"] > 0


def test_server_reports_a_failing_pass_and_goes_on(tmp_path):
    """Bad input met in a pass (a machine file that changed since it was checked) is a
    MachineError, one line; a bug an InternalError; the server goes on."""
    with complexity._server() as server:
        with pytest.raises(MachineError, match="nowhere"):
            complexity._run(server, "timed", "nowhere", "vector", "sympy")
        server._proc.stdin.write(json.dumps({"kind": "timed", "bogus": 1}) + "\n")
        server._proc.stdin.flush()                  # a request no pass takes: a bug
        status, message = json.loads(server._proc.stdout.readline())
        assert status == "error" and message.startswith("TypeError")
        assert complexity._run(server, "timed", "cnc-fig1b", "vector", "sympy")["total_s"] > 0


def test_every_pass_measures_the_file_as_it_was_read_once(tmp_path):
    """The target's file is read once for the whole measurement: a pass after the file
    was replaced by another machine still measures the first."""
    from reconkin import io
    path = tmp_path / "m.toml"
    io.save(io.load("cnc-fig1b"), path)
    text = complexity._snapshot(str(path))
    io.save(io.load("pa10-6c"), path)                  # replaced while measuring
    with complexity._server() as server:
        out = complexity._run(server, "timed", str(path), "vector", "sympy", sizes=True,
                              text=text)
    assert out["sizes"] == complexity.sizes("cnc-fig1b", "vector")
    assert complexity._snapshot("pa10-6c") is None and complexity._snapshot("gkm") is None


def test_a_pass_that_dies_is_named_in_one_line():
    import os
    import signal
    from reconkin.symbolic.passes import _ended
    assert _ended(signal.SIGKILL) == "was killed by signal 9 (SIGKILL)"
    assert _ended(3 << 8) == "exited with status 3"
    assert os.WIFSIGNALED(signal.SIGKILL)


def test_compare_takes_a_structure_code_with_its_geometry(capsys):
    assert main(["compare", "T90.T90.T0.R-90.R90.R0", "--geometry", "pa10-modules",
                 "--repeat", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["results"]["sympy"]["vector"]["ops_raw"] > 0 and out["agreement"] < 1e-8
