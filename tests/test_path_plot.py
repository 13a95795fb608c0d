"""The plot of a followed path (reconkin.pictures.path_plot, ``reconkin path -o``): R
joints in degrees and T joints in the length unit on axes of their own, every joint
named, a dashed line at each finite limit, a vertical line at each event and at each
pose not reached, poses counted as the text and JSON count them."""

from __future__ import annotations

import json

import numpy as np
import pytest

import reconkin
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.model import Joint
from reconkin.path import PathResult, follow
from reconkin.path_events import KINDS, PathEvent
from reconkin.pictures.figures import agg_figure
from reconkin.pictures.path_plot import (EVENT_STYLES, joint_name, path_figure,
                                         save_path_figure)

PNG = b"\x89PNG\r\n\x1a\n"


def _machine(length_unit="mm"):
    """R (±90°), T ([0, 500]), R without limits."""
    return reconkin.Machine("R T R", (Joint("R", a=100, qlim=(-90, 90), angle_unit="deg"),
                                      Joint("T", qlim=(0, 500), angle_unit="deg"),
                                      Joint("R", a=50, angle_unit="deg")),
                            angle_unit="deg", length_unit=length_unit)


def _result(N=10):
    """A made-up path of 3 joints with one event of each kind and pose 6 not reached."""
    q = np.column_stack([np.linspace(-1.0, 1.0, N), np.linspace(10, 400, N),
                         np.linspace(0, 7, N)])
    events = [PathEvent(2, "branch-change", (1,), "x"), PathEvent(3, "rewind", (3,), "x"),
              PathEvent(4, "limit", (2,), "x"), PathEvent(4, "singular-crossing", (), "x"),
              PathEvent(7, "fast-swing", (3,), "x"), PathEvent(8, "branch-change", (2,), "x")]
    reached = np.ones(N, bool)
    reached[5] = False
    cond = np.linspace(2, 50, N)
    cond[4] = np.inf
    return PathResult("pose", reached, q, np.zeros(N), np.zeros(N), np.zeros(N, int),
                      1 / cond, cond, np.ones((N, 3)), plan="global", events=events)


def _lines(ax, gid):
    """The x of the vertical lines ``gid`` on ``ax``."""
    found = [c for c in ax.collections if c.get_gid() == gid]
    return sorted(float(s[0][0]) for c in found for s in c.get_segments())


def _curves(ax):
    """The joints' curves on ``ax`` (not the limit lines)."""
    return [line for line in ax.get_lines() if not line.get_gid()]


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


@pytest.fixture(scope="module")
def figure():
    return path_figure(_machine(), _result(), agg_figure())


def test_degrees_and_length_units_on_separate_axes(figure):
    axes = figure.axes
    assert [ax.get_ylabel() for ax in axes] == ["condition number", "σ_min",
                                                "R joints [deg]", "T joints [mm]"]
    r = _result()
    R, T = _curves(axes[2]), _curves(axes[3])
    assert [line.get_label() for line in R[:2]] == ["q1", "q3"]
    assert np.allclose(R[0].get_ydata(), np.degrees(r.q[:, 0]))      # rad drawn as deg
    assert np.allclose(R[1].get_ydata(), np.degrees(r.q[:, 2]))
    assert T[0].get_label() == "q2" and np.allclose(T[0].get_ydata(), r.q[:, 1])
    assert axes[0].get_yscale() == "log" and axes[-1].get_xlabel() == "pose (1 = first)"
    assert np.array_equal(R[0].get_xdata(), np.arange(1, 11))        # pose 1 the first


def test_the_length_unit_and_the_panels_follow_the_machine():
    fig = path_figure(_machine(length_unit=""), _result(), agg_figure())
    assert fig.axes[3].get_ylabel() == "T joints [length]"
    m = reconkin.load("pa10-6c")                                       # R joints only
    r = follow(m, m.fkine_batch(np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1],
                                            [0.2, 0.6, 1.1, 0.1, 0.8, 0.2], 4)))
    fig = path_figure(m, r, agg_figure())
    assert [ax.get_ylabel() for ax in fig.axes] == ["condition number", "σ_min",
                                                    "R joints [deg]"]
    assert [t for t in _legend(fig.axes[2]) if t != "limits"] == [
        joint_name(m, i) for i in range(6)]


def test_the_legends_name_every_joint(figure):
    names = _legend(figure.axes[2]) + _legend(figure.axes[3])
    assert sorted(n for n in names if n != "limits") == ["q1", "q2", "q3"]
    assert names.count("limits") == 2         # q1 and q2 have limits, one key per panel


def test_a_dashed_line_at_each_finite_limit(figure):
    limits = {line.get_gid(): (line.get_ydata()[0], line.get_color(), line.get_linestyle())
              for ax in figure.axes for line in ax.get_lines() if line.get_gid()}
    assert sorted(limits) == ["limit:q1:lower", "limit:q1:upper", "limit:q2:lower",
                              "limit:q2:upper"]                      # q3 has no limits
    assert np.isclose(limits["limit:q1:lower"][0], -90)              # in degrees
    assert np.isclose(limits["limit:q2:upper"][0], 500)              # in the length unit
    colour = _curves(figure.axes[2])[0].get_color()
    assert limits["limit:q1:upper"][1:] == (colour, "--")            # the joint's colour


def test_a_line_at_each_event_and_each_pose_not_reached(figure):
    r = _result()
    for ax in figure.axes:
        for kind in KINDS:
            assert _lines(ax, f"event:{kind}") == sorted(
                e.pose + 1 for e in r.events if e.kind == kind), kind
        assert _lines(ax, "unreached") == [6.0]
    assert _legend(figure.axes[0]) == ["not reached", *KINDS]       # the key, by kind
    assert set(EVENT_STYLES) == set(KINDS)
    assert len({style for style in EVENT_STYLES.values()}) == len(KINDS)


def test_a_result_of_another_machine_is_refused():
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match=r"shape \(10, 3\), expected \(N, 6\)") as exc:
        path_figure(m, _result(), agg_figure())
    assert "\n" not in str(exc.value)


def test_pose_base():
    fig = path_figure(_machine(), _result(), agg_figure(), pose_base=0)
    assert _lines(fig.axes[2], "event:rewind") == [3.0]
    assert fig.axes[-1].get_xlabel() == "pose (0 = first)"


def _pole_path(tmp_path):
    """The five-axis pole path of tests/test_path_plan.py as a tool-axis CSV: the
    greedy plan turns C once, where A runs into its limit."""
    m = reconkin.load("five-axis-table-table")
    N = 120
    Q = np.zeros((N, 5))
    Q[:, 0], Q[:, 1] = np.radians(20), np.radians(np.linspace(60, -60, N))
    Q[:, 2], Q[:, 3], Q[:, 4] = np.linspace(-50, 50, N), 20, -30
    Ts = m.fkine_batch(Q)
    path = tmp_path / "pole.csv"
    rows = [",".join(repr(float(v)) for v in (*T[:3, 3], *T[:3, 2])) for T in Ts]
    path.write_text("x,y,z,i,j,k\n" + "\n".join(rows) + "\n")
    return m, Ts, path


def test_cli_plot_marks_the_events_the_text_reports(tmp_path, capsys):
    m, Ts, poses = _pole_path(tmp_path)
    png = tmp_path / "plot.png"
    assert main(["path", "five-axis-table-table", "--poses", str(poses), "--plan",
                 "greedy", "-o", str(png), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:8] == PNG
    told = [(e["pose"], e["kind"]) for e in doc["events"]]
    assert ("branch-change" in [k for _, k in told]) and doc["pose_base"] == 1
    fig = path_figure(m, follow(m, Ts, task="tool-axis", plan="greedy"), agg_figure())
    drawn = sorted((int(x), kind) for kind in KINDS
                   for x in _lines(fig.axes[0], f"event:{kind}"))
    assert drawn == sorted(told)
    assert [ax.get_ylabel() for ax in fig.axes][2:] == ["R joints [deg]", "T joints [mm]"]


@pytest.mark.parametrize("name, words", [
    ("plot.xyz", "expected a file name ending"),
    ("missing/plot.png", "missing"),
])
def test_cli_refuses_a_bad_plot_before_any_work(tmp_path, capsys, name, words):
    _, _, poses = _pole_path(tmp_path)
    out_csv = tmp_path / "out.csv"
    assert main(["path", "five-axis-table-table", "--poses", str(poses),
                 "-o", str(tmp_path / name), "--csv", str(out_csv)]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "-o" in lines[0] and words in lines[0], err
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == ["pole.csv"]


def test_save_path_figure(tmp_path):
    target = tmp_path / "p.svg"
    save_path_figure(_machine(), _result(), target)
    assert target.read_text().lstrip().startswith("<?xml")
    with pytest.raises(MachineError, match="--plot") as exc:
        save_path_figure(_machine(), _result(), tmp_path / "p.txt", option="--plot")
    assert "\n" not in str(exc.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.svg"]
