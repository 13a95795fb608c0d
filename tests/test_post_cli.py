"""``reconkin post`` and ``reconkin verify`` as a user runs them: an APT file in, a
program out that the verifier accepts on each shipped machine-tool family; a damaged
program refused; bad input one line, exit 2, nothing written."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from reconkin.cli import main
from reconkin.machining.gcode import read_program
from reconkin.machining.machine_tool import joint_axes, load_machine_tool, to_machine


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def stroke(tmp_path_factory):
    """An APT program: a stroke whose tool axis tilts from −40° to 40°, passing 0.1°
    beside the vertical (the C axis of every shipped family)."""
    n = 120
    t = np.linspace(-1, 1, n)
    tilt = np.radians(40) * t
    P = np.stack([60 * t, 10 * np.ones(n), 5 + 5 * np.cos(t)], 1)
    A = np.stack([np.sin(tilt), 0.002 * np.ones(n), np.cos(tilt)], 1)
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    path = tmp_path_factory.mktemp("post") / "stroke.apt"
    lines = ["PARTNO/STROKE", "UNITS/MM", "MULTAX/ON", "RAPID"]
    lines += [f"GOTO/{p[0]:.6f},{p[1]:.6f},{p[2]:.6f},{a[0]:.9f},{a[1]:.9f},{a[2]:.9f}"
              + ("" if k else "\nFEDRAT/800,MMPM") for k, (p, a) in enumerate(zip(P, A))]
    path.write_text("\n".join(lines + ["END", "FINI"]) + "\n")
    return path, P, A


@pytest.mark.parametrize("family", ["table-table-ac", "head-head-ac", "table-head-bc"])
def test_post_then_verify(capsys, tmp_path, stroke, family):
    cl, P, A = stroke
    out_file = tmp_path / "p.ngc"
    status, out, err = run(capsys, "post", family, "--cl", cl, "-o", out_file,
                           "--csv", tmp_path / "p.csv", "--json")
    assert status == 0, err
    doc = json.loads(out)
    mt = load_machine_tool(family)
    names = [a.name for a in joint_axes(mt)]
    assert doc["axes"] == names and doc["summary"]["points_in"] == len(P)
    assert [e["kind"] for e in doc["events"]].count("pole") == 1
    text = out_file.read_text()
    assert text.splitlines()[1] == "G21 G90 G94" and text.rstrip().endswith("M2")
    words = {w[0] for line in text.splitlines()[2:-1] for w in line.split()
             if not w.startswith("(")}
    assert set(names) <= words <= set(names) | {"G", "F"}
    m = to_machine(mt)
    prog = read_program(text, names, [r.rot for r in m.dh])
    F = m.fkine_batch(prog.q)                        # the block ends, CL points first
    k = np.flatnonzero(np.linalg.norm(F[:, None, :3, 3] - P[None], axis=2).min(1) < 1e-3)
    assert len(k) >= len(P)                          # every point is a block end
    header = (tmp_path / "p.csv").read_text().splitlines()[0]
    assert header.startswith("block,motion," + ",".join(
        f"{n} [{'deg' if a.is_rotary else 'mm'}]" for n, a in zip(names, joint_axes(mt))))
    status, out, err = run(capsys, "verify", family, out_file, "--cl", cl, "--json")
    assert status == 0, out
    v = json.loads(out)
    assert v["summary"]["ok"] and v["summary"]["max_distance_mm"] <= 0.01
    assert v["summary"]["max_end_distance_mm"] <= 1e-3


def test_verify_refuses_a_program_off_the_path(capsys, tmp_path, stroke):
    cl, P, A = stroke
    good = tmp_path / "p.ngc"
    assert run(capsys, "post", "table-table-ac", "--cl", cl, "-o", good)[0] == 0
    lines = good.read_text().splitlines()
    k = len(lines) // 2
    lines[k] += " Z10"                              # the last Z of a block counts
    bad = tmp_path / "bad.ngc"
    bad.write_text("\n".join(lines) + "\n")
    status, out, _ = run(capsys, "verify", "table-table-ac", bad, "--cl", cl)
    assert status == 1 and "NOT ok" in out.splitlines()[0]


def _refused(capsys, tmp_path, *argv, message):
    before = sorted(os.listdir(tmp_path))
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == "" and err.count("\n") == 1, (status, out, err)
    assert message in err, err
    assert sorted(os.listdir(tmp_path)) == before
    return err


def test_bad_input_is_one_line_and_nothing_written(capsys, tmp_path, stroke):
    cl, P, A = stroke
    broken = tmp_path / "broken.apt"
    broken.write_text("GOTO/1,2,3\nGOTO/1,2,x,0,0,1\n")
    out_file = tmp_path / "p.ngc"
    _refused(capsys, tmp_path, "post", "table-table-ac", "--cl", broken, "-o", out_file,
             message="broken.apt:2")
    _refused(capsys, tmp_path, "post", "pa10-6c", "--cl", cl, "-o", out_file,
             message="post needs a five-axis machine")
    _refused(capsys, tmp_path, "post", "table-table-ac", "--cl", broken, "-o", broken,
             message="broken.apt")                  # the output is an input
    _refused(capsys, tmp_path, "post", "table-table-ac", "--cl", cl, "-o", out_file,
             "--cone", "-1", message="--cone must be a positive number")
    _refused(capsys, tmp_path, "post", "table-table-ac", "--cl", cl, "-o", out_file,
             "--branch", "A+", "--q0", "0,0,0,0,0", message="--q0 and --branch")
    program = tmp_path / "hand.ngc"
    program.write_text("G21 G90\nG0 X0 Y0 Z0 A0 Q1\n")
    _refused(capsys, tmp_path, "verify", "table-table-ac", program, "--cl", cl,
             message="hand.ngc:2: Q1: Q is not an axis of the machine")
    assert math.isfinite(len(P))
