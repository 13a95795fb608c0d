"""A machine tool drawn as it stands (reconkin.machining.picture,
reconkin.pictures.machine_tool, ``reconkin plot --view machine``): the table and the
head placed by their own axes (a product of exponentials of the axes as described,
not the DH chain), the tool tip relative to the part where the DH machine puts it,
the table's axes moving the table only and the head's the head only."""

from __future__ import annotations

import numpy as np
import pytest

from reconkin.cli import main
from reconkin.machining.machine_tool import (joint_axes, load_machine_tool,
                                             machine_tool_names, to_machine)
from reconkin.machining.picture import machine_tool_scene
from reconkin.pictures.figures import agg_figure
from reconkin.pictures.machine_tool import draw_machine_tool

PNG = b"\x89PNG\r\n\x1a\n"


def _random_q(mt, rng):
    return np.array([rng.uniform(-1.5, 1.5) if a.is_rotary else rng.uniform(-200, 0)
                     for a in joint_axes(mt)])


@pytest.mark.parametrize("family", machine_tool_names())
def test_the_tip_relative_to_the_part_is_the_dh_machines(family):
    mt, rng = load_machine_tool(family), np.random.default_rng(7)
    m = to_machine(mt)
    for _ in range(10):
        q = _random_q(mt, rng)
        s = machine_tool_scene(mt, q)
        to_part = np.linalg.inv(s.part)
        T = m.fkine(q)
        assert np.allclose(to_part[:3, :3] @ s.tip + to_part[:3, 3], T[:3, 3], atol=1e-9)
        assert np.allclose(to_part[:3, :3] @ s.spindle, T[:3, 2], atol=1e-12)
        assert np.isclose(np.linalg.norm(s.gauge - s.tip), mt.tool_length)


def test_each_axis_moves_what_it_says():
    mt = load_machine_tool("table-head-bc")              # joints C, X, Y, Z, B
    home = machine_tool_scene(mt, np.zeros(5))
    turned = machine_tool_scene(mt, np.array([0.5, 0, 0, 0, 0]))         # C: the table
    assert not np.allclose(turned.table, home.table)
    assert np.allclose(turned.gauge, home.gauge) and np.allclose(turned.tip, home.tip)
    moved = machine_tool_scene(mt, np.array([0, 30.0, 0, -50.0, 0]))     # X, Z: the head
    assert np.allclose(moved.table, home.table) and np.allclose(moved.part, home.part)
    assert np.allclose(moved.gauge - home.gauge, [30, 0, -50])
    tilted = machine_tool_scene(mt, np.array([0, 0, 0, 0, np.pi / 2]))   # B about +y
    assert np.allclose(tilted.spindle, [1, 0, 0], atol=1e-12)
    assert np.allclose(home.table.mean(axis=0), [0, 0, 0])               # the C pivot


def test_the_picture_has_the_table_the_spindle_and_the_tool():
    mt = load_machine_tool("head-head-ac")
    s = machine_tool_scene(mt, np.array([10.0, 20, -30, 0.4, 0.5]))
    ax = draw_machine_tool(s, agg_figure().add_subplot(projection="3d"))
    gids = {a.get_gid() for a in ax.collections} | {a.get_gid() for a in ax.get_lines()}
    assert {"table", "spindle", "tool", "axis:C", "axis:A"} <= gids
    tool = [line for line in ax.get_lines() if line.get_gid() == "tool"][0]
    assert np.allclose(np.array(tool.get_data_3d()).T, [s.gauge, s.tip])


def test_plot_view_machine(tmp_path, capsys):
    out = tmp_path / "m.png"
    assert main(["plot", "table-table-ac", "--q", "30,-20,10,20,-100", "--degrees",
                 "--view", "machine", "--dpi", "40", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG
    capsys.readouterr()
    for argv, message in ((["five-axis-table-table", "--q", "0,0,0,0,0"],
                           "is not a machine tool"),
                          (["table-table-ac"], "give --q")):
        assert main(["plot", *argv, "--view", "machine", "-o", str(tmp_path / "x.png")]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.png"]
