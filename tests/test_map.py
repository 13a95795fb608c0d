"""Singularity maps over two joints (issue 5): numbers, curves, plot, CSV, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.cli import main
from reconkin.singularity import (singular_conditions, map_curves, plot_map,
                                  singularity_map, write_csv)


@pytest.fixture(scope="module")
def pa10():
    return reconkin.load("pa10-6c")


def test_map_values_are_the_measure_at_each_cell(pa10):
    fixed = np.array([0.2, 0.0, 0.0, 0.3, 0.0, 0.1])
    s = singularity_map(pa10, (3, 5), grid=21, fixed=fixed, measure_name="sigma-min")
    assert s.values.shape == (21, 21) and s.x[0] == -180 and s.y[-1] == 180
    for iy, ix in [(0, 0), (3, 17), (10, 4), (20, 20)]:
        q = fixed.copy()
        q[2], q[4] = np.radians(s.x[ix]), np.radians(s.y[iy])
        assert s.values[iy, ix] == pytest.approx(pa10.sigma_min(q), rel=1e-10, abs=1e-15)
    assert np.all(s.values[:, 10] < 1e-12)           # q3 = 0: elbow
    assert np.all(s.values[10, :] < 1e-12)           # q5 = 0: wrist


def test_curves_follow_the_singular_set(pa10):
    fixed = np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.0])
    s = singularity_map(pa10, (2, 3), grid=11, fixed=fixed)
    curves = map_curves(s, singular_conditions(pa10), fine=101)
    assert {c.cls for c, *_ in curves} == {"shoulder", "elbow"}
    for cond, X, Y, Z in curves:
        iy, ix = np.unravel_index(np.argmin(np.abs(Z)), Z.shape)
        q = fixed.copy()
        q[1], q[2] = np.radians(X[iy, ix]), np.radians(Y[iy, ix])
        assert pa10.sigma_min(q) < 0.02 * pa10.sigma_min(fixed + [0, 0.9, 1.1, 0, 0, 0])


def test_translational_axis_in_length_unit():
    cnc = reconkin.load("cnc-fig1b")
    s = singularity_map(cnc, (1, 5), grid=5, ranges=[(-100, 100), (-90, 90)])
    assert s.axis_unit(0) == "mm" and s.axis_unit(1) == "deg"
    assert np.all(np.abs(s.values[2, :]) <= 1e-15)   # q5 = 0: singular, to rounding
    assert np.all(s.values[[0, 1, 3, 4], :] > 1e-3)


def test_plot_and_csv(tmp_path, pa10):
    s = singularity_map(pa10, (3, 5), grid=30)
    png, csv = tmp_path / "m.png", tmp_path / "m.csv"
    plot_map(s, png, singular_conditions(pa10))
    write_csv(s, csv)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (900, 3)
    assert open(csv).readline().strip() == "q3 [deg],q5 [deg],manipulability"
    assert np.allclose(data[:, 2], s.values.ravel())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv", "m.png"]   # no temp left


def test_cli_map(tmp_path, capsys):
    out, csv = tmp_path / "map.png", tmp_path / "map.csv"
    assert main(["map", "pa10-6c", "--joints", "2,3", "--grid", "40", "--fix",
                 "0,0,0,0,30,0", "--degrees", "--measure", "condition", "-o", str(out),
                 "--csv", str(csv)]) == 0
    assert out.exists() and csv.exists()
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (1600, 3) and np.all(data[:, 2] >= 1)


@pytest.mark.parametrize("argv, message", [
    (["--joints", "2,9"], "joints 1..6"),
    (["--joints", "2"], "two values"),
    (["--joints", "3,3"], "two different"),
    (["--joints", "2,3", "--grid", "100000"], "GiB"),
    (["--joints", "2,3", "--grid", "1"], "at least 2"),
    (["--joints", "2,3", "--measure", "volume"], "invalid choice"),
    (["--joints", "2,3", "--xrange", "5,1"], "LO < HI"),
])
def test_cli_map_bad_input_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "map.png"
    assert main(["map", "pa10-6c", *argv, "-o", str(out), "--csv",
                 str(tmp_path / "m.csv")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_library_refuses_bad_grid(pa10):
    with pytest.raises(MachineError, match="GiB"):
        singularity_map(pa10, (1, 2), grid=5000, max_bytes=10**6)


def test_default_fixed_pose_is_off_the_fixed_joints_singularities():
    """At zeros the PA10-6C is on its wrist singularity (q5 = 0): a map over q2, q3
    with the other joints at zero would be zero everywhere. The default moves q5."""
    import numpy as np
    import reconkin
    from reconkin.singularity.maps import default_fixed, singularity_map
    m = reconkin.load("pa10-6c")
    fixed = default_fixed(m, (2, 3))
    assert fixed[4] != 0 and np.count_nonzero(fixed) == 1
    smap = singularity_map(m, (2, 3), grid=20)
    assert np.array_equal(smap.fixed, fixed)
    assert smap.values.max() > 1e-3
    assert singularity_map(m, (2, 3), grid=20, fixed=np.zeros(6)).values.max() < 1e-12


def _one_line_error(capsys, *words):
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("reconkin: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and captured.out == ""
    for w in words:
        assert w in err, err
    return err


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the map is computed: the paths must be refused before."""
    import reconkin.singularity.maps as maps      # the command imports it when it runs

    def refuse(*a, **k):
        raise AssertionError("the map was computed before the output paths were checked")
    monkeypatch.setattr(maps, "singularity_map", refuse)


@pytest.mark.parametrize("out, csv, words", [
    ("x.txt", None, ["-o", "x.txt", "expected a file name ending in", ".png", ".pdf"]),
    ("noext", None, ["-o", "noext", "expected a file name ending in"]),
    ("out/", None, ["-o", "is a directory"]),
    ("out", None, ["-o", "is a directory"]),
    ("b.png", "out/", ["--csv", "is a directory"]),
    ("b.png", "out", ["--csv", "is a directory"]),
    ("ok.png", "/nonexistent/dir/x.csv", ["--csv", "/nonexistent/dir", "does not exist"]),
    ("/nonexistent/dir/x.png", None, ["-o", "does not exist"]),
    ("ok.png", "fifo", ["--csv", "not a regular file"]),
    ("fifo.png", None, ["-o", "not a regular file"]),
    ("ok.png", "ok.png", ["--csv", "the same file as -o"]),
    ("ok.png", "link.png", ["--csv", "the same file as -o"]),
])
def test_cli_map_bad_output_paths_write_nothing(tmp_path, capsys, monkeypatch, no_work,
                                                out, csv, words):
    monkeypatch.chdir(tmp_path)
    import os
    (tmp_path / "out").mkdir()
    os.mkfifo(tmp_path / "fifo")
    os.mkfifo(tmp_path / "fifo.png")
    (tmp_path / "link.png").symlink_to("ok.png")
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = ["map", "pa10-6c", "--joints", "2,3", "-o", out] + (["--csv", csv] if csv else [])
    assert main(argv) == 2
    _one_line_error(capsys, *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert list((tmp_path / "out").iterdir()) == []


def test_cli_map_fix_errors_name_fix(tmp_path, capsys):
    out = tmp_path / "m.png"
    assert main(["map", "pa10-6c", "--joints", "2,3", "--fix", "1,2", "-o", str(out)]) == 2
    err = _one_line_error(capsys, "--fix", "6 joints")
    assert "--q" not in err
    assert main(["map", "pa10-6c", "--joints", "2,3", "--fix", "0,0,x,0,0,0", "-o",
                 str(out)]) == 2
    _one_line_error(capsys, "--fix: value 3")
    assert list(tmp_path.iterdir()) == []


def test_cli_map_failed_csv_write_leaves_no_image(tmp_path, capsys, monkeypatch):
    """Both outputs are rendered to temporary files, then renamed: a failure while
    writing the CSV leaves neither the image nor a temporary file."""
    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(np, "savetxt", full)
    out, csv = tmp_path / "m.png", tmp_path / "m.csv"
    assert main(["map", "pa10-6c", "--joints", "2,3", "--grid", "8", "--no-curves",
                 "-o", str(out), "--csv", str(csv)]) == 2
    _one_line_error(capsys, f"--csv {csv}: cannot write: No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_cli_map_through_a_link_keeps_it(tmp_path, capsys):
    import os
    real = tmp_path / "real.svg"
    real.write_text("old")
    os.chmod(real, 0o640)
    (tmp_path / "m.svg").symlink_to("real.svg")
    assert main(["map", "pa10-6c", "--joints", "2,3", "--grid", "8", "--no-curves",
                 "-o", str(tmp_path / "m.svg")]) == 0
    assert (tmp_path / "m.svg").is_symlink() and "<svg" in real.read_text()
    assert os.stat(real).st_mode & 0o777 == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.svg", "real.svg"]
