"""Path following (reconkin.path): warm starts, jumps, measures, CSV reading, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import reconkin
from reconkin.cli import main
from reconkin.errors import MachineError
from reconkin.path import follow, read_poses


def _line(m, count=20):
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.6, 0.7, 1.3, 0.4, 1.0, 0.3], count)
    return Q, m.fkine_batch(Q)


def test_follow_smooth_path():
    m = reconkin.load("pa10-6c")
    Q, Ts = _line(m)
    r = follow(m, Ts, q0=Q[0])
    assert r.reached.all() and r.jumps == [] and r.reachable_fraction == 1.0
    F = m.fkine_batch(r.q)
    assert np.abs(F[:, :3, 3] - Ts[:, :3, 3]).max() < 1e-3
    assert np.allclose(r.joint_travel, np.abs(np.diff(r.q, axis=0)).sum(axis=0))
    assert (r.condition >= 1).all() and (r.sigma_min > 0).all()
    assert np.isinf(r.margin).all()                 # no limits on the PA10
    assert np.isfinite(r.worst_condition)
    s = r.summary()
    assert s["reached"] == len(Ts)


def test_follow_reports_jumps_and_unreached():
    m = reconkin.load("pa10-6c")
    Q, Ts = _line(m, 6)
    far = Ts.copy()
    far[3, :3, 3] = [9000.0, 0.0, 0.0]              # beyond the reach
    r = follow(m, far, q0=Q[0], task="position", restarts=1)
    assert not r.reached[3] and r.reached[[0, 1, 2]].all()
    assert r.reachable_fraction < 1
    r = follow(m, Ts, q0=Q[0], jump_angle=1e-4)     # every step is a "jump"
    assert r.jumps == list(range(1, 6))


def test_follow_limits_margin():
    m = reconkin.load("five-axis-head-head")
    lim = m.limits
    Q = np.linspace(lim.mean(axis=1) - 0.1 * np.ptp(lim, axis=1) / 2,
                    lim.mean(axis=1) + 0.1 * np.ptp(lim, axis=1) / 2, 10)
    r = follow(m, m.fkine_batch(Q), task="tool-axis", q0=Q[0])
    assert r.reached.all()
    assert (r.margin >= 0).all() and np.isfinite(r.margin).all()


def _write(tmp_path, text, name="p.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_read_poses(tmp_path):
    task, Ts = read_poses(_write(tmp_path, "x,y,z,roll,pitch,yaw\n1,2,3,0,0,90\n"),
                          degrees=True)
    assert task == "pose" and np.allclose(Ts[0, :3, 0], [0, 1, 0])
    task, Ts = read_poses(_write(tmp_path, "x, y, z\n1,2,3\n\n4,5,6\n"))
    assert task == "position" and Ts.shape == (2, 4, 4)
    task, Ts = read_poses(_write(tmp_path, "x,y,z,i,j,k\n1,2,3,0,0,-2\n"))
    assert task == "tool-axis" and np.allclose(Ts[0, :3, 2], [0, 0, -1])


@pytest.mark.parametrize("text, message", [
    ("", "empty"),
    ("a,b,c\n1,2,3\n", "line 1: header"),
    ("x,y,z\n1,2\n", "line 2: expected 3"),
    ("x,y,z\n1,2,3\n1,oops,3\n", "line 3, column 2 \\(y\\)"),
    ("x,y,z\n1,2,inf\n", "line 2, column 3 \\(z\\).*not finite"),
    ("x,y,z,i,j,k\n1,2,3,0,0,0\n", "line 2, columns 4-6"),
    ("x,y,z\n", "no poses"),
])
def test_read_poses_bad(tmp_path, text, message):
    with pytest.raises(MachineError, match=message) as exc:
        read_poses(_write(tmp_path, text))
    assert "\n" not in str(exc.value)


def test_cli_path(tmp_path, capsys):
    m = reconkin.load("pa10-6c")
    Q, Ts = _line(m, 8)
    rows = "\n".join(",".join(f"{v:.9f}" for v in T[:3, 3]) for T in Ts)
    poses = _write(tmp_path, "x,y,z\n" + rows + "\n")
    png, out_csv = tmp_path / "plot.png", tmp_path / "out.csv"
    assert main(["path", "pa10-6c", "--poses", str(poses), "-o", str(png), "--csv",
                 str(out_csv), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["task"] == "position" and data["summary"]["reachable_fraction"] == 1.0
    assert png.stat().st_size > 0 and out_csv.read_text().count("\n") == 9
    # an output that is an input is refused, and nothing is written
    before = poses.read_text()
    assert main(["path", "pa10-6c", "--poses", str(poses), "--csv", str(poses)]) == 2
    assert poses.read_text() == before
    assert main(["path", "pa10-6c", "--poses", str(tmp_path / "none.csv")]) == 2
    far = _write(tmp_path, "x,y,z\n9000,0,0\n", "far.csv")
    assert main(["path", "pa10-6c", "--poses", str(far), "--json"]) == 1
    capsys.readouterr()


def test_cli_refuses_a_task_the_file_cannot_give(tmp_path, capsys):
    """A position-only CSV cannot give pose targets, nor take --degrees; a plot file
    name matplotlib cannot write is refused before any work."""
    from reconkin.cli import main
    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z\n500,0,800\n")
    for argv, words in ((["--task", "pose"], "gives position targets only"),
                        (["--degrees"], "has no angles"),
                        (["-o", str(tmp_path / "x.xyz")], "expected a file name ending")):
        assert main(["path", "pa10-6c", "--poses", str(poses), *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]
