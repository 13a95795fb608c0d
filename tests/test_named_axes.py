"""Named axes: a joint's ``name`` in a machine file, kept by every conversion and shown
by every output (tables, text, JSON, CSV columns, plots, path events, the free joints
of a singular target); a bad name is one line naming the file, the joint and the
value, exit status 2, nothing written."""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import pickle

import numpy as np
import pytest

import reconkin
from reconkin import Joint, Machine, MachineError
from reconkin.cli import main
from reconkin.convention import to_convention
from reconkin.frames import rotation_to_rpy
from reconkin.io import dumps, loads

HEAD = 'name = "trunnion"\nlength_unit = "mm"\nangle_unit = "deg"\n'
ROW = '\n[[joints]]\ntype = "{type}"\ntheta = 0\nd = {d}\na = {a}\nalpha = {alpha}\n'
#: A table-table machine of a linear Z and the rotary A and C (C on the table).
ROWS = [dict(type="T", d=0, a=0, alpha=-90), dict(type="R", d=0, a=0, alpha=90),
        dict(type="R", d=10, a=0, alpha=0)]


def machine_text(*names) -> str:
    """The machine file of :data:`ROWS`, joint i named ``names[i]`` (None: no key; a
    str is quoted, anything else written as it is)."""
    text = HEAD
    for row, name in zip(ROWS, names + (None,) * len(ROWS)):
        text += ROW.format(**row)
        if name is not None:
            text += f"name = {json.dumps(name) if isinstance(name, str) else name}\n"
    return text


def named(m: Machine, names) -> Machine:
    """``m`` with its joints named ``names`` (standard machines)."""
    return dataclasses.replace(m, joints=tuple(dataclasses.replace(j, name=n)
                                               for j, n in zip(m.joints, names)))


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def trunnion(tmp_path):
    path = tmp_path / "trunnion.toml"
    path.write_text(machine_text("Z", "A", "C"))
    return path


# --- data and files ---------------------------------------------------------------------

def test_names_read_from_a_file_and_written_back(trunnion, tmp_path, capsys):
    m = reconkin.load(trunnion)
    assert m.joint_names == ("Z", "A", "C") and [j.name for j in m.joints] == ["Z", "A", "C"]
    assert loads(dumps(m)) == m and 'name = "C"' in dumps(m)
    out = tmp_path / "back.toml"
    status, _, _ = run(capsys, "export", trunnion, "--format", "toml", "-o", out)
    assert status == 0 and reconkin.load(out) == m


def test_default_names():
    m = reconkin.load("pa10-6c")
    assert m.joint_names == tuple(f"q{i}" for i in range(1, 7))
    assert all(j.name == "" for j in m.joints) and dumps(m).count("name =") == 1
    partial = loads(machine_text(None, "A"))
    assert partial.joint_names == ("q1", "A", "q3")
    assert Joint("R", name="q1") == Joint("R", name="q1") != Joint("R")


@pytest.mark.parametrize("names, joint, value", [
    (("1A",), 1, "'1A'"),
    (("A-1",), 1, "'A-1'"),
    (("C" * 17,), 1, "'" + "C" * 17 + "'"),
    (("Ä",), 1, "'Ä'"),
    ((None, 5), 2, "5"),
    (("", ), 1, "empty"),
    (("A", "a"), 2, "'a'"),
    (("q2",), 1, "'q2'"),
    ((None, None, "Q1"), 3, "'Q1'"),
])
def test_a_bad_name_in_a_file_is_one_line(tmp_path, capsys, names, joint, value):
    path = tmp_path / "bad.toml"
    text = machine_text(*names)
    path.write_text(text)
    out = tmp_path / "out.urdf"
    status, stdout, err = run(capsys, "export", path, "--format", "urdf", "-o", out)
    assert status == 2 and stdout == "" and not out.exists()
    assert err.count("\n") == 1 and "Traceback" not in err
    lines = text.split("\n")
    line = [i for i, t in enumerate(lines, 1) if t.startswith("name =")][-1]
    assert err.startswith(f"reconkin: error: {path}:{line}: joint {joint}: "), err
    assert value in err


def test_the_library_checks_names_in_one_place():
    rows = [Joint("T"), Joint("R"), Joint("R")]
    with pytest.raises(MachineError, match=r"^joint 2: name 'z' is also the name of joint 1"):
        Machine("m", [dataclasses.replace(rows[0], name="Z"),
                      dataclasses.replace(rows[1], name="z"), rows[2]])
    with pytest.raises(MachineError, match=r"^joint 1: name 'q3' is the default name of "
                                           r"joint 3"):
        Machine("m", [dataclasses.replace(rows[0], name="q3"), *rows[1:]])
    with pytest.raises(MachineError, match="^joint 3: name must be a string, got 7"):
        Machine("m", [*rows[:2], dataclasses.replace(rows[2], name=7)])
    # its own default name and the default of a joint the machine does not have are names
    assert Machine("m", [Joint("R", name="q1"), Joint("R", name="q9")]).joint_names == (
        "q1", "q9")


def test_modified_tables_keep_their_names():
    rows = [Joint("R", a=a, alpha=al, name=n) for a, al, n in ((0, 0, "C"), (5, 1, "A"))]
    m = Machine.from_modified("mdh", rows, length_unit="mm")
    assert m.joint_names == ("C", "A") == tuple(j.name for j in m.modified.joints)
    assert loads(dumps(m)) == m and dumps(m).count("\nname = ") == 2
    std = to_convention(m, "standard")
    assert std.joint_names == ("C", "A")
    assert to_convention(std, "modified").joint_names == ("C", "A")
    assert "C" in str(m).split("\n")[3]
    with pytest.raises(MachineError, match="names of its table's rows differ"):
        dataclasses.replace(m, joints=tuple(dataclasses.replace(j, name="")
                                            for j in m.joints))


def test_pickling_and_equality(trunnion):
    m = reconkin.load(trunnion)
    assert pickle.loads(pickle.dumps(m)) == m and copy.deepcopy(m) == m
    assert hash(copy.deepcopy(m)) == hash(m)
    unnamed = named(m, ["", "", ""])
    assert unnamed != m and unnamed.joint_names == ("q1", "q2", "q3")
    assert np.array_equal(unnamed.fkine([1, 0.2, 0.3]), m.fkine([1, 0.2, 0.3]))


# --- outputs -----------------------------------------------------------------------------

def test_the_machine_table_uses_the_names(trunnion):
    text = str(reconkin.load(trunnion)).split("\n")
    assert text[3].split()[:4] == ["1", "Z", "T", "0"] and "Z" in text[3].split()[4]
    assert text[4].split()[:4] == ["2", "A", "R", "A"]
    assert str(reconkin.load("pa10-6c")).split("\n")[3].split()[:3] == ["1", "R", "q1"]


def test_fk_and_jacobian_use_the_names(trunnion, capsys):
    status, out, _ = run(capsys, "fk", trunnion, "--q", "1,0.2,0.3", "--json")
    data = json.loads(out)
    assert status == 0 and data["joints"] == ["Z", "A", "C"] and data["q"] == [1, 0.2, 0.3]
    unnamed = named(reconkin.load(trunnion), ["", "", ""])
    assert np.allclose(data["pose"], unnamed.fkine([1, 0.2, 0.3]), atol=1e-12)
    status, out, _ = run(capsys, "fk", trunnion, "--q", "1,0.2,0.3")
    assert "at Z = 1, A = 0.2, C = 0.3" in out.split("\n")[0]
    status, out, _ = run(capsys, "jacobian", trunnion, "--q", "1,0.2,0.3")
    assert out.split("\n")[1].split() == ["Z", "A", "C"]
    status, out, _ = run(capsys, "jacobian", trunnion, "--q", "1,0.2,0.3", "--json")
    assert json.loads(out)["joints"] == ["Z", "A", "C"]
    status, out, _ = run(capsys, "fk", "pa10-6c", "--q", "0,0,0,0,0,0", "--json")
    assert json.loads(out)["joints"] == [f"q{i}" for i in range(1, 7)]


def test_ik_uses_the_names(capsys, tmp_path):
    m = named(reconkin.load("five-axis-head-head"), "XYZCA")
    path = tmp_path / "mill.toml"
    reconkin.save(m, path)
    T = m.fkine([100, -50, -200, 0.5, 0.3])
    pose = ",".join(repr(float(v)) for v in np.r_[T[:3, 3], rotation_to_rpy(T[:3, :3])])
    status, out, _ = run(capsys, "ik", path, "--task", "tool-axis", "--pose", pose, "--json")
    assert status == 0 and json.loads(out)["joints"] == list("XYZCA")
    status, out, _ = run(capsys, "ik", path, "--task", "tool-axis", "--pose", pose)
    assert out.split("\n")[1].startswith("X = ")
    status, out, _ = run(capsys, "ik", path, "--task", "tool-axis", "--pose", pose, "--all")
    assert status == 0 and all(", A = " in line for line in out.split("\n")[1:-1])
    status, out, _ = run(capsys, "ik", path, "--task", "tool-axis", "--pose",
                         "0,0,-1000,0,0,0")                  # below Z's travel
    assert status == 1 and "blocked by the joint limits of Z (limit -450 mm" in out


def test_the_free_joints_of_a_singular_target_are_named():
    m = named(reconkin.load("five-axis-head-head"), "XYZCA")
    sols = m.ikine_all(m.fkine([100, -50, -200, 0.5, 0.0]), task="tool-axis")
    assert "C is free" in sols.singular and "q4" not in sols.singular


def _tool_axis_path(tmp_path, m) -> str:
    """A tool-axis path of ``m`` crossing its pole (A = 0), as a CSV file."""
    lines = ["x,y,z,i,j,k"]
    for a in np.linspace(0.3, -0.3, 7):
        T = m.fkine([100, -50, -200, 0.5, a])
        lines.append(",".join(repr(float(v)) for v in np.r_[T[:3, 3], T[:3, 2]]))
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_path_outputs_use_the_names(tmp_path, capsys):
    m = named(reconkin.load("five-axis-head-head"), "XYZCA")
    machine = tmp_path / "mill.toml"
    reconkin.save(m, machine)
    poses, table = _tool_axis_path(tmp_path, m), tmp_path / "out.csv"
    status, out, _ = run(capsys, "path", machine, "--poses", poses, "--csv", table)
    assert status == 0 and "joint travel: X = " in out
    rows = list(csv.reader(table.open()))
    assert rows[0][:7] == ["pose", "reached", "X", "Y", "Z", "C", "A"]
    status, out, _ = run(capsys, "path", machine, "--poses", poses, "--json")
    data = json.loads(out)
    assert data["joints"] == list("XYZCA") and len(data["q"][0]) == 5
    r = reconkin.path.follow(m, reconkin.path.read_poses(poses)[1], task="tool-axis")
    assert r.events and not any(f"q{i}" in e.detail for e in r.events for i in range(1, 6))


def test_path_events_name_the_joints():
    from reconkin.path_events import events
    q = np.array([[0.0, 0.0], [0.0, 3.0]])
    margin, smin = np.full((2, 2), 1.0), np.ones(2)
    rot = np.array([True, True])
    assert events(q, margin, smin, np.full(2, 0.5), rot, names=("C", "A"))[0].detail == \
        "reconfiguration: A +3"
    assert events(q, margin, smin, np.full(2, 0.5), rot)[0].detail == "reconfiguration: q2 +3"


def test_the_path_plot_legend_uses_the_names(tmp_path):
    from reconkin.pictures.path_plot import path_figure
    from reconkin.pictures.figures import agg_figure
    m = named(reconkin.load("five-axis-head-head"), "XYZCA")
    poses = reconkin.path.read_poses(_tool_axis_path(tmp_path, m))[1]
    r = reconkin.path.follow(m, poses, task="tool-axis")
    fig = path_figure(m, r, agg_figure((8, 8), 72))
    texts = {t.get_text() for ax in fig.axes if ax.get_legend() is not None
             for t in ax.get_legend().get_texts()}
    assert set("XYZCA") <= texts and not any(t.startswith("q") for t in texts)


# --- exports -----------------------------------------------------------------------------

def test_urdf_joint_names(trunnion, capsys):
    import xml.etree.ElementTree as ET
    m = reconkin.load(trunnion)
    moving = [j.get("name") for j in ET.fromstring(m.to_urdf()).iter("joint")
              if j.get("type") != "fixed"]
    assert moving == ["Z", "A", "C"]
    unnamed = named(m, ["", "A", ""])
    moving = [j.get("name") for j in ET.fromstring(unnamed.to_urdf()).iter("joint")
              if j.get("type") != "fixed"]
    assert moving == ["joint1", "A", "joint3"]
    back = reconkin.interop.urdf.loads_urdf(m.to_urdf())
    q = [0.01, 0.2, 0.3]
    assert np.allclose(back.fkine(q)[:3, :3], m.fkine([10, 0.2, 0.3])[:3, :3], atol=1e-9)
    for bad in ("base", "joint1_dh", "joint1"):
        clash = named(m, ["", "A", bad])
        with pytest.raises(MachineError, match=rf"joint 3: name '{bad}' is also the name"):
            clash.to_urdf()


def test_pinocchio_joint_names(trunnion):
    m = reconkin.load(trunnion)
    pytest.importorskip("pinocchio")
    model, _ = m.to_pinocchio()
    assert list(model.names)[1:] == ["Z", "A", "C"]


def test_the_table_of_an_ik_solution_uses_the_names():
    m = reconkin.load("table-table-ac")
    sol = m.ikine(m.fkine([0.3, 0.2, 10, 20, -30]), task="tool-axis")
    rows = str(sol).splitlines()[3:]
    assert [r.split()[0] for r in rows] == ["C", "A", "X", "Y", "Z"]
    assert sol.joints == m.joint_names
