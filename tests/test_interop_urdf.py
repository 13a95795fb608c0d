"""URDF export and import: round trips, Pinocchio's and the Robotics Toolbox's own URDF
parsers against reconkin, hostile and bad files, the ``export`` command."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import reconkin
from reconkin import Joint, Machine, MachineError
from reconkin.cli import main
from reconkin.interop.urdf import UNBOUNDED, from_urdf, loads_urdf, to_urdf, urdf_scale

from interop_helpers import (TOL, assert_same_machine, framed_machines, random_q,
                             rel_err, si_pose_jacobian, si_q)

BUILTINS = reconkin.builtin_names()


def back(m: Machine) -> Machine:
    return loads_urdf(to_urdf(m), length_unit=m.length_unit, angle_unit=m.angle_unit)


# --- round trip ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_round_trip(name):
    m = reconkin.load(name)
    b = back(m)
    assert_same_machine(m, b, np.random.default_rng(1), poses=5)
    np.testing.assert_allclose(b.limits, m.limits, rtol=1e-12, atol=1e-12)


@settings(max_examples=15)
@given(framed_machines(), st.booleans(), st.integers(0, 2 ** 32 - 1))
def test_random_round_trip(m, modified, seed):
    """Both conventions: a modified table is exported through its standard
    equivalent and comes back as a machine with the same poses and Jacobians."""
    from reconkin.convention import to_convention
    if modified:
        m = to_convention(m, "modified")
    assert_same_machine(m, back(m), np.random.default_rng(seed))


@pytest.mark.parametrize("unit", ["m", "cm", "in"])
def test_units_and_radians(unit):
    m = replace(reconkin.load("stanford"), length_unit=unit)
    b = loads_urdf(to_urdf(m), length_unit="m")
    scale = urdf_scale(m)
    q = random_q(m, np.random.default_rng(0), 1.0)
    T, J = si_pose_jacobian(m, q, scale)
    assert rel_err(b.fkine(si_q(m, q, scale)), T) < TOL
    assert rel_err(b.jacobian(si_q(m, q, scale)), J) < TOL
    assert b.length_unit == "m" and b.angle_unit == "rad"


def test_recovered_table_is_the_exported_one_for_a_puma():
    """The PUMA 560 comes back with its own table (the equivalent choices of the
    recovery agree with Corke's here)."""
    m = reconkin.load("puma560")
    b = back(m)
    for j, k in zip(m.joints, b.joints):
        assert (j.type, j.qlim) == (k.type, tuple(float(v) for v in k.qlim))
        np.testing.assert_allclose([k.theta, k.d, k.a, k.alpha], [j.theta, j.d, j.a, j.alpha],
                                   atol=1e-9)
    assert b.base is None and b.tool is None


def test_limits_both_ways():
    m = Machine("lim", (Joint("R", qlim=(-90, 45), angle_unit="deg"),
                        Joint("T", a=100, angle_unit="deg"),
                        Joint("T", qlim=(-20, 30), angle_unit="deg"),
                        Joint("R", angle_unit="deg")), length_unit="mm", angle_unit="deg")
    root = ET.fromstring(to_urdf(m))
    kinds = {j.get("name"): j.get("type") for j in root.iter("joint")}
    assert [kinds[f"joint{i}"] for i in range(1, 5)] == ["revolute", "prismatic",
                                                         "prismatic", "continuous"]
    limit2 = next(j for j in root.iter("joint") if j.get("name") == "joint2").find("limit")
    assert float(limit2.get("upper")) == UNBOUNDED
    b = back(m)
    assert [j.qlim for j in b.joints] == [(-90.0, 45.0), None, (-20.0, 30.0), None]


def test_tool_link_and_frames_are_links():
    root = ET.fromstring(reconkin.load("five-axis-head-head").to_urdf())
    links = [link.get("name") for link in root.iter("link")]
    assert links[0] == "world" and links[-1] == "tool"
    assert {f"link{i}" for i in range(6)} <= set(links)


def test_hostile_names_are_escaped():
    name = 'a "quoted" <robot> & \n new line \x01 \x1b[31m'
    m = Machine(name, (Joint("R"),), length_unit="m")
    text = to_urdf(m)
    root = ET.fromstring(text)
    assert root.get("name") == name.replace("\x01", "\ufffd").replace("\x1b", "\ufffd")
    assert loads_urdf(text).name == root.get("name")


def test_from_urdf_file_and_chain_choice(tmp_path):
    path = tmp_path / "pa10.urdf"
    path.write_text(reconkin.load("pa10-6c").to_urdf())
    m = reconkin.load("pa10-6c")
    full = from_urdf(path, length_unit="mm")
    assert_same_machine(m, full, np.random.default_rng(2))
    part = from_urdf(path, base_link="link2", tip_link="link5")
    assert part.n == 3 and part.source.startswith("URDF ")


# --- the peers' own URDF parsers ----------------------------------------------------------

def pinocchio_pose_jacobian(text: str, q_si: np.ndarray):
    pin = pytest.importorskip("pinocchio")
    from reconkin.interop.pinocchio import configuration
    model = pin.buildModelFromXML(text)
    data = model.createData()
    fid = model.getFrameId("tool")
    x = configuration(model, q_si)
    pin.framesForwardKinematics(model, data, x)
    J = pin.computeFrameJacobian(model, data, x, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].homogeneous, np.asarray(J).reshape(6, -1)


def assert_pinocchio_reads_it(m: Machine, rng: np.random.Generator, poses: int = 3) -> None:
    text, scale = to_urdf(m), urdf_scale(m)
    for _ in range(poses):
        q = random_q(m, rng)
        T, J = si_pose_jacobian(m, q, scale)
        Tp, Jp = pinocchio_pose_jacobian(text, si_q(m, q, scale))
        assert rel_err(Tp, T) < TOL and rel_err(Jp, J) < TOL


@pytest.mark.parametrize("name", BUILTINS)
def test_pinocchio_urdf_parser_builtins(name):
    assert_pinocchio_reads_it(reconkin.load(name), np.random.default_rng(3))


@settings(max_examples=12)
@given(framed_machines(), st.booleans(), st.integers(0, 2 ** 32 - 1))
def test_pinocchio_urdf_parser_random(m, modified, seed):
    from reconkin.convention import to_convention
    if modified:
        m = to_convention(m, "modified")
    assert_pinocchio_reads_it(m, np.random.default_rng(seed), poses=2)


def rtb_urdf_robot(tmp_path, m: Machine):
    rtb = pytest.importorskip("roboticstoolbox")
    path = tmp_path / "m.urdf"
    path.write_text(to_urdf(m))
    return rtb.Robot.URDF(str(path))


@pytest.mark.parametrize("name", ["puma560", "stanford", "five-axis-table-table", "iiwa14"])
def test_rtb_urdf_loader(tmp_path, name):
    m = reconkin.load(name)
    robot, scale = rtb_urdf_robot(tmp_path, m), urdf_scale(m)
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = random_q(m, rng)
        T, J = si_pose_jacobian(m, q, scale)
        qs = si_q(m, q, scale)
        assert rel_err(robot.fkine(qs, end="tool").A, T) < TOL
        assert rel_err(robot.jacob0(qs, end="tool"), J) < TOL


@settings(max_examples=5)
@given(framed_machines(max_joints=5), st.integers(0, 2 ** 32 - 1))
def test_rtb_urdf_loader_random(tmp_path_factory, m, seed):
    robot, scale = rtb_urdf_robot(tmp_path_factory.mktemp("u"), m), urdf_scale(m)
    q = random_q(m, np.random.default_rng(seed))
    T, J = si_pose_jacobian(m, q, scale)
    assert rel_err(robot.fkine(si_q(m, q, scale), end="tool").A, T) < TOL
    assert rel_err(robot.jacob0(si_q(m, q, scale), end="tool"), J) < TOL


# --- bad input ----------------------------------------------------------------------------

def chain(*joints: str, links=("a", "b", "c")) -> str:
    body = "".join(f'<link name="{n}"/>' for n in links)
    return f'<robot name="r">{body}{"".join(joints)}</robot>'


def joint(name, parent, child, kind="revolute", extra='<axis xyz="0 0 1"/>'):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{extra}</joint>')


def pair(joint: str) -> str:
    """A robot of the two links a and b joined by ``joint``."""
    return chain(joint, links=("a", "b"))


LAUGHS = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
          '<!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">]>'
          '<robot name="&lol2;"><link name="a"/></robot>')

BAD = {
    "not XML": ("<robot><link name='a'></robot>", "not XML"),
    "not a robot": ("<sdf/>", "not <robot>"),
    "entities": (LAUGHS, "document type declaration"),
    "loop": (chain(joint("j1", "a", "b"), joint("j2", "b", "c"), joint("j3", "c", "b")),
             "two parent joints"),
    "cycle": (chain(joint("j1", "a", "b"), joint("j2", "b", "a")), "loop"),
    "branch": (chain(joint("j1", "a", "b"), joint("j2", "a", "c")), "link 'a' branches"),
    "floating": (pair(joint("j1", "a", "b", "floating")), "joint 'j1': type 'floating'"),
    "planar": (pair(joint("j1", "a", "b", "planar")), "joint 'j1': type 'planar'"),
    "unknown link": (chain(joint("j1", "a", "zz")), "unknown link 'zz'"),
    "no axis": (pair(joint("j1", "a", "b", extra='<axis xyz="0 0 0"/>')), "joint 'j1'"),
    "bad number": (pair(joint("j1", "a", "b", extra='<axis xyz="0 0 one"/>')), "axis"),
    "mimic": (pair(joint("j1", "a", "b", extra='<mimic joint="j0"/>')), "mimic"),
    "no motion": (pair(joint("j1", "a", "b", "fixed")), "no revolute"),
    "joint twice": (chain(joint("j1", "a", "b"), joint("j1", "b", "c")),
                    "joint 'j1' is defined twice"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_is_one_line(case):
    text, words = BAD[case]
    with pytest.raises(MachineError) as info:
        loads_urdf(text)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_unknown_and_misplaced_links():
    text = chain(joint("j1", "a", "b"), joint("j2", "b", "c"))
    with pytest.raises(MachineError, match="tip_link: unknown link 'nope'"):
        loads_urdf(text, tip_link="nope")
    with pytest.raises(MachineError, match="not below base_link 'c'"):
        loads_urdf(text, base_link="c", tip_link="a")
    assert loads_urdf(text, tip_link="b").n == 1


def test_large_file_refused(tmp_path):
    path = tmp_path / "big.urdf"
    path.write_text("<robot>" + " " * (2 << 20) + "</robot>")
    with pytest.raises(MachineError, match="bytes"):
        from_urdf(path)


def test_unit_refused():
    m = replace(reconkin.load("pa10-6c"), length_unit="furlong")
    with pytest.raises(MachineError, match="length unit 'furlong'"):
        to_urdf(m)


# --- the command ---------------------------------------------------------------------------

def test_export_command(tmp_path, capsys):
    assert main(["export", "ur5", "--format", "urdf"]) == 0
    text = capsys.readouterr().out
    assert_same_machine(reconkin.load("ur5"), loads_urdf(text, length_unit="mm"),
                        np.random.default_rng(5))
    out = tmp_path / "ur5.toml"
    assert main(["export", "ur5", "--format", "toml", "-o", str(out)]) == 0
    assert reconkin.load(str(out)) == reconkin.load("ur5")


def test_export_structure_code(capsys):
    assert main(["export", "T90.T90.T0.R-90.R90.R0", "--geometry", "pa10-modules",
                 "--format", "toml"]) == 0
    m = reconkin.loads(capsys.readouterr().out)
    assert m.types == "TTTRRR"


def test_export_refusals(tmp_path, capsys):
    machine = tmp_path / "m.toml"
    reconkin.save(replace(reconkin.load("pa10-6c"), length_unit="furlong"), machine)
    before = machine.read_text()
    out = tmp_path / "out.urdf"
    assert main(["export", str(machine), "--format", "urdf", "-o", str(out)]) == 2
    assert not out.exists()
    assert main(["export", str(machine), "--format", "toml", "-o", str(machine)]) == 2
    assert machine.read_text() == before
    assert main(["export", "R-90.R0.R90.R-90.R90.R0", "--format", "urdf"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 3 and "furlong" in err and "is an input" in err
    assert "--geometry" in err
    assert os.listdir(tmp_path) == ["m.toml"]
