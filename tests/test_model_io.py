"""Machines and machine files: construction, round trips, and every bad input."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reconkin
from reconkin import Joint, Machine, MachineError
from reconkin.model import MAX_ANGLE, MAX_JOINTS, MAX_LENGTH
from strategies import machines

# Any text a UTF-8 file can hold: control characters, quotes, backslashes, non-ASCII
# (lone surrogates cannot be encoded, and are refused: test_lone_surrogates_refused).
texts = st.text(st.characters(blacklist_categories=("Cs",)), max_size=30)
awkward = st.lists(st.sampled_from(['"', "\\", "\\u0041", "'''", '"""', "\n", "\r\n", "\r",
                                    "\t", "\x00", "\x1b", "\x7f", "\x85", "\u2028", "é",
                                    "Ω", "\U0001f916", "# not a comment", "[[joints]]",
                                    "a = 1", " "]), max_size=8).map("".join)
strings = st.one_of(texts, awkward, st.tuples(texts, awkward).map("".join))


def numbers_in(bound: float):
    return st.one_of(st.floats(-bound, bound, allow_nan=False),
                     st.integers(-int(bound), int(bound)))


@st.composite
def awkward_machines(draw) -> Machine:
    """Machines whose strings hold anything encodable and whose values reach the limits."""
    unit = draw(st.sampled_from(["deg", "rad"]))
    n = draw(st.integers(1, 4))
    joints = tuple(Joint(draw(st.sampled_from("RT")), theta=draw(numbers_in(MAX_ANGLE)),
                         d=draw(numbers_in(MAX_LENGTH)), a=draw(numbers_in(MAX_LENGTH)),
                         alpha=draw(numbers_in(MAX_ANGLE)), angle_unit=unit)
                   for _ in range(n))
    name = draw(strings.filter(lambda s: s.strip()))
    return Machine(name, joints, source=draw(strings), length_unit=draw(strings),
                   angle_unit=unit)


def test_builtins_listed_and_loadable():
    assert set(reconkin.builtin_names()) >= {"pa10-6c", "cnc-fig1b"}
    assert reconkin.load("pa10-6c").types == "RRRRRR"
    assert reconkin.load("cnc-fig1b").types == "TTTRRR"
    for name in ("pa10-6c", "cnc-fig1b"):
        assert "Filiposka" in reconkin.load(name).source
    for name in reconkin.builtin_names():            # every built-in cites its source
        assert reconkin.load(name).source.strip()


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


@given(awkward_machines())
def test_toml_round_trip_of_awkward_strings_and_values(m):
    text = reconkin.dumps(m)
    assert reconkin.loads(text) == m
    assert not any(ord(c) < 0x20 and c != "\n" for c in text)    # every control escaped
    assert text.count("\n[[joints]]\n") == m.n                   # no table injected


def test_save_round_trip_of_control_characters(tmp_path):
    m = Machine('a "quoted" \\ name\n[[joints]]\x00\x1b', (Joint("R"),),
                source="line 1\r\nline 2\u2028\U0001f916", length_unit="µm")
    path = tmp_path / "m.toml"
    reconkin.save(m, path)
    assert reconkin.load(path) == m
    assert len(path.read_text(encoding="utf-8").split("\n")) == 4 + 7 + 1


@pytest.mark.parametrize("field", ["name", "source", "length_unit"])
def test_lone_surrogates_refused(field):
    kwargs = dict(name="m", source="", length_unit="mm") | {field: "bad \ud800 text"}
    with pytest.raises(MachineError, match=f"'{field}' holds a lone surrogate"):
        Machine(kwargs.pop("name"), (Joint("R"),), **kwargs)


@pytest.mark.parametrize("make, message", [
    (lambda: reconkin.loads(None), "must be a str, got NoneType"),
    (lambda: reconkin.loads(b"name = 1"), "must be a str, got bytes"),
    (lambda: reconkin.load(None), "got NoneType"),
    (lambda: reconkin.load(3), "got int"),
    (lambda: Machine("x", None), "'joints' must be a sequence of Joint, got NoneType"),
    (lambda: Machine("x", 5), "'joints' must be a sequence of Joint, got int"),
    (lambda: Machine("x", "RR"), "'joints' must be a sequence of Joint, got str"),
    (lambda: Machine("x", [Joint("R")], source=None), "'source' must be a string"),
    (lambda: Machine("x", [Joint("R")], source=3), "'source' must be a string"),
    (lambda: Machine("x", [Joint("R")], length_unit=["mm"]), "'length_unit' must be a string"),
    (lambda: Machine("x", [Joint("R")], angle_unit=["deg"]), "'angle_unit' must be"),
    (lambda: Machine("x", [Joint("R")] * (MAX_JOINTS + 1)), f"at most {MAX_JOINTS}"),
    (lambda: Joint(["R"]), "'type' must be 'R' or 'T'"),
    (lambda: Joint("R", d=10 ** 400), "'d' must be finite and within"),
    (lambda: Joint("R", a=-2e12), "'a' must be finite and within"),
    (lambda: Joint("R", alpha=2e9, angle_unit="deg"), "'alpha' must be finite and within"),
    (lambda: Joint("R", theta=-1e300), "'theta' must be finite and within"),
    (lambda: reconkin.save(reconkin.load("pa10-6c"), None), "path must be a str"),
    (lambda: reconkin.save("pa10-6c", "x.toml"), "expected a Machine, got str"),
    (lambda: reconkin.dumps(None), "expected a Machine"),
])
def test_wrong_argument_types_give_machine_error(make, message):
    with pytest.raises(MachineError, match=re.escape(message)):
        make()


@pytest.mark.parametrize("call", [
    lambda m: m.jacobian(np.zeros(6), method=["vector"]),
    lambda m: m.jacobian(np.zeros(6), frame={"base"}),
    lambda m: m.jacobian(np.zeros(6), backend=["auto"]),
    lambda m: m.jacobian(np.zeros(6), method=None),
    lambda m: m.jacobian_batch(np.zeros((2, 6)), method=["vector"]),
    lambda m: m.jacobian_batch(np.zeros((2, 6)), backend=["numpy"]),
    lambda m: m.fkine_batch(np.zeros((2, 6)), backend=["numpy"]),
])
def test_unhashable_options_give_machine_error(call):
    with pytest.raises(MachineError):
        call(reconkin.load("pa10-6c"))


def test_batch_too_large_for_memory_refused_before_allocating():
    m = reconkin.load("pa10-6c")
    Q = np.broadcast_to(np.zeros(6), (10 ** 12, 6))      # no memory of its own
    with pytest.raises(MachineError, match=r"batch of 1000000000000 poses needs .* GiB"):
        m.jacobian_batch(Q)
    with pytest.raises(MachineError, match="GiB"):
        m.fkine_batch(Q)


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
    ([[1.0], [1.0, 2.0]], "must be real numbers"),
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
