"""Pictures of machines: ``Machine.plot``, ``reconkin plot`` (still, path, GIF) and
``reconkin workspace``: files written, not trivial, equal axis scales, R and T joints
drawn differently, bad input refused in one line with nothing written."""

from __future__ import annotations

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

import reconkin  # noqa: E402
from reconkin.pictures import drawing  # noqa: E402
from reconkin.cli import main  # noqa: E402
from reconkin.errors import MachineError  # noqa: E402
from reconkin import Joint, Machine  # noqa: E402


def _assert_png_ok(path, min_bytes=5000):
    """The PNG exists, is not tiny, and has many colours (not one blank colour)."""
    assert path.stat().st_size > min_bytes
    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200
    flat = img[..., :3].reshape(-1, 3)
    assert len(np.unique(np.round(flat * 255).astype(int), axis=0)) > 50
    return img


@pytest.fixture
def path_csv(tmp_path):
    t = np.linspace(0, 1, 8)
    rows = [f"{500 + 150 * np.cos(6.28 * s)},{150 * np.sin(6.28 * s)},{600 + 50 * s}"
            for s in t]
    p = tmp_path / "path.csv"
    p.write_text("x,y,z\n" + "\n".join(rows) + "\n")
    return p


def test_machine_plot_equal_scale_and_glyphs():
    m = reconkin.load("cnc-fig1b")                      # T, T, T, R, R, R
    ax = m.plot([100, 50, 200, 0.3, 0.4, 0])
    spans = [hi - lo for lo, hi in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    assert max(spans) - min(spans) < 1e-9 * max(spans)
    assert tuple(ax.get_box_aspect() / ax.get_box_aspect()[0]) == (1, 1, 1)
    # three T joints as boxes of 6 faces, three R joints as cylinder surfaces
    gids = [c.get_gid() for c in ax.collections]
    assert gids.count("joint T") == 3 and gids.count("joint R") == 3
    import matplotlib.pyplot as plt
    plt.close("all")


def test_world_frames_end_at_the_tool_pose():
    m = reconkin.load("five-axis-head-head")           # base and tool placements
    q = [100, -50, -200, 0.5, 0.3]
    F = drawing.world_frames(m, q)
    assert np.allclose(F[-1], m.fkine(q))
    base = reconkin.frames.placement_matrix(m.base.xyz, m.base.rpy_rad(m.angle_unit))
    assert np.allclose(F[0], base) and np.allclose(F[m.n + 1], np.eye(4))
    assert np.allclose(F[1:m.n + 1], base @ m.fkine_all(q)[1:])


def test_plot_png_and_svg(tmp_path, capsys):
    out = tmp_path / "pa10.png"
    assert main(["plot", "pa10-6c", "--q", "0,30,60,0,45,0", "--degrees", "-o", str(out)]) == 0
    _assert_png_ok(out)
    svg = tmp_path / "cnc.svg"
    assert main(["plot", "cnc-fig1b", "--q", "100,50,200,0.3,0.4,0", "-o", str(svg)]) == 0
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "</svg>" in text and len(text) > 10_000
    assert "pa10.png" in capsys.readouterr().out


def test_plot_with_a_path_and_gif(tmp_path, path_csv, capsys):
    still = tmp_path / "still.png"
    assert main(["plot", "pa10-6c", "--path", str(path_csv), "-o", str(still)]) == 0
    _assert_png_ok(still)
    gif = tmp_path / "move.gif"
    assert main(["plot", "pa10-6c", "--path", str(path_csv), "--frames", "4",
                 "-o", str(gif)]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 4 and im.size[0] > 200
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(3)
        last = np.asarray(im.convert("RGB"))
    assert (first != last).any()                         # the machine moved
    assert "4 frames along 8 poses" in capsys.readouterr().out


def test_frame_indices_are_capped_and_keep_the_ends():
    k = drawing.frame_indices(1000, 7)
    assert len(k) == 7 and k[0] == 0 and k[-1] == 999
    assert drawing.frame_indices(3).tolist() == [0, 1, 2]


def test_workspace_picture(tmp_path, capsys):
    out = tmp_path / "ws.png"
    assert main(["workspace", "pa10-6c", "--samples", "400", "-o", str(out)]) == 0
    _assert_png_ok(out)
    out2 = tmp_path / "ws2.png"
    assert main(["workspace", "five-axis-head-head", "--samples", "300", "--measure",
                 "sigma-min", "-o", str(out2)]) == 0
    _assert_png_ok(out2)


def test_workspace_points_respect_the_limits():
    m = reconkin.load("five-axis-head-head")           # every joint has limits
    Q, P, w = drawing.workspace_points(m, 200, seed=3)
    lim = m.limits
    assert (Q >= lim[:, 0]).all() and (Q <= lim[:, 1]).all()
    assert np.allclose(P, m.fkine_batch(Q, backend="reference")[:, :3, 3])
    assert np.allclose(w[:5], [m.manipulability(q) for q in Q[:5]])


@pytest.mark.parametrize("argv, message", [
    (["plot", "pa10-6c", "-o", "{d}/x.gif"], "an animation follows a path"),
    (["plot", "pa10-6c", "--q", "1,2", "-o", "{d}/x.png"], "has 6 joints"),
    (["plot", "pa10-6c", "--q", "0,0,0,0,0,nan", "-o", "{d}/x.png"], "not finite"),
    (["plot", "pa10-6c", "--q", "0,0,0,0,0,0", "-o", "{d}/x.txt"], "expected a file name"),
    (["plot", "pa10-6c", "-o", "{d}/x.png"], "give --q"),
    (["plot", "pa10-6c", "--q", "0,0,0,0,0,0", "--path-degrees", "-o", "{d}/x.png"],
     "--path-degrees goes with --path"),
    (["plot", "pa10-6c", "--path", "{d}/none.csv", "-o", "{d}/x.png"], "no such file"),
    (["plot", "pa10-6c", "--q", "0,0,0,0,0,0", "-o", "{d}/nofolder/x.png"], "does not exist"),
    (["plot", "pa10-6c", "--q", "0,0,0,0,0,0", "-o", "{d}"], "is a directory"),
    (["workspace", "pa10-6c", "--samples", "0", "-o", "{d}/w.png"], "--samples"),
    (["workspace", "pa10-6c", "--length", "-1", "-o", "{d}/w.png"], "--length"),
    (["workspace", "no-such-machine", "-o", "{d}/w.png"], "no-such-machine"),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, argv, message):
    argv = [a.format(d=tmp_path) for a in argv]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_an_output_that_is_an_input_is_refused(tmp_path, path_csv, capsys):
    machine = tmp_path / "m.toml"
    reconkin.save(reconkin.load("pa10-6c"), machine)
    data = machine.read_bytes()
    for target, extra in ((machine, ["--q", "0,0,0,0,0,0"]), (path_csv, [])):
        link = tmp_path / "link.png"
        link.unlink(missing_ok=True)
        link.symlink_to(target)                       # another spelling of the input
        assert main(["plot", str(machine), *extra, "--path", str(path_csv), "-o",
                     str(link)]) == 2
        assert "is an input of this command" in capsys.readouterr().err
    assert machine.read_bytes() == data


def test_hostile_machine_name_in_the_title(tmp_path):
    m = Machine("<script>alert('x')</script>\n$\\frac{1}{0}$\x1b[31m",
                (Joint("R", a=1.0), Joint("T", alpha=1.0)), length_unit="mm")
    out = tmp_path / "h.png"
    drawing.save_picture(m, [0.3, 0.2], out)           # no mathtext error, one line
    _assert_png_ok(out, 2000)


def test_library_refusals():
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError):
        drawing.draw(m, [0, 0, 0], None)
    with pytest.raises(MachineError, match="path"):
        drawing.draw(m, [0] * 6, path=[[0, 0]])
    with pytest.raises(MachineError, match="samples"):
        drawing.workspace_points(m, 0)
    with pytest.raises(MachineError, match="measure"):
        drawing.workspace_points(m, 10, measure="volume")
    import matplotlib.pyplot as plt
    plt.close("all")


def test_broken_pipe_is_quiet(tmp_path):
    out = tmp_path / "p.png"
    cmd = (f"{sys.executable} -m reconkin plot pa10-6c --q 0,0,0,0,0,0 -o {out} | head -c 1")
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True)
    assert r.stderr == "" and out.exists()
