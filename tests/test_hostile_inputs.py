"""Files and arguments from strangers: every hostile input gives exit status 0 with a
correct answer, or 2 with exactly one line on stderr; never a traceback, a hang, or a
file changed outside the stated output.

In-process cases call :func:`reconkin.cli.main`; the cases that need a real process
(a FIFO, a closed pipe, /dev/full, an ASCII terminal, Ctrl-C) run
``python -m reconkin`` with a timeout, so that none can hang the suite.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import reconkin
from reconkin import Joint, Machine, MachineError
from reconkin.cli import main
from reconkin.io import MAX_FILE_BYTES
from reconkin.model import MAX_JOINTS

TIMEOUT = 60

HEAD = 'name = "x"\nlength_unit = "mm"\nangle_unit = "deg"\n'
JOINT = '\n[[joints]]\ntype = "{type}"\ntheta = {theta}\nd = {d}\na = {a}\nalpha = {alpha}\n'


def table(n: int = 6, head: str = HEAD, **values) -> str:
    """A machine file of ``n`` joints, every row with ``values`` (defaults below)."""
    row = dict(type="R", theta=0, d=1, a=2, alpha=90) | values
    return head + JOINT.format(**row) * n


def snapshot(folder: Path) -> dict:
    """Every file under ``folder``: its modification time and the hash of its bytes."""
    out = {}
    for path in sorted(folder.rglob("*")):
        info = path.lstat()
        if path.is_file() and not path.is_symlink():
            out[str(path)] = (info.st_mtime_ns, hashlib.sha256(path.read_bytes()).hexdigest())
        else:
            out[str(path)] = (info.st_mtime_ns, info.st_mode)
    return out


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(status: int, out: str, err: str, message: str) -> None:
    assert status == 2, (status, out, err)
    assert out == ""
    assert "Traceback" not in err
    assert err.count("\n") == 1 and err.startswith("reconkin: error: "), err
    assert message in err, err
    assert len(err) < 600, err


def spawn(*argv, timeout: float = TIMEOUT, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "reconkin", *map(str, argv)],
                          capture_output=kwargs.pop("capture_output", True), text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL, **kwargs)


# --- hostile machine files -------------------------------------------------------------

DEEP_ARRAYS = HEAD + "x = " + "[" * 5000 + "]" * 5000 + "\n"
DEEP_TABLES = HEAD + "x = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n"
CORPUS = {
    "alpha 1e20 degrees": (table(alpha="1e20"), "'alpha' must be finite and within ±1e+09 deg"),
    "theta -1e300": (table(theta="-1e300"), "'theta' must be finite and within"),
    "length 1e308": (table(d="1e308", a="1e308"), "'d' must be finite and within ±1e+12 mm"),
    "length -1.7e308": (table(a="-1.7e308"), "'a' must be finite and within"),
    "400-digit integer": (table(d="1" + "0" * 400), "'d' must be finite and within"),
    "5000-digit integer": (table(d="9" * 5000), "TOML value out of range"),
    "float overflowing to inf": (table(a="1e999"), "'a' must be finite"),
    "500 joints": (table(500), f"500 joints; at most {MAX_JOINTS} are supported"),
    "arrays nested 5000 deep": (DEEP_ARRAYS, "TOML nested too deeply"),
    "inline tables nested 3000 deep": (DEEP_TABLES, "TOML nested too deeply"),
    "joints nested in arrays": (HEAD + "joints = " + "[" * 2000 + "]" * 2000 + "\n",
                                "TOML nested too deeply"),
    "file over 1 MiB": (table() + "#" * MAX_FILE_BYTES + "\n", "1 MiB"),
    "NUL byte": (table().replace('"x"', '"x\0"'), "TOML syntax error"),
    "name of 1 MiB": (table(head=HEAD.replace('"x"', '"' + "x" * (1 << 20) + '"')), "1 MiB"),
    "type is a table": (table().replace('type = "R"', "type = {a = 1}", 1),
                        "'type' must be 'R' or 'T', got {'a': 1}"),
    "type is an array": (table().replace('type = "R"', 'type = ["R"]', 1),
                         "'type' must be 'R' or 'T', got ['R']"),
    "unknown key of 10 kB": (table().replace("alpha = 90", "alpha = 90\n" + "k" * 10000
                                             + " = 1", 1), "unknown key 'kkkkkkkkk"),
    "name of control characters only": (table(head=HEAD.replace('"x"', r'"\n\t \r"')),
                                        "'name' must be a non-empty string"),
    "code in a string": (table(head=HEAD.replace('"x"', '"__import__(\'os\').system(\'touch '
                                                         'PWNED\')"'))
                         .replace('type = "R"', 'type = "__import__"', 1),
                         "'type' must be 'R' or 'T'"),
}


@pytest.mark.parametrize("case", list(CORPUS))
@pytest.mark.parametrize("command", ["fk", "jacobian"])
def test_hostile_machine_file(tmp_path, capsys, monkeypatch, case, command):
    text, message = CORPUS[case]
    path = tmp_path / "m.toml"
    path.write_bytes(text.encode("utf-8"))
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    assert_one_line_error(*run(capsys, command, path, "--q", "0,0,0,0,0,0", "--json"),
                          message)
    assert snapshot(tmp_path) == before


def test_not_utf8(tmp_path, capsys):
    path = tmp_path / "m.toml"
    path.write_bytes(table().encode() + b'\n# caf\xe9\n')
    assert_one_line_error(*run(capsys, "fk", path, "--q", "0,0,0,0,0,0"),
                          "m.toml:47: not UTF-8 text (byte 0xe9")


@pytest.mark.parametrize("kind", ["directory", "character device", "symlink to a device",
                                  "long name", "NUL in the name", "missing folder"])
def test_special_paths(tmp_path, capsys, kind):
    if kind == "directory":
        path, message = tmp_path / "d.toml", "a directory, not a machine file"
        path.mkdir()
    elif kind == "character device":
        path, message = Path("/dev/zero"), "/dev/zero: cannot read: a character device"
    elif kind == "symlink to a device":
        path, message = tmp_path / "z.toml", "z.toml: cannot read: a character device"
        path.symlink_to("/dev/urandom")
    elif kind == "long name":
        path, message = tmp_path / ("a" * 300 + ".toml"), "cannot read: File name too long"
    elif kind == "NUL in the name":
        path, message = "m\0.toml", "cannot hold a NUL character"
    else:
        path, message = tmp_path / "no" / "m.toml", "m.toml: no such file"
    before = snapshot(tmp_path)
    assert_one_line_error(*run(capsys, "fk", path, "--q", "0"), message)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("through_link", [False, True])
def test_fifo_is_refused_without_blocking(tmp_path, through_link):
    fifo = tmp_path / "m.toml"
    os.mkfifo(fifo)
    path = fifo
    if through_link:
        path = tmp_path / "link.toml"
        path.symlink_to(fifo)
    proc = spawn("fk", path, "--q", "0")          # a hang would be a TimeoutExpired
    assert proc.returncode == 2
    assert proc.stderr == f"reconkin: error: {path}: cannot read: a FIFO, not a machine file\n"
    assert proc.stdout == ""


def test_load_refuses_a_fifo_in_the_library(tmp_path):
    os.mkfifo(tmp_path / "m.toml")
    with pytest.raises(MachineError, match="a FIFO"):
        reconkin.load(tmp_path / "m.toml")


# --- values that work ------------------------------------------------------------------

def test_large_angles_reduced_exactly(tmp_path, capsys):
    """987654321.123° is 987654321.123 − 2743484·360 = 81.123° exactly; 1e9° is 280°.
    The degree file, its reduced twin, and the generated kernels all agree."""
    big = tmp_path / "big.toml"
    small = tmp_path / "small.toml"
    big.write_text(table(theta="987654321.123", alpha="1e9"))
    small.write_text(table(theta="81.123", alpha="-80"))
    m_big, m_small = reconkin.load(big), reconkin.load(small)
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    assert np.allclose(m_big.jacobian(q), m_small.jacobian(q), rtol=0, atol=1e-12)
    assert np.allclose(m_big.jacobian_batch(q[None]), m_small.jacobian(q), rtol=0, atol=1e-9)
    assert np.allclose(m_big.fkine_batch(q[None])[0], m_small.fkine(q), rtol=0, atol=1e-9)
    status, out, err = run(capsys, "jacobian", big, "--q", "0.1,-0.2,0.3,-0.4,0.5,-0.6",
                           "--json")
    assert status == 0 and "Traceback" not in err
    assert np.allclose(json.loads(out)["jacobian"], m_small.jacobian(q), atol=1e-9)


@pytest.mark.parametrize("value", ["1e9", "-999999999.99", "123456789.0", "3.141592653592793"])
def test_large_radian_angles_kernels_agree(value):
    m = reconkin.loads(table().replace('"deg"', '"rad"').replace("alpha = 90",
                                                                  f"alpha = {value}"))
    Q = np.random.default_rng(1).uniform(-3, 3, (4, 6))
    ref = np.array([m.jacobian(q) for q in Q])
    assert np.allclose(m.jacobian_batch(Q), ref, rtol=0, atol=1e-9)


def _dh_pose(q, d, a, alpha):
    """The tool pose of a standard DH chain of R joints (eq. 1), every row alike:
    ``Rz(q_i) Tz(d) Tx(a) Rx(alpha)``, multiplied out here."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    T = np.eye(4)
    for th in q:
        c, s = math.cos(th), math.sin(th)
        T = T @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def _dh_jacobian(q, d, a, alpha, h=1e-6):
    """The base-frame Jacobian ``[v; ω]`` of :func:`_dh_pose` by central differences
    (ω from the skew matrix ``dR/dq · Rᵀ``)."""
    R = _dh_pose(q, d, a, alpha)[:3, :3]
    J = np.empty((6, len(q)))
    for k in range(len(q)):
        dq = np.zeros(len(q))
        dq[k] = h
        D = (_dh_pose(q + dq, d, a, alpha) - _dh_pose(q - dq, d, a, alpha)) / (2 * h)
        W = D[:3, :3] @ R.T
        J[:, k] = np.concatenate([D[:3, 3], [W[2, 1], W[0, 2], W[1, 0]]])
    return J


def test_the_most_joints_work_numerically(tmp_path, capsys):
    """MAX_JOINTS joints: fk and jacobian answer, against the chain multiplied out here
    and its finite differences, on the numeric path (no SymPy, whose expressions of a
    64-joint chain would take minutes: a bound on the work, not on the clock)."""
    path = tmp_path / "long.toml"
    path.write_text(table(MAX_JOINTS))
    q = np.full(MAX_JOINTS, 0.1)
    args = ["--q", ",".join(["0.1"] * MAX_JOINTS), "--json"]
    status, out, err = run(capsys, "fk", path, *args)
    assert status == 0, err
    assert np.allclose(json.loads(out)["pose"], _dh_pose(q, 1, 2, math.pi / 2),
                       rtol=0, atol=1e-9)
    status, out, err = run(capsys, "jacobian", path, *args)
    assert status == 0, err
    assert np.allclose(json.loads(out)["jacobian"], _dh_jacobian(q, 1, 2, math.pi / 2),
                       rtol=0, atol=1e-6)
    code = ("import sys, io, contextlib; from reconkin.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    assert main(['fk', {str(path)!r}, *{args!r}]) == 0\n"
            f"    assert main(['jacobian', {str(path)!r}, *{args!r}]) == 0\n"
            "print('sympy' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


def _no_constants(text: str):
    raise AssertionError(f"{text} in JSON output")


@pytest.mark.parametrize("argv", [
    ["fk", "cnc-fig1b", "--q", "1e308,1e308,1e308,0,0,0", "--json"],
    ["jacobian", "cnc-fig1b", "--q", "1e308,1e308,1e308,0,0.5,0", "--json"],
    ["jacobian", "cnc-fig1b", "--q", "0,0,0,0,0,0", "--json"],          # singular: cond inf
    ["fk", "pa10-6c", "--q", "1e300,0,0,0,0,1e300", "--json"],
])
def test_json_never_holds_infinity_or_nan(capsys, argv):
    status, out, err = run(capsys, *argv)
    assert status == 0, err
    data = json.loads(out, parse_constant=_no_constants)
    assert data["q_units"]


def test_json_null_for_overflow(tmp_path, capsys):
    """Two T joints along one axis, each moved by 1e308: the position overflows to
    inf, written as null (and as inf in the text)."""
    path = tmp_path / "gantry.toml"
    path.write_text(table(2, type="T", alpha=0))
    status, out, _ = run(capsys, "fk", path, "--q", "1e308,1e308", "--json")
    assert status == 0
    data = json.loads(out, parse_constant=_no_constants)
    assert data["position"][2] is None and data["pose"][2][3] is None
    status, out, _ = run(capsys, "jacobian", path, "--q", "1e308,1e308", "--json")
    assert status == 0
    assert json.loads(out, parse_constant=_no_constants)["condition_number"] is None


def test_degrees_echoed_as_given(capsys):
    status, out, _ = run(capsys, "fk", "pa10-6c", "--q", "90,0,0,0,0,1e20", "--degrees",
                         "--json")
    data = json.loads(out)
    assert status == 0 and data["q"] == [90, 0, 0, 0, 0, 1e20]
    assert data["q_units"] == ["deg"] * 6
    # 1e20 degrees is 1e20 mod 360 = 280 degrees, reduced exactly
    expected = reconkin.load("pa10-6c").fkine(np.radians([90, 0, 0, 0, 0, 280]))
    assert np.allclose(data["pose"], expected)
    status, out, _ = run(capsys, "fk", "pa10-6c", "--q", "90,0,0,0,0,0", "--degrees")
    assert "(R joints in degrees)" in out and "90," in out


def test_control_characters_of_a_name_never_reach_the_terminal(tmp_path, capsys):
    path = tmp_path / "m.toml"
    path.write_text(table(head=HEAD.replace('"x"', r'"evil\u001b[2J\nname\u202e"')))
    status, out, err = run(capsys, "fk", path, "--q", "0,0,0,0,0,0")
    assert status == 0 and "\x1b" not in out and "\u202e" not in out
    assert out.splitlines()[0].startswith(r"evil\x1b[2J\nname\u202e: ^0T_6")
    assert_one_line_error(*run(capsys, "fk", path, "--q", "0"), "evil\\x1b[2J\\nname")


def test_save_then_load_a_hostile_name(tmp_path):
    m = Machine("x\"\n[[joints]]\ntype = \"T\"\n\x00\\", (Joint("R", d=1e12, a=-1e12),),
                source="\ud7ff\ue000\U0010ffff", length_unit="\t")
    path = tmp_path / "m.toml"
    reconkin.save(m, path)
    assert reconkin.load(path) == m
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml"]


def test_save_refuses_before_writing(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text("old")
    before = snapshot(tmp_path)
    for bad in (None, 3, b"m.toml"):
        with pytest.raises(MachineError):
            reconkin.save(reconkin.load("pa10-6c"), bad)
    with pytest.raises(MachineError):
        reconkin.save(object(), path)
    assert snapshot(tmp_path) == before


def test_submodules_reachable_lazily():
    proc = subprocess.run([sys.executable, "-c", "import sys, reconkin\n"
                           "assert 'sympy' not in sys.modules\n"
                           "print(reconkin.gkm.__name__, reconkin.kernels.__name__, "
                           "reconkin.singularity.measures.__name__)"],
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["reconkin.gkm", "reconkin.kernels",
                                   "reconkin.singularity.measures"]
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        reconkin.nope  # noqa: B018


# --- the process and its streams ---------------------------------------------------------

COMMANDS = [["machines"], ["machines", "--json"], ["fk", "pa10-6c", "--q", "0,0,0,0,0,0"],
            ["fk", "pa10-6c", "--q", "0,0,0,0,0,0", "--json"],
            ["jacobian", "cnc-fig1b", "--q", "0,0,0,0,0.5,0"], ["--help"]]


@pytest.mark.parametrize("argv", [COMMANDS[i] for i in (0, 3, 4, 5)], ids=" ".join)
def test_broken_pipe_is_quiet(argv):
    """Like ``reconkin ... | head -0``: the reader is gone before the first write."""
    read, write = os.pipe()
    os.close(read)
    try:
        proc = spawn(*argv, stdout=write, stderr=subprocess.PIPE, capture_output=False)
    finally:
        os.close(write)
    assert proc.returncode == 141, proc.stderr
    assert proc.stderr == ""


def test_broken_pipe_after_some_output():
    """``reconkin jacobian --symbolic | head -1``: the first line arrives, then quiet."""
    proc = subprocess.Popen([sys.executable, "-m", "reconkin", "jacobian", "pa10-6c",
                             "--symbolic"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)
    try:
        first = proc.stdout.readline()
        proc.stdout.close()
        err = proc.stderr.read().decode()
        proc.wait(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert first.startswith(b"# ")
    assert proc.returncode in (0, 141) and err == "", err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [COMMANDS[i] for i in (1, 2, 4)], ids=" ".join)
def test_full_disk_is_one_line(argv):
    with open("/dev/full", "w") as full:
        proc = spawn(*argv, stdout=full, stderr=subprocess.PIPE, capture_output=False)
    assert proc.returncode == 2
    assert proc.stderr == "reconkin: error: cannot write output: No space left on device\n"


def test_ascii_terminal_gets_escapes(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(table(head=HEAD.replace('"x"', '"Робот µ"')), encoding="utf-8")
    env = dict(os.environ, PYTHONIOENCODING="ascii")
    for argv in (["fk", path, "--q", "0,0,0,0,0,0"], ["fk", path, "--q", "0"]):
        proc = spawn(*argv, env=env)
        assert "Traceback" not in proc.stderr and proc.returncode in (0, 2), proc.stderr
        assert r"\u0420\u043e\u0431\u043e\u0442" in proc.stdout + proc.stderr


def test_ctrl_c_is_one_line_and_130(tmp_path):
    """Interrupt a long symbolic computation (a general 9-joint table takes minutes)."""
    path = tmp_path / "slow.toml"
    rows = "".join(JOINT.format(type="RT"[i % 3 == 2], theta=10, d=100, a=200,
                                alpha=(30, 90, -90)[i % 3]) for i in range(9))
    path.write_text(HEAD + rows)
    proc = subprocess.Popen([sys.executable, "-m", "reconkin", "jacobian", str(path),
                             "--symbolic"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True)
    try:
        time.sleep(3)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert err == "reconkin: interrupted\n"


def test_closed_stdout_is_not_an_error():
    proc = subprocess.run([sys.executable, "-m", "reconkin", "machines"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 0 and proc.stderr == ""


def test_error_messages_are_one_line_even_with_newlines_in_paths(tmp_path, capsys):
    path = tmp_path / "two\nlines.toml"
    assert_one_line_error(*run(capsys, "fk", path, "--q", "0"), r"two\nlines.toml: no such file")


def test_no_inf_in_condition_number_text(capsys):
    status, out, _ = run(capsys, "jacobian", "cnc-fig1b", "--q", "0,0,0,0,0,0", "--json")
    assert status == 0 and json.loads(out)["condition_number"] is None
    assert math.isinf(reconkin.load("cnc-fig1b").condition_number(np.zeros(6)))


def test_an_internal_error_is_one_line_and_status_3(monkeypatch, capsys):
    """A failed cross-check is a bug, not bad input: status 3, one line that says so."""
    from reconkin import InternalError, cli
    from reconkin.cli.commands import fk

    def broken(args):
        raise InternalError("kernel of x differs from the reference by 1e-3")
    monkeypatch.setattr(fk, "run", broken)
    assert cli.main(["fk", "pa10-6c", "--q", "0,0,0,0,0,0"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error" in err[0] and "bug" in err[0]


def test_the_bug_errors_are_internal_errors():
    from reconkin import InternalError, MachineError
    from reconkin.symbolic.simplify import SimplificationError
    from reconkin.singularity import CheckError
    for cls in (SimplificationError, CheckError):
        assert issubclass(cls, InternalError) and not issubclass(cls, MachineError)


def test_a_huge_joint_value_is_named_in_a_short_line():
    """A 400-digit integer among the joint values: one readable line, not the digits."""
    import reconkin
    m = reconkin.load("pa10-6c")
    with pytest.raises(reconkin.MachineError) as err:
        m.jacobian([10 ** 400, 0, 0, 0, 0, 0])
    text = str(err.value)
    assert "joint values must be real numbers" in text and "characters)" in text
    assert len(text) < 200 and "\n" not in text
