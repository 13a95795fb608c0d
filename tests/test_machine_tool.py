"""Machine tools described by their axes: the file, its errors, and the exact DH machine,
compared with an independent model made of plain rotations and translations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.cli import main
from reconkin.machining.machine_tool import (Axis, MachineTool, axis_names, joint_axes,
                                             load_machine_tool, loads_machine_tool,
                                             machine_tool_names, to_machine)

SHIPPED = ("head-head-ac", "table-head-bc", "table-table-ac", "table-table-bc")
POSITION_TOL = 1e-9          # mm
AXIS_TOL = 1e-12


# --- the independent model: each axis's motion in machine coordinates at home --------


def rotation(u, degrees) -> np.ndarray:
    """Rodrigues' formula: the rotation by ``degrees`` about the unit vector ``u``."""
    u = np.asarray(u, float)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    t = math.radians(degrees)
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def motion(axis: Axis, value: float) -> np.ndarray:
    """The rigid motion of the member the axis moves, machine coordinates at home."""
    T = np.eye(4)
    if axis.type == "rotary":
        R, p = rotation(axis.direction, value), np.array(axis.pivot)
        T[:3, :3], T[:3, 3] = R, p - R @ p
    else:
        T[:3, 3] = value * np.array(axis.direction)
    return T


def reference(mt: MachineTool, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """Tool tip and tool axis (tip towards spindle) in the part frame."""
    part, head = np.eye(4), np.eye(4)
    for axis in mt.axes:                       # each side from the bed outwards
        if axis.moves == "table":
            part = part @ motion(axis, values[axis.name])
        else:
            head = head @ motion(axis, values[axis.name])
    part[:3, 3] += part[:3, :3] @ np.array(mt.part_zero)
    s = np.array(mt.spindle_direction)
    tip = head[:3, :3] @ (np.array(mt.gauge_point) - mt.tool_length * s) + head[:3, 3]
    R = part[:3, :3].T
    return R @ (tip - part[:3, 3]), R @ (head[:3, :3] @ s)


def random_values(mt: MachineTool, rng) -> dict:
    out = {}
    for axis in mt.axes:
        lo, hi = axis.limits or (-400.0, 400.0)
        out[axis.name] = rng.uniform(max(lo, -400), min(hi, 400))
    return out


def joint_vector(mt: MachineTool, values: dict) -> np.ndarray:
    return np.array([math.radians(values[a.name]) if a.type == "rotary" else values[a.name]
                     for a in joint_axes(mt)])


def worst_errors(mt: MachineTool, samples: int, seed: int) -> tuple[float, float]:
    machine, rng = to_machine(mt), np.random.default_rng(seed)
    worst_p = worst_z = 0.0
    for _ in range(samples):
        values = random_values(mt, rng)
        tip, axis = reference(mt, values)
        T = machine.fkine(joint_vector(mt, values))
        worst_p = max(worst_p, float(np.abs(T[:3, 3] - tip).max()))
        worst_z = max(worst_z, float(np.abs(T[:3, 2] - axis).max()))
    return worst_p, worst_z


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_families_are_exact(name):
    assert name in machine_tool_names()
    worst_p, worst_z = worst_errors(load_machine_tool(name), 300, 1)
    assert worst_p < POSITION_TOL and worst_z < AXIS_TOL


def random_machine_tool(rng, n_axes: int) -> MachineTool:
    """A machine in general position: random directions, pivots, sides, kinds; some
    axes parallel or crossing their neighbour."""
    axes = []
    for i in range(n_axes):
        rotary = rng.random() < 0.6
        direction = rng.normal(size=3)
        pivot = rng.uniform(-500, 500, 3)
        if axes and rng.random() < 0.3:         # parallel to (or on) the previous axis
            direction = np.array(axes[-1].direction) * rng.choice([-1, 1])
            if rng.random() < 0.5 and axes[-1].pivot is not None:
                pivot = np.array(axes[-1].pivot) + rng.uniform(-1, 1) * direction
        elif axes and axes[-1].pivot is not None and rng.random() < 0.3:
            pivot = np.array(axes[-1].pivot)    # crossing the previous axis
        direction = direction / np.linalg.norm(direction)
        axes.append(Axis(name=f"U{i}", type="rotary" if rotary else "linear",
                         moves=str(rng.choice(["table", "head"])), direction=direction,
                         pivot=pivot if rotary else None))
    s = rng.normal(size=3)
    return MachineTool(name="random", axes=axes, gauge_point=rng.uniform(-500, 500, 3),
                       spindle_direction=s / np.linalg.norm(s),
                       tool_length=rng.uniform(0, 200), part_zero=rng.uniform(-300, 300, 3))


def test_machines_in_general_position_are_exact():
    rng = np.random.default_rng(7)
    worst_p = worst_z = 0.0
    for trial in range(60):
        mt = random_machine_tool(rng, int(rng.integers(1, 8)))
        p, z = worst_errors(mt, 20, trial)
        worst_p, worst_z = max(worst_p, p), max(worst_z, z)
    assert worst_p < POSITION_TOL and worst_z < AXIS_TOL


def test_a_tilt_by_hand():
    """A = 90 on the A/C trunnion, by hand: the part zero (50 mm above the C face, the A
    axis 120 mm below it) turns to y = -170, z = -120; the tip, at z = 500, is then at
    (0, 620, -170) in the part frame, the tool axis along the part's +y."""
    mt = load_machine_tool("table-table-ac")
    T = to_machine(mt).fkine([0, math.pi / 2, 0, 0, 0])
    assert np.allclose(T[:3, 3], [0, 620, -170], atol=1e-9)
    assert np.allclose(T[:3, 2], [0, 1, 0], atol=1e-12)


def test_joint_order_names_and_limits():
    mt = load_machine_tool("table-table-ac")
    assert axis_names(mt) == ("C", "A", "X", "Y", "Z")
    m = to_machine(mt)
    assert m.types == "RRTTT" and m.length_unit == "mm"
    assert m.joints[1].qlim == (-130, 130) and m.joints[0].qlim is None
    assert [a.max_velocity for a in joint_axes(mt)][:2] == [14400, 9000]
    assert axis_names(load_machine_tool("head-head-ac")) == ("X", "Y", "Z", "C", "A")


def test_load_by_name_path_and_in_reconkin(tmp_path):
    text = (reconkin.io.Path(reconkin.__file__).parent / "machine_tools"
            / "table-head-bc.toml").read_text()
    path = tmp_path / "mill.toml"
    path.write_text(text)
    assert load_machine_tool(path) == load_machine_tool("table-head-bc")
    assert reconkin.load(str(path)) == to_machine(load_machine_tool("table-head-bc"))
    assert reconkin.load("table-head-bc") == reconkin.load(str(path))
    m = reconkin.load("table-table-bc")
    assert reconkin.loads(reconkin.dumps(m)) == m          # the DH equivalent as a file


GOOD = '''[machine_tool]
name = "t"
units = "mm"

[[axes]]
name = "C"
type = "rotary"
moves = "table"
direction = [0, 0, 1]
pivot = [0, 0, 0]

[[axes]]
name = "Z"
type = "linear"
moves = "head"
direction = [0, 0, 1]
limits = [-100, 0]

[spindle]
gauge_point = [0, 0, 300]
direction = [0, 0, 1]

[tool]
length = 50
'''

BAD = [
    (('pivot = [0, 0, 0]', 'pivot = [0, 0, 0]\nspeed = 3'), ":11: axis 'C': unknown key 'speed'"),
    (('direction = [0, 0, 1]\npivot', 'direction = [0, 0, 0]\npivot'),
     ":9: axis 'C': 'direction' is the zero vector"),
    (('direction = [0, 0, 1]\nlimits', 'direction = [0, 0, 2]\nlimits'),
     ":16: axis 'Z': 'direction' must be a unit vector"),
    (('pivot = [0, 0, 0]\n', ''), ":7: axis 'C': a rotary axis needs 'pivot'"),
    (('limits = [-100, 0]', 'limits = [0, -100]'), ":17: axis 'Z': 'limits' must be [lo, hi]"),
    (('limits = [-100, 0]', 'limits = [-100, 0]\npivot = [1, 2, 3]'),
     ":18: axis 'Z': a linear axis has no 'pivot'"),
    (('name = "Z"', 'name = "c"'), ":13: axis 'c': duplicate name"),
    (('type = "linear"', 'type = "prismatic"'), ":14: axis 'Z': 'type' must be"),
    (('moves = "head"', 'moves = "spindle"'), ":15: axis 'Z': 'moves' must be"),
    (('name = "Z"', 'name = "Z axis"'), ":13: axis 2: 'name' must be a letter"),
    (('length = 50', 'length = -5'), ":24: [tool]: 'length' must be 0 or more"),
    (('[spindle]\ngauge_point = [0, 0, 300]\n', '[spindle]\n'),
     ":19: [spindle]: missing key 'gauge_point'"),
    (('units = "mm"', 'units = "furlong"'), ":3: [machine_tool]: 'units' must be"),
    (('[tool]', '[fixture]'), "unknown table 'fixture'"),
    (('gauge_point = [0, 0, 300]', 'gauge_point = [0, 0, nan]'), "'gauge_point' must be"),
    (('name = "t"', 'name = "t"\n[[joints]]'), "unknown table 'joints'"),
]


@pytest.mark.parametrize("edit, message", BAD)
def test_bad_values_are_one_line_naming_file_line_axis_key(edit, message):
    text = GOOD.replace(*edit, 1)
    assert text != GOOD
    with pytest.raises(MachineError) as info:
        loads_machine_tool(text, "mill.toml")
    text = str(info.value)
    assert text.startswith("mill.toml") and message in text and "\n" not in text


def test_the_good_file_loads():
    mt = loads_machine_tool(GOOD, "mill.toml")
    assert mt.tool_length == 50 and mt.part_zero == (0, 0, 0)
    assert to_machine(mt).fkine([0.3, -20])[:3, 3] == pytest.approx([0, 0, 230])


def test_directions_are_normalised_within_the_tolerance():
    text = GOOD.replace('direction = [0, 0, 1]\npivot', 'direction = [0, 0.7071068, 0.7071068]\npivot')
    axis = loads_machine_tool(text).axes[0]
    assert np.linalg.norm(axis.direction) == pytest.approx(1, abs=1e-15)
    with pytest.raises(MachineError, match="unit vector"):
        loads_machine_tool(text.replace("0.7071068", "0.7071"))


def test_unknown_shipped_name_lists_them():
    with pytest.raises(MachineError, match="table-table-ac"):
        load_machine_tool("table-table-xy")


def test_data_classes_check_their_values():
    with pytest.raises(MachineError, match="axis 'B': a rotary axis needs 'pivot'"):
        Axis("B", "rotary", "head", (0, 1, 0))
    x = Axis("X", "linear", "head", (1, 0, 0))
    with pytest.raises(MachineError, match="duplicate name"):
        MachineTool("m", (x, x), (0, 0, 0), (0, 0, 1))


# --- the command line -------------------------------------------------------------


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_export_shows_the_dh_equivalent(tmp_path, capsys):
    path = tmp_path / "mill.toml"
    path.write_text(GOOD)
    status, out, err = run(capsys, "export", str(path), "--format", "toml")
    assert status == 0 and err == ""
    assert reconkin.loads(out) == to_machine(loads_machine_tool(GOOD))
    status, out, _ = run(capsys, "export", "table-table-ac", "--format", "toml")
    assert status == 0 and "[[joints]]" in out


def test_cli_fk_of_a_machine_tool(capsys):
    status, out, err = run(capsys, "fk", "table-table-ac", "--q", "0,90,0,0,0",
                           "--degrees", "--json")
    assert status == 0, err
    pose = np.array(json.loads(out)["pose"])
    assert np.allclose(pose[:3, 3], [0, 620, -170], atol=1e-9)


def test_cli_bad_machine_tool_one_line_nothing_written(tmp_path, capsys):
    path = tmp_path / "mill.toml"
    path.write_text(GOOD.replace("direction = [0, 0, 1]\nlimits", "direction = [1, 1, 0]\n"
                                 "limits"))
    target = tmp_path / "out.toml"
    status, out, err = run(capsys, "export", str(path), "--format", "toml", "-o",
                           str(target))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and f"{path}:16: axis 'Z': 'direction'" in err
    assert not target.exists()
    status, _, err = run(capsys, "fk", str(path), "--q", "0,0")
    assert status == 2 and err.count("\n") == 1 and "Traceback" not in err


def test_cli_machines_lists_the_machine_tools(capsys):
    status, out, _ = run(capsys, "machines", "--json")
    rows = {r["name"]: r for r in json.loads(out)["machines"]}
    assert status == 0 and set(SHIPPED) <= set(rows)
    assert rows["head-head-ac"]["types"] == "TTTRR"
