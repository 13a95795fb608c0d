"""Text from strangers never reaches the terminal raw, joint values and targets are
real numbers, and map ranges are checked, each in one line.

* Every command runs on a machine whose name holds terminal escapes (colour, a window
  title, a carriage return, a newline, a bidirectional override), from a folder whose
  path holds a quote and a newline, writing files whose names hold the same: nothing
  of it reaches stdout or stderr raw; JSON stays JSON and carries the exact name; the
  files written keep the names chosen.
* Booleans, complex numbers, strings and objects are refused as joint values and as
  targets by every public call, in one line naming the argument.
* Every bad ``--xrange``/``--yrange``/``--length``/``--seed`` of ``map`` and
  ``workspace`` is one line, exit status 2, no NumPy warning, nothing written.
"""

from __future__ import annotations

import json
import os
import pkgutil
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.cli import commands, main
from reconkin.io import builtin_path

HOSTILE = "\x1b[31m\x1b]0;title\x07\r\n\u202e"
NAME = f"EVIL{HOSTILE}NAME"
RAW = ("\x1b", "\x07", "\r", "\u202e")
#: Pairs that enclose hostile text: both ends must be on one line of the output.
ENDS = (("EVIL", "NAME"), ("DIRA", "DIRB"), ("OUTA", "OUTB"))
PA10_CODE = "R-90.R0.R90.R-90.R90.R0"
FIRST_CODE = "R90.R0.R0.R90.R90.R0"  # the one structure of 'catalogue build --limit 1'
Q = "0,0.5,1,0.2,0.7,0.1"


def _hostile(text: str, name: str) -> str:
    """The TOML ``text`` with its string ``name`` (quoted) replaced by :data:`NAME`
    (a JSON string is a TOML basic string here)."""
    return text.replace(json.dumps(name), json.dumps(NAME))


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """In a folder named with a quote and a newline: the PA10-6C as ``m.toml`` (its
    source hostile too) and its first three joints as ``arm.toml``, the PA10-sized
    modules as ``g.toml``, all named :data:`NAME`; a path ``p.csv``."""
    root = tmp_path_factory.mktemp("escapes") / "DIRA it's a\nfolder DIRB"
    root.mkdir()
    text = _hostile(builtin_path("pa10-6c").read_text(), "Mitsubishi PA10-6C")
    (root / "m.toml").write_text(text.replace('source = "', 'source = "'
                                              + json.dumps(HOSTILE)[1:-1]))
    head, *joints = text.split("\n[[joints]]")
    (root / "arm.toml").write_text("\n[[joints]]".join([head, *joints[:3]]))
    geometry = Path(reconkin.__file__).parent / "geometries" / "pa10-modules.toml"
    (root / "g.toml").write_text(_hostile(geometry.read_text(), "PA10-sized modules"))
    (root / "p.csv").write_text("x,y,z,roll,pitch,yaw\n500,0,600,0,180,0\n"
                                "510,0,600,0,180,0\n")
    mill = _hostile(builtin_path("five-axis-table-table").read_text(),
                    "Five-axis table-table mill (X Y Z A C)")
    (root / "mill.toml").write_text(mill)
    (root / "cl.csv").write_text("x,y,z,i,j,k\n0,10,150,0.1,0,1\n5,10,150,0.15,0,1\n"
                                 "10,10,150,0.2,0,1\n")
    from reconkin.machining import read_cl
    from reconkin.machining.post import post
    cl = read_cl(root / "cl.csv")
    (root / "prog.ngc").write_text(post(reconkin.load(root / "mill.toml"), cl.points,
                                        cl.axes).program(title=NAME))
    return root


def out(folder: Path, ext: str) -> str:
    """An output file name holding the hostile text."""
    return str(folder / f"OUTA{HOSTILE}OUTB{ext}")


def _cases(f: Path) -> dict[str, tuple[list, int, str | None]]:
    """``id: (argv, exit status, JSON key holding the machine's name or None)``."""
    m, poses, g = str(f / "m.toml"), str(f / "p.csv"), str(f / "g.toml")
    db = out(f, ".sqlite")
    return {
        "fk": (["fk", m, "--q", Q], 0, None),
        "fk --json": (["fk", m, "--q", Q, "--json"], 0, "machine"),
        "fk bad q": (["fk", m, "--q", "0"], 2, None),
        "jacobian": (["jacobian", m, "--q", Q], 0, None),
        "jacobian --json": (["jacobian", m, "--q", Q, "--json"], 0, "machine"),
        "jacobian near singular": (["jacobian", m, "--q", "0,0,0,0,0,0"], 0, None),
        "jacobian --symbolic": (["jacobian", str(f / "arm.toml"), "--symbolic"], 0, None),
        "jacobian --latex": (["jacobian", str(f / "arm.toml"), "--symbolic", "--latex"], 0,
                             None),
        "ik": (["ik", m, "--pose", "500,0,600,0,180,0", "--degrees"], 0, None),
        "ik --json": (["ik", m, "--pose", "500,0,600,0,180,0", "--degrees", "--json"], 0,
                      "machine"),
        "export toml": (["export", m, "--format", "toml"], 0, None),
        "export urdf": (["export", m, "--format", "urdf"], 0, None),
        "export -o": (["export", m, "--format", "toml", "-o", out(f, ".toml")], 0, None),
        "export -o missing folder": (["export", m, "--format", "toml", "-o",
                                      out(f, "/x.toml")], 2, None),
        "codegen": (["codegen", m, "--lang", "c", "--kind", "fkine"], 0, None),
        "codegen -o": (["codegen", m, "--lang", "python", "--kind", "fkine", "-o",
                        out(f, ".py")], 0, None),
        "codegen --json": (["codegen", m, "--lang", "c", "--kind", "fkine", "--json"], 0,
                           "machine"),
        "map": (["map", m, "--joints", "2,3", "--grid", "4", "-o", out(f, ".png"), "--csv",
                 out(f, ".csv")], 0, None),
        "map bad joints": (["map", m, "--joints", "2,9", "-o", out(f, "2.png")], 2, None),
        "singularities": (["singularities", m], 0, None),
        "singularities --json": (["singularities", m, "--json"], 0, "machine"),
        "path": (["path", m, "--poses", poses, "-o", out(f, "p.png"), "--csv",
                  out(f, "p.csv")], 0, None),
        "path --json": (["path", m, "--poses", poses, "--json"], 0, "machine"),
        "plot": (["plot", m, "--q", Q, "--dpi", "20", "-o", out(f, "q.png")], 0, None),
        "plot --path": (["plot", m, "--path", poses, "--dpi", "20", "-o", out(f, "t.png")],
                        0, None),
        "workspace": (["workspace", m, "--samples", "20", "--dpi", "20", "-o",
                       out(f, "w.png")], 0, None),
        "compare": (["compare", str(f / "arm.toml"), "--repeat", "1", "--report",
                     out(f, ".md")], 0, None),
        "machines": (["machines"], 0, None),
        "post": (["post", str(f / "mill.toml"), "--cl", str(f / "cl.csv"), "-o",
                  out(f, ".ngc"), "--csv", out(f, "b.csv"), "--plot", out(f, "b.png")],
                 0, None),
        "post --json": (["post", str(f / "mill.toml"), "--cl", str(f / "cl.csv"), "-o",
                         out(f, "j.ngc"), "--json"], 0, "machine"),
        "post bad machine": (["post", m, "--cl", str(f / "cl.csv"), "-o", out(f, "x.ngc")],
                             2, None),
        "verify": (["verify", str(f / "mill.toml"), str(f / "prog.ngc"), "--cl",
                    str(f / "cl.csv")], 0, None),
        "verify --json": (["verify", str(f / "mill.toml"), str(f / "prog.ngc"), "--cl",
                           str(f / "cl.csv"), "--json"], 0, "machine"),
        "select": (["select", "--poses", poses, "--geometry", g, "--types", "RRR",
                    "--family", "robot", "--workers", "1", "--db", db, "--top", "2",
                    "-o", out(f, "s.png")], 0, None),
        "catalogue build": (["catalogue", "build", "--db", out(f, "c.sqlite"), "--types",
                             "RRR", "--limit", "1", "--workers", "1", "--no-progress"], 0,
                            None),
        "catalogue query": (["catalogue", "query", "--db", out(f, "c.sqlite")], 0, None),
        "catalogue show": (["catalogue", "show", "--db", out(f, "c.sqlite"), FIRST_CODE],
                           0, None),
        "catalogue show missing": (["catalogue", "show", "--db", out(f, "c.sqlite"),
                                    PA10_CODE], 2, None),
    }


def _assert_clean(text: str) -> None:
    """No raw escape of the hostile text, and each hostile text on one line."""
    for ch in RAW:
        assert ch not in text, (ch, text[:2000])
    for start, end in ENDS:
        for match in re.finditer(start, text):
            line = text[match.start():].split("\n", 1)[0]
            assert end in line, (start, line)


def test_every_command_has_a_case(folder):
    names = {m.name for m in pkgutil.iter_modules(commands.__path__)
             if not m.name.startswith("_")}
    assert names == {argv[0] for argv, _, _ in _cases(folder).values()}


def _built(folder: Path, capsys) -> None:
    """The catalogue of the case ``catalogue build``, built once."""
    argv = _cases(folder)["catalogue build"][0]
    if not Path(argv[3]).exists():
        assert main(argv) == 0
        capsys.readouterr()


@pytest.mark.parametrize("case", list(_cases(Path("x"))))
def test_no_escape_reaches_the_terminal(folder, capsys, case):
    argv, status, key = _cases(folder)[case]
    if case.startswith("catalogue ") and case != "catalogue build":
        _built(folder, capsys)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = main(argv)
    stdout, stderr = capsys.readouterr()
    assert got == status, stderr
    _assert_clean(stdout)
    _assert_clean(stderr)
    assert [str(w.message) for w in caught] == []
    assert "missing from font" not in stderr             # no glyph missing from a title
    if status == 2:
        assert stderr.count("\n") == 1 and stderr.startswith("reconkin: error: ")
    if key is not None:
        assert json.loads(stdout)[key] == NAME             # JSON's own escapes, exact
    if "--json" not in argv and argv[0] not in ("export", "codegen", "machines",
                                                 "catalogue", "select"):
        assert r"EVIL\x1b[31m\x1b]0;title\x07\r\n\u202eNAME" in stdout + stderr
    if status == 0:                         # the files written keep the names chosen
        chosen = [a for a in argv if a.startswith(str(folder / "OUTA"))]
        assert all(Path(a).is_file() for a in chosen)


def test_the_exported_files_hold_no_format_character(folder, capsys):
    """The TOML and URDF texts escape U+202E (it would reorder the file's text on a
    screen) and give the name back exactly (TOML) or with U+FFFD for the control
    characters XML cannot hold (URDF)."""
    for fmt in ("toml", "urdf"):
        assert main(["export", str(folder / "m.toml"), "--format", fmt]) == 0
        text = capsys.readouterr().out
        assert "\u202e" not in text and "\x1b" not in text
    m = reconkin.load(folder / "m.toml")
    path = folder / "back.toml"
    reconkin.save(m, path)
    assert reconkin.load(path).name == NAME


def test_map_on_a_terminal_is_escaped(folder):
    """The headline case as a process: bytes on the real stdout and stderr."""
    argv = ["map", str(folder / "m.toml"), "--joints", "2,3", "--grid", "4", "--no-curves",
            "--fix", "0,0,0,0,0.5,0", "-o", out(folder, "x.png")]
    proc = subprocess.run([sys.executable, "-m", "reconkin", *argv], capture_output=True,
                          timeout=300, stdin=subprocess.DEVNULL,
                          env={**os.environ, "MPLBACKEND": "Agg",
                               "PYTHONPATH": str(Path(reconkin.__file__).parents[1])})
    assert proc.returncode == 0, proc.stderr
    for stream in (proc.stdout, proc.stderr):
        assert b"\x1b" not in stream and b"\r" not in stream and b"\xe2\x80\xae" not in stream
    assert proc.stdout.count(b"\n") == 1 and proc.stderr == b""


def test_a_warning_is_one_line(monkeypatch, capsys):
    """A warning that quotes a name (as a failed compiler's does) is one line."""
    from reconkin.cli.commands import machines

    def warn(args):
        warnings.warn(f"reconkin: cannot build {NAME}")
        return 0
    monkeypatch.setattr(machines, "run", warn)
    assert main(["machines"]) == 0
    err = capsys.readouterr().err
    _assert_clean(err)
    assert err == "reconkin: cannot build EVIL\\x1b[31m\\x1b]0;title\\x07\\r\\n\\u202eNAME\n"


# --- joint values and targets --------------------------------------------------------

BAD_VALUES = {
    "complex": (lambda a: a + 1j, "complex128"),
    "complex zero imaginary": (lambda a: a + 0j, "complex128"),
    "bool": (lambda a: np.ones(a.shape, dtype=bool), "bool"),
    "Python bools": (lambda a: np.ones(a.shape, dtype=bool).tolist(), "bool"),
    "object": (lambda a: a.astype(object), "array("),
    "strings": (lambda a: a.astype(str), "array("),
    "a string": (lambda a: "0,0,0,0,0,0", "'0,0,0,0,0,0'"),
}


def _pa10():
    m = reconkin.load("pa10-6c")
    q = np.array([0.1, 0.5, 1.0, 0.2, 0.7, 0.1])
    return m, q, m.fkine(q)


def _entries():
    """``id: (call(m, bad, q, T), builds the bad value from, argument named)``."""
    from reconkin.pictures.drawing import save_animation
    from reconkin.path import follow
    from reconkin.singularity.maps import singularity_map
    return {
        "fkine": (lambda m, b, q, T: m.fkine(b), "q", "q: joint values"),
        "fkine_all": (lambda m, b, q, T: m.fkine_all(b), "q", "q: joint values"),
        "jacobian": (lambda m, b, q, T: m.jacobian(b), "q", "q: joint values"),
        "jacobian task": (lambda m, b, q, T: m.jacobian(b, task="position"), "q",
                          "q: joint values"),
        "fkine_batch": (lambda m, b, q, T: m.fkine_batch(b), "Q", "Q: joint values"),
        "jacobian_batch": (lambda m, b, q, T: m.jacobian_batch(b), "Q", "Q: joint values"),
        "manipulability": (lambda m, b, q, T: m.manipulability(b), "q", "q: joint values"),
        "manipulability batch": (lambda m, b, q, T: m.manipulability(b), "Q",
                                 "q: joint values"),
        "condition_number": (lambda m, b, q, T: m.condition_number(b), "q",
                             "q: joint values"),
        "sigma_min": (lambda m, b, q, T: m.sigma_min(b), "q", "q: joint values"),
        "singular_values": (lambda m, b, q, T: m.singular_values(b), "q",
                            "q: joint values"),
        "ikine": (lambda m, b, q, T: m.ikine(b), "T", "T: pose entries"),
        "ikine q0": (lambda m, b, q, T: m.ikine(T, q0=b), "q", "q0: joint values"),
        "ikine_batch": (lambda m, b, q, T: m.ikine_batch(b), "Ts", "Ts: pose entries"),
        "ikine_batch q0": (lambda m, b, q, T: m.ikine_batch(T[None], q0=b), "q",
                           "q0: joint values"),
        "follow": (lambda m, b, q, T: follow(m, b), "Ts", "poses: pose entries"),
        "follow q0": (lambda m, b, q, T: follow(m, T[None], q0=b), "q", "q0: joint values"),
        "map fixed": (lambda m, b, q, T: singularity_map(m, (2, 3), grid=2, fixed=b), "q",
                      "q: joint values"),
        "animation": (lambda m, b, q, T: save_animation(m, b, "never.gif"), "Q",
                      "Q: joint values"),
        "pinocchio configuration": (lambda m, b, q, T: _configuration(m, b), "q",
                                    "q: joint values"),
    }


def _configuration(m, q):
    pin = pytest.importorskip("pinocchio")
    from reconkin.interop.pinocchio import configuration
    return configuration(pin.buildModelFromXML(m.to_urdf()), q)


@pytest.mark.parametrize("bad", list(BAD_VALUES))
@pytest.mark.parametrize("entry", list(_entries()))
def test_joint_values_and_targets_are_real_numbers(entry, bad):
    m, q, T = _pa10()
    call, source, named = _entries()[entry]
    make, got = BAD_VALUES[bad]
    base = {"q": q, "Q": q[None], "T": T, "Ts": T[None]}[source]
    if bad == "a string" and source != "q":
        make, got = (lambda a: "x", "'x'")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # no ComplexWarning either
        with pytest.raises(MachineError) as err:
            call(m, make(base), q, T)
    text = str(err.value)
    assert f"{named} must be real numbers" in text and got in text, text
    assert "\n" not in text and len(text) < 300, text
    assert not Path("never.gif").exists()


def test_an_object_array_is_named_in_one_line():
    m = reconkin.load("pa10-6c")
    bad = np.array([[1, 2], [3, 4], [5, 6]], dtype=object)
    assert "\n" in repr(bad)
    with pytest.raises(MachineError) as err:
        m.fkine(bad)
    assert str(err.value).endswith("got array([[1, 2], [3, 4], [5, 6]], dtype=object)")
    with pytest.raises(MachineError) as err:
        m.jacobian_batch(np.array([[1, 2], [3, 4]], dtype=object))
    assert "\n" not in str(err.value)


def test_a_machine_error_is_one_line_whatever_it_quotes():
    err = MachineError(f"{NAME}: no such file\nsecond line")
    _assert_clean(str(err))
    assert "\n" not in str(err) and str(err).endswith(r"file\nsecond line")
    assert str(MachineError(str(err))) == str(err)            # escaped once only


def test_real_numbers_still_pass():
    m, q, T = _pa10()
    for good in (q, q.tolist(), q.astype(np.float32), np.array([0, 1, 1, 0, 1, 0])):
        assert np.allclose(m.fkine(good), m.fkine(np.asarray(good, dtype=float)))
    assert m.ikine(T, q0=q).success and m.ikine(T.tolist(), q0=q).success
    assert np.isclose(m.manipulability(q.tolist()), m.manipulability(q))


# --- map and workspace ranges ---------------------------------------------------------

@pytest.mark.parametrize("argv, message", [
    (["--xrange=-1e308,1e308"], "--xrange: LO and HI must be within ±1e+09 deg"),
    (["--yrange=-1e308,1e308"], "--yrange: LO and HI must be within ±1e+09 deg"),
    (["--xrange=0,1e300"], "--xrange: LO and HI must be within ±1e+09 deg"),
    (["--xrange=10,-10"], "--xrange: need LO < HI, got 10, -10"),
    (["--xrange=5,5"], "--xrange: need LO < HI"),
    (["--xrange=nan,1"], "--xrange: LO and HI must be finite, got nan, 1"),
    (["--xrange=-inf,1"], "--xrange: LO and HI must be finite"),
    (["--xrange=1e8,100000000.0000001"], "too close together for 5 distinct values"),
    (["--length=1e-320"], "length (the characteristic length) must be a positive number "
                          "from 1e-12 to 1e+12, got 1e-320"),
    (["--length=1e308"], "from 1e-12 to 1e+12, got 1e+308"),
], ids=lambda a: str(a))
def test_map_ranges_are_one_line(tmp_path, capsys, argv, message):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        status = main(["map", "pa10-6c", "--joints", "2,3", "--grid", "5", "--no-curves",
                       "--fix", "0,0,0,0,0.5,0", *argv, "-o", str(tmp_path / "m.png"),
                       "--csv", str(tmp_path / "m.csv")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err, err
    assert [str(w.message) for w in caught] == []
    assert list(tmp_path.iterdir()) == []



def test_a_bad_length_is_refused_before_the_singular_curves(tmp_path, capsys, monkeypatch):
    """The curves' symbolic work (seconds) is not begun for a --length refused anyway."""
    from reconkin.singularity import conditions

    def begun(*args, **kwargs):
        raise AssertionError("the symbolic work began")
    monkeypatch.setattr(conditions, "singular_conditions", begun)
    status = main(["map", "pa10-6c", "--joints", "2,3", "--grid", "5", "--length=1e308",
                   "-o", str(tmp_path / "m.png")])
    err = capsys.readouterr().err
    assert status == 2 and "from 1e-12 to 1e+12, got 1e+308" in err, err
    assert list(tmp_path.iterdir()) == []

def test_a_translational_axis_is_bounded_by_the_length_limit(tmp_path, capsys):
    assert main(["map", "cnc-fig1b", "--joints", "1,2", "--grid", "3", "--no-curves",
                 "--xrange=-2e12,0", "--yrange=0,1", "-o", str(tmp_path / "m.png")]) == 2
    assert "--xrange: LO and HI must be within ±1e+12, got -2e+12, 0" in capsys.readouterr().err
    assert main(["map", "cnc-fig1b", "--joints", "1,2", "--grid", "3", "--no-curves",
                 "--xrange=-1e12,1e12", "--yrange=0,1", "-o", str(tmp_path / "m.png")]) == 0


def test_check_range_for_the_library():
    from reconkin.singularity.maps import check_range, singularity_map
    assert check_range([-720, 720], "r", rotational=True, grid=200) == (-720.0, 720.0)
    for bad in ([1], [1, 2, 3], "1,2", [True, False], [1j, 2]):
        with pytest.raises(MachineError, match="^r: "):
            check_range(bad, "r", rotational=True)
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match="range of q3: need LO < HI"):
        singularity_map(m, (2, 3), grid=3, fixed=np.zeros(6), ranges=[None, (1, 0)])
    with pytest.raises(MachineError, match="ranges: expected two ranges"):
        singularity_map(m, (2, 3), grid=3, fixed=np.zeros(6), ranges=[(0, 1)])


@pytest.mark.parametrize("argv, message", [
    (["--length=1e-320"], "from 1e-12 to 1e+12, got 1e-320"),
    (["--length=1e308"], "from 1e-12 to 1e+12, got 1e+308"),
    (["--seed=-1"], "seed must be an integer of at least 0, got -1"),
], ids=lambda a: str(a))
def test_workspace_options_are_one_line(tmp_path, capsys, argv, message):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        status = main(["workspace", "pa10-6c", "--samples", "20", *argv, "-o",
                       str(tmp_path / "w.png")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err, err
    assert [str(w.message) for w in caught] == []
    assert list(tmp_path.iterdir()) == []
