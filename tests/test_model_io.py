"""Machines and machine files: construction, round trips, and every bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given

import reconkin
from reconkin import Joint, Machine, MachineError
from strategies import machines


def test_builtins_listed_and_loadable():
    assert set(reconkin.builtin_names()) >= {"pa10-6c", "cnc-fig1b"}
    assert reconkin.load("pa10-6c").types == "RRRRRR"
    assert reconkin.load("cnc-fig1b").types == "TTTRRR"
    for name in reconkin.builtin_names():
        assert "Filiposka" in reconkin.load(name).source


def test_paper_tables():
    """Fig. 1 of the paper, row by row (theta, d, a, alpha in degrees and mm)."""
    pa10 = [(0, 317, 0, -90), (-90, 0, 450, 0), (90, 0, 0, 90), (0, 480, 0, -90),
            (0, 0, 0, 90), (0, 70, 0, 0)]
    cnc = [(90, 4715.22, 0, 90), (90, 2714.59, 0, 90), (0, 0, 0, 0), (180, -2664.68, 0, -90),
           (0, 0, 0, 90), (0, -281.25, 0, 0)]
    for name, table in (("pa10-6c", pa10), ("cnc-fig1b", cnc)):
        m = reconkin.load(name)
        assert [(j.theta, j.d, j.a, j.alpha) for j in m.joints] == table


@given(machines())
def test_toml_round_trip_exact(m):
    assert reconkin.loads(reconkin.dumps(m)) == m


def test_save_and_load_file(tmp_path):
    m = reconkin.load("cnc-fig1b")
    path = tmp_path / "cnc.toml"
    reconkin.save(m, path)
    assert reconkin.load(path) == m
    assert reconkin.load(str(path)).fkine([1, 2, 3, 0.1, 0.2, 0.3]) == pytest.approx(
        m.fkine([1, 2, 3, 0.1, 0.2, 0.3]))


def test_radian_file_equals_degree_file():
    m = reconkin.load("pa10-6c")
    rad = Machine(m.name, tuple(Joint(j.type, math.radians(j.theta), j.d, j.a,
                                      math.radians(j.alpha), "rad") for j in m.joints),
                  m.source, m.length_unit, "rad")
    q = np.array([0.3, 0.2, -0.1, 0.5, 0.4, -0.6])
    assert np.allclose(rad.jacobian(q), m.jacobian(q), rtol=1e-13, atol=1e-10)
    assert not rad.symbolic_jacobian().atoms(__import__("sympy").Float)


@pytest.mark.parametrize("bad, message", [
    (dict(type="X"), "'type' must be 'R' or 'T'"),
    (dict(theta="a"), "'theta' must be a number"),
    (dict(d=float("inf")), "'d' must be finite"),
    (dict(alpha=True), "'alpha' must be a number"),
])
def test_bad_joint(bad, message):
    kwargs = dict(type="R", theta=0.0, d=0.0, a=0.0, alpha=0.0) | bad
    with pytest.raises(MachineError, match=message.replace("'", "'?")):
        Joint(**kwargs)


def test_machine_needs_joints_and_one_unit():
    with pytest.raises(MachineError, match="no joints"):
        Machine("empty", ())
    with pytest.raises(MachineError, match="angle unit"):
        Machine("mixed", (Joint("R", angle_unit="deg"),), angle_unit="rad")


@pytest.mark.parametrize("q, message", [
    ([0.0] * 5, "expected 6 joint values"),
    ([[0.0] * 6], "expected 6 joint values"),
    ([0, 0, 0, 0, 0, float("nan")], "must be finite"),
    (["a"] * 6, "must be real numbers"),
    ([True] * 6, "must be real numbers"),
    (None, "must be real numbers"),
    ([1j] * 6, "must be real numbers"),
    ([[1.0], [1.0, 2.0]], "must be numbers"),
])
def test_bad_q(q, message):
    with pytest.raises(MachineError, match=message):
        reconkin.load("pa10-6c").jacobian(q)


def test_bad_method_and_frame():
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match="unknown method 'rne'"):
        m.jacobian(np.zeros(6), method="rne")
    with pytest.raises(MachineError, match="unknown frame 'tool'"):
        m.jacobian(np.zeros(6), frame="tool")
    with pytest.raises(MachineError, match="unknown geometry"):
        m.symbolic_jacobian(geometry="exact")


GOOD = """name = "two"
length_unit = "mm"
angle_unit = "deg"

[[joints]]
type = "R"
theta = 0
d = 1
a = 2
alpha = 90

[[joints]]
type = "T"
theta = 0
d = 0
a = 0
alpha = 0
"""


@pytest.mark.parametrize("text, message", [
    (GOOD.replace('type = "T"', 'type = "X"'), r"bad\.toml:13: joint 2: 'type' must be 'R' or 'T', got 'X'"),
    (GOOD.replace("a = 2", "a = \"two\""), r"bad\.toml:9: joint 1: 'a' must be a number"),
    (GOOD.replace("a = 2", "a = nan"), r"bad\.toml:9: joint 1: 'a' must be finite"),
    (GOOD.replace("a = 2", "a = inf"), r"bad\.toml:9: joint 1: 'a' must be finite"),
    (GOOD.replace("d = 1\n", ""), r"bad\.toml:5: joint 1: missing key 'd'"),
    (GOOD.replace("d = 1\n", "d = 1\nlength = 3\n"), r"bad\.toml:9: joint 1: unknown key 'length'"),
    (GOOD.replace('name = "two"\n', ""), r"bad\.toml: missing key 'name'"),
    (GOOD.replace('name = "two"', 'name = ""'), r"bad\.toml:1: 'name' must be a non-empty string"),
    (GOOD.replace('angle_unit = "deg"', 'angle_unit = "grad"'), r"bad\.toml:3: 'angle_unit' must be 'deg' or 'rad'"),
    (GOOD.replace('name = "two"', 'name = "two"\ncolour = "red"'), r"bad\.toml:2: unknown key 'colour'"),
    (GOOD.split("[[joints]]")[0], r"bad\.toml: missing key 'joints'"),
    (GOOD.replace("alpha = 90", "alpha = 90 ]"), r"bad\.toml: TOML syntax error: .*line 10"),
    (GOOD.split("[[joints]]")[0] + "joints = []\n", r"bad\.toml: no joints"),
])
def test_bad_machine_file(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(MachineError, match=message):
        reconkin.load(path)


def test_missing_and_unknown():
    with pytest.raises(MachineError, match="nope.toml: no such file"):
        reconkin.load("nope.toml")
    with pytest.raises(MachineError, match="unknown machine 'puma'"):
        reconkin.load("puma")


def test_unreadable_file(tmp_path):
    path = tmp_path / "dir.toml"
    path.mkdir()
    with pytest.raises(MachineError, match="dir.toml: cannot read"):
        reconkin.load(path)


def test_machine_error_is_value_error():
    assert issubclass(MachineError, ValueError)
