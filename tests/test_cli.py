"""The command line: output for people and programs, and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import reconkin
from reconkin.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_machines(capsys):
    status, out, _ = run(capsys, "machines", "--json")
    assert status == 0
    names = {m["name"] for m in json.loads(out)["machines"]}
    assert {"pa10-6c", "cnc-fig1b"} <= names


def test_jacobian_json_matches_library(capsys):
    status, out, _ = run(capsys, "jacobian", "pa10-6c", "--q", "0,30,60,0,45,0", "--degrees",
                         "--method", "newton-euler", "--frame", "end-effector", "--json")
    assert status == 0
    data = json.loads(out)
    assert {"machine", "q", "method", "frame", "jacobian"} <= data.keys()
    assert data["method"] == "newton-euler" and data["frame"] == "end-effector"
    assert data["q"] == [0, 30, 60, 0, 45, 0] and data["q_units"] == ["deg"] * 6  # as given
    q = np.radians([0, 30, 60, 0, 45, 0])
    J = reconkin.load("pa10-6c").jacobian(q, method="newton-euler", frame="end-effector")
    assert len(data["jacobian"]) == 6 and np.allclose(data["jacobian"], J)


def test_degrees_only_for_rotational_joints(capsys):
    status, out, _ = run(capsys, "fk", "cnc-fig1b", "--q", "-100,50,10,90,45,0", "--degrees",
                         "--json")
    assert status == 0
    data = json.loads(out)
    assert data["q"] == [-100, 50, 10, 90, 45, 0]             # echoed as given
    assert data["q_units"] == ["mm", "mm", "mm", "deg", "deg", "deg"]
    pose = reconkin.load("cnc-fig1b").fkine([-100, 50, 10, *np.radians([90, 45, 0])])
    assert np.allclose(data["pose"], pose)


def table_rows(out: str, labels: list[str]) -> np.ndarray:
    """The numbers of the text table's rows named ``labels`` (in that order)."""
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines() if line.split()}
    assert set(labels) <= rows.keys(), out
    return np.array([[float(x) for x in rows[k]] for k in labels])


def test_fk_text(capsys):
    q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    status, out, _ = run(capsys, "fk", "pa10-6c", "--q", ",".join(map(str, q)))
    assert status == 0
    lines = [line.split() for line in out.splitlines()]
    header = next(i for i, w in enumerate(lines) if w == ["x", "y", "z", "p"])
    T = np.array([[float(x) for x in w] for w in lines[header + 1:header + 5]])
    np.testing.assert_allclose(T, reconkin.load("pa10-6c").fkine(q), rtol=1e-5, atol=1e-5)


def test_jacobian_text(capsys):
    q = [10.0, -20.0, 30.0, 0.3, 0.5, -0.7]
    status, out, _ = run(capsys, "jacobian", "cnc-fig1b", "--q", ",".join(map(str, q)))
    assert status == 0
    J = table_rows(out, ["vx", "vy", "vz", "wx", "wy", "wz"])
    ref = reconkin.load("cnc-fig1b").jacobian(q)
    np.testing.assert_allclose(J, ref, rtol=1e-5, atol=1e-5 * abs(ref).max())


def test_symbolic_jacobian(capsys):
    """Every entry ``J[row, qk] = expression`` printed, evaluated at a pose, is the
    numeric Jacobian there."""
    import sympy as sp
    status, out, _ = run(capsys, "jacobian", "cnc-fig1b", "--symbolic")
    assert status == 0
    rows, cols = ["vx", "vy", "vz", "wx", "wy", "wz"], [f"q{k}" for k in range(1, 7)]
    qs = sp.symbols("q1:7", real=True)
    entries = {}
    for line in out.splitlines():
        if line.startswith("J["):
            key, expr = line.split(" = ", 1)
            r, c = key[2:-1].split(", ")
            entries[rows.index(r), cols.index(c)] = sp.sympify(
                expr, locals={str(x): x for x in qs})
    assert sorted(entries) == [(i, j) for i in range(6) for j in range(6)]
    q = [10.0, -20.0, 30.0, 0.3, 0.5, -0.7]
    J = np.array([[float(entries[i, j].subs(dict(zip(qs, q)))) for j in range(6)]
                  for i in range(6)])
    np.testing.assert_allclose(J, reconkin.load("cnc-fig1b").jacobian(q), atol=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["jacobian", "puma", "--q", "0"], "unknown machine 'puma'"),
    (["jacobian", "missing.toml", "--q", "0"], "missing.toml: no such file"),
    (["jacobian", "pa10-6c", "--q", "1,2"], "has 6 joints, got 2 values"),
    (["jacobian", "pa10-6c", "--q", "1,2,3,4,5,x"], "value 6 'x' is not a number"),
    (["jacobian", "pa10-6c", "--q", "1,2,3,4,5,inf"], "value 6 'inf' is not finite"),
    (["jacobian", "pa10-6c", "--q", "0,0,0,0,0,0", "--method", "rne"], "invalid choice: 'rne'"),
    (["jacobian", "pa10-6c", "--q", "0,0,0,0,0,0", "--frame", "tool"], "invalid choice: 'tool'"),
    (["jacobian", "pa10-6c"], "give --q"),
    (["fk", "pa10-6c"], "required: --q"),
    (["jacobian", "pa10-6c", "--symbolic", "--length", "5"], "--symbolic takes no --length"),
    (["jacobian", "pa10-6c", "--symbolic", "--warn-cond", "5"], "takes no --warn-cond"),
    (["jacobian", "pa10-6c", "--q", "0,1,1,0,1,0", "--length", "-1"], "--length must be"),
    (["jacobian", "pa10-6c", "--q", "0,1,1,0,1,0", "--warn-cond", "1"], "--warn-cond must"),
    ([], "required: command"),
])
def test_bad_input_one_line_exit_2(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("reconkin: error: ")
    assert message in err


def test_bad_machine_file_from_the_shell(tmp_path):
    """A real process: exit status 2, one line on stderr, no traceback."""
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\nlength_unit = "mm"\nangle_unit = "deg"\n[[joints]]\n'
                    'type = "Q"\ntheta = 0\nd = 0\na = 0\nalpha = 0\n')
    proc = subprocess.run([sys.executable, "-m", "reconkin", "jacobian", str(path), "--q", "0"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [
        f"reconkin: error: {path}:5: joint 1: 'type' must be 'R' or 'T', got 'Q'"]


def test_negative_joint_values(capsys):
    status, out, _ = run(capsys, "fk", "pa10-6c", "--q", "-0.5,0,0,0,0,0", "--json")
    assert status == 0 and json.loads(out)["q"][0] == -0.5


def test_fk_text_of_huge_values_is_not_inf(capsys):
    status, out, err = run(capsys, "fk", "cnc-fig1b", "--q", "1e308,0,0,0,0,0")
    assert status == 0 and "inf" not in out and "1e+308" in out and err == ""


def test_numeric_commands_import_no_sympy():
    """Building the command line imports no command's heavy modules: the numeric
    commands start without SymPy (about 0.3 s saved on every start)."""
    import subprocess
    import sys
    code = ("import sys, io, contextlib; from reconkin.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['fk', 'pa10-6c', '--q', '0.1,0.2,0.3,0.4,0.5,0.6']) == 0\n"
            "    assert main(['jacobian', 'pa10-6c', '--q', '0.1,0.2,0.3,0.4,0.5,0.6']) == 0\n"
            "    assert main(['machines']) == 0\n"
            "print('sympy' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "False"


@pytest.mark.skipif(sys.platform == "win32", reason="needs a POSIX shell")
def test_closed_stdout_or_stderr_is_not_silent_success():
    """Started with stdout closed (>&-), a command that prints fails in one line on
    stderr with status 2 (Python would drop the output and exit 0); with stderr
    closed, no diagnostic leaks into stdout."""
    py = f'"{sys.executable}" -m reconkin'
    run = subprocess.run(["sh", "-c", f"{py} fk pa10-6c --q 0,0,0,0,0,0 >&-"],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip() == "reconkin: error: cannot write output: standard output is closed"
    run = subprocess.run(["sh", "-c", f"{py} fk pa10-6c --q 0,0,0,0,0,0 --json 2>&-"],
                         capture_output=True, text=True)
    assert run.returncode == 0 and json.loads(run.stdout)["machine"]
    run = subprocess.run(["sh", "-c", f"{py} fk no-such-machine --q 0 2>&-"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stdout == ""


def test_an_environment_failure_is_one_line_and_status_4(capsys, monkeypatch):
    """A failure of the environment (here a compiler that fails) is not bad input:
    one line on stderr, exit status 4, no traceback."""
    from reconkin.cli import EXIT_ENVIRONMENT
    from reconkin.errors import BuildError

    def broken(self, q):
        raise BuildError("backend 'c': /usr/bin/cc failed with status 1:\ncc: no space")
    monkeypatch.setattr(reconkin.Machine, "fkine", broken)
    status, out, err = run(capsys, "fk", "pa10-6c", "--q", "0,0,0,0,0,0")
    assert status == EXIT_ENVIRONMENT == 4
    assert out == "" and err.count("\n") == 1
    assert err.startswith("reconkin: error: backend 'c': /usr/bin/cc failed with status 1")


def test_ik_all_lists_every_solution(capsys):
    """``reconkin ik --all``: every solution found, labelled; each reaches the target
    (forward kinematics), the configuration the target came from among them."""
    from reconkin.frames import rotation_to_rpy
    m = reconkin.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.2, 0.6, 0.1])
    T = m.fkine(q)
    pose = ",".join(repr(float(v)) for v in [*T[:3, 3], *rotation_to_rpy(T[:3, :3])])
    status, out, _ = run(capsys, "ik", "puma560", f"--pose={pose}", "--all", "--json")
    assert status == 0
    got = json.loads(out)
    Q = np.array([s["q"] for s in got["solutions"]])
    labels = [s["branch"] for s in got["solutions"]]
    assert len(Q) >= 2 and len(set(labels)) == len(labels)
    assert np.abs(m.fkine_batch(Q) - T).max() < 1e-6
    assert np.abs(Q - q).max(axis=1).min() < 1e-6
    status, out, _ = run(capsys, "ik", "pa10-6c", "--pose", "1e6,0,0,0,0,0", "--all")
    assert status == 1 and out.startswith("Mitsubishi PA10-6C: 0 solutions")
    status, out, err = run(capsys, "ik", "pa10-6c", "--pose", "0,0,900,0,0,0", "--all",
                           "--q0", "0,0,0,0,0,0")
    assert status == 2 and out == "" and err.count("\n") == 1 and "--all" in err
    for label, q in zip(labels, Q):                  # --branch: that configuration
        status, out, _ = run(capsys, "ik", "puma560", f"--pose={pose}", "--branch", label,
                             "--json")
        assert status == 0 and np.abs(np.array(json.loads(out)["q"]) - q).max() < 1e-9
    status, out, _ = run(capsys, "ik", "puma560", f"--pose={pose}", "--branch", "XYZ")
    assert status == 1 and "no solution of branch 'XYZ'" in out and labels[0] in out
    status, out, err = run(capsys, "ik", "puma560", f"--pose={pose}", "--branch", "RUN",
                           "--q0", "0,0,0,0,0,0")
    assert status == 2 and out == "" and "--q0 and --branch" in err
