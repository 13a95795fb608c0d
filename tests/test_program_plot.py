"""The plot of a posted program (reconkin.pictures.program_plot, ``reconkin post
--plot``): rotary axes in degrees and linear axes in the length unit on panels of their
own, each named by its axis word, a dashed line at each finite limit, the tip feed, a
vertical line at each event; and ``reconkin workspace --task``."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import reconkin
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.machining.post import PostEvent, post
from reconkin.pictures.figures import agg_figure
from reconkin.pictures.program_plot import (PROGRAM_EVENT_STYLES, program_figure,
                                            tip_feed)
from reconkin.pictures.workspace import workspace_points
from reconkin.singularity.measures import manipulability, sigma_min

PNG = b"\x89PNG\r\n\x1a\n"
N = 61


def _stroke():
    """A stroke on the table-table built-in whose tool axis tilts from −40° to 40°,
    passing 0.1° beside the vertical (the pole)."""
    t = np.linspace(-1, 1, N)
    tilt = np.radians(40) * t
    P = np.stack([60 * t, np.full(N, 10.0), 150 + 5 * np.cos(t)], 1)
    A = np.stack([np.sin(tilt), np.full(N, 0.002), np.cos(tilt)], 1)
    return P, A / np.linalg.norm(A, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def posted():
    m = reconkin.load("five-axis-table-table")
    P, A = _stroke()
    r = post(m, P, A)
    return m, r, P, program_figure(m, r, agg_figure())


def _lines(ax, gid):
    """The x of the vertical lines ``gid`` on ``ax``."""
    return sorted(float(s[0][0]) for c in ax.collections if c.get_gid() == gid
                  for s in c.get_segments())


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_degrees_and_lengths_on_separate_panels_named_by_the_axis_words(posted):
    m, r, _, fig = posted
    rot, lin, feed = fig.axes
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "rotary axes [deg]", "linear axes [mm]", "tip feed [mm/min]"]
    assert r.names == ("C", "A", "X", "Y", "Z") and m.joint_names[0] == "q1"
    assert {"C", "A", "limits", "pole"} <= set(_legend(rot))
    assert {"X", "Y", "Z", "limits"} <= set(_legend(lin))
    curves = {line.get_label(): line for line in rot.get_lines() if not line.get_gid()}
    assert np.allclose(curves["C"].get_ydata(), np.degrees(r.q[:, 0]))   # rad as deg
    assert np.array_equal(curves["C"].get_xdata(), np.arange(1, len(r.q) + 1))
    z = [line for line in lin.get_lines() if line.get_label() == "Z"][0]
    assert np.allclose(z.get_ydata(), r.q[:, 4])
    assert fig.axes[-1].get_xlabel() == "block (1 = first)"


def test_a_dashed_line_at_each_finite_limit(posted):
    m, r, _, fig = posted
    gids = [line.get_gid() for ax in fig.axes for line in ax.get_lines()
            if str(line.get_gid()).startswith("limit:")]
    assert len(gids) == int(np.isfinite(m.limits).sum()) == 10
    assert "limit:A:upper" in gids and "limit:q2:upper" not in gids
    upper = [line for line in fig.axes[0].get_lines() if line.get_gid() == "limit:A:upper"]
    assert np.allclose(upper[0].get_ydata(), np.degrees(m.limits[1, 1]))
    assert upper[0].get_linestyle() == "--"


def test_an_event_line_per_event_on_every_panel(posted):
    _, r, _, fig = posted
    poles = [e for e in r.events if e.kind == "pole"]
    assert len(poles) == 1
    for ax in fig.axes:
        assert _lines(ax, "event:pole") == [poles[0].first + 1.0]


def test_the_tip_feed_is_the_programmed_feed_in_either_mode(posted):
    """The default feed (1000 mm/min), from the CL points at each block's source
    (not the forward kinematics the plot uses), for G93 and G94 blocks alike."""
    m, r, P, fig = posted
    cut = np.array(r.motion) == "G1"
    assert r.inverse[cut].any() and np.isnan(r.feed[~cut]).all()
    cl = np.stack([np.interp(r.source, np.arange(N), P[:, k]) for k in range(3)], 1)
    chord = np.linalg.norm(np.diff(cl, axis=0), axis=1)
    f = tip_feed(m, r)
    assert np.allclose(f[1:][cut[1:]], chord[cut[1:]] / r.time[1:][cut[1:]], rtol=1e-4)
    assert np.allclose(f[cut], 1000.0, rtol=1e-4) and np.isnan(f[~cut]).all()
    assert "G93: tip path / time" in _legend(fig.axes[2])


def test_every_kind_of_event_and_a_stretch_shaded():
    m = reconkin.load("five-axis-table-table")
    M = 12
    kinds = list(PROGRAM_EVENT_STYLES)
    events = [PostEvent(k, 2 * i, 2 * i + (k == "pole") * 3, ("C",), "x")
              for i, k in enumerate(kinds)]
    r = SimpleNamespace(q=np.zeros((M, 5)), motion=("G0",) + ("G1",) * (M - 1),
                        feed=np.full(M, 500.0), inverse=np.zeros(M, bool),
                        time=np.full(M, 0.01), names=("C", "A", "X", "Y", "Z"),
                        events=events)
    fig = program_figure(m, r, agg_figure())
    for i, k in enumerate(kinds):
        assert _lines(fig.axes[1], f"event:{k}") == [2 * i + 1.0]
    assert [p.get_gid() for p in fig.axes[0].patches] == ["stretch:pole"]
    assert set(kinds) <= set(_legend(fig.axes[0]))
    with pytest.raises(MachineError, match="shape"):
        program_figure(m, SimpleNamespace(**{**vars(r), "q": np.zeros((M, 4))}),
                       agg_figure())


def _cl(tmp_path):
    P, A = _stroke()
    path = tmp_path / "stroke.csv"
    path.write_text("x,y,z,i,j,k\n" + "".join(
        ",".join(f"{v:.9f}" for v in (*p, *a)) + "\n" for p, a in zip(P, A)))
    return path


def test_post_writes_the_plot(tmp_path, capsys):
    cl = _cl(tmp_path)
    status = main(["post", "five-axis-table-table", "--cl", str(cl), "-o",
                   str(tmp_path / "p.ngc"), "--plot", str(tmp_path / "p.png")])
    assert status == 0, capsys.readouterr().err
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG
    assert (tmp_path / "p.ngc").read_text().rstrip().endswith("M2")


@pytest.mark.parametrize("plot, message", [
    ("p.txt", "--plot "), ("missing/p.png", "--plot "), ("p.ngc", "--plot "),
    ("p.png/", "--plot ")])
def test_a_bad_plot_path_is_one_line_and_nothing_written(tmp_path, capsys, plot,
                                                         message):
    cl = _cl(tmp_path)
    out = "p.png" if plot == "p.ngc" else "p.ngc"          # the plot over the program
    plot = "p.png" if plot == "p.ngc" else plot
    status = main(["post", "five-axis-table-table", "--cl", str(cl), "-o",
                   str(tmp_path / out), "--plot", str(tmp_path) + "/" + plot])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stroke.csv"]


def test_workspace_of_the_tool_axis_task(tmp_path, capsys):
    m = reconkin.load("five-axis-head-head")
    Q, _, pose = workspace_points(m, 200, seed=1)
    Q2, _, tool = workspace_points(m, 200, seed=1, task="tool-axis")
    assert np.array_equal(Q, Q2)
    assert np.allclose(pose, manipulability(m, Q))           # the default as it was
    assert np.allclose(tool, manipulability(m, Q, task="tool-axis"))
    assert np.abs(tool - pose).max() > 0.1
    _, _, smin = workspace_points(m, 200, seed=1, task="tool-axis", measure="sigma-min")
    assert np.allclose(smin, sigma_min(m, Q, task="tool-axis"))
    out = tmp_path / "w.png"
    assert main(["workspace", "five-axis-head-head", "--samples", "200", "--dpi", "30",
                 "--task", "tool-axis", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG and "of the tool-axis task" in capsys.readouterr().out
    with pytest.raises(MachineError, match="unknown task"):
        workspace_points(m, 10, task="volume")
