"""When the compiled solver cannot be had (a compiler that fails, a machine of more
joints than it takes), ``ik`` and ``path`` solve with the Python iteration and say so
in one warning line; ``backend="c"`` still refuses."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.ik import ikine, ikine_batch
from reconkin import kernels
from reconkin.ik.compiled import MAX_JOINTS

HEAD = 'name = "long"\nlength_unit = "mm"\nangle_unit = "deg"\n'
JOINT = '\n[[joints]]\ntype = "R"\ntheta = 0\nd = 1\na = 2\nalpha = 90\n'
LONG = MAX_JOINTS + 8


def _spawn(*argv, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "reconkin", *map(str, argv)],
                          capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL, env=dict(os.environ, **env))


def _failing_compiler(tmp_path) -> dict:
    """The environment of a compiler that fails on every file, and an empty cache."""
    cc = tmp_path / "broken-cc"
    cc.write_text("#!/bin/sh\necho 'cc: internal error' >&2\nexit 1\n")
    cc.chmod(0o755)
    return {"CC": str(cc), "RECONKIN_CACHE_DIR": str(tmp_path / "cache")}


def _warning(err: str, *parts: str) -> None:
    """``err`` is one warning line of the solver that names each of ``parts`` (and,
    for a machine with a closed form, one of the closed form's library)."""
    lines = err.splitlines()
    solver = [x for x in lines if x.startswith("reconkin: no compiled solver")]
    closed = [x for x in lines if x.startswith("reconkin: no compiled closed form")]
    assert len(solver) == 1 and len(closed) <= 1 and len(lines) == 1 + len(closed), err
    assert "Traceback" not in err
    for part in parts:
        assert part in solver[0], err


def test_ik_with_a_failing_compiler_solves_in_python(tmp_path):
    m = reconkin.load("pa10-6c")
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    T = m.fkine(q)
    x, y, z = T[:3, 3].tolist()
    pose = f"{x!r},{y!r},{z!r},0.1,0.2,0.3"
    run = _spawn("ik", "pa10-6c", "--pose", pose, "--json", env=_failing_compiler(tmp_path))
    assert run.returncode == 0, run.stderr
    _warning(run.stderr, "6 joints", "failed with status 1", "Python iteration")
    answer = json.loads(run.stdout)
    target = reconkin.frames.pose_from_xyzrpy(x, y, z, 0.1, 0.2, 0.3)
    assert answer["success"]
    assert np.allclose(m.fkine(answer["q"]), target, rtol=0, atol=1e-3)
    expected = ikine(m, target, backend="reference").q
    assert np.allclose(answer["q"], expected, rtol=0, atol=1e-9)


def test_path_of_a_machine_beyond_the_compiled_solver(tmp_path):
    machine = tmp_path / "long.toml"
    machine.write_text(HEAD + JOINT * LONG)
    m = reconkin.load(machine)
    a = np.random.default_rng(1).uniform(-1, 1, LONG)
    Q = np.linspace(a, a + 0.05, 3)
    P = m.fkine_batch(Q)[:, :3, 3]
    poses = tmp_path / "p.csv"
    poses.write_text("x,y,z\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in P.tolist()))
    run = _spawn("path", machine, "--poses", poses, "--json",
                 env={"RECONKIN_CACHE_DIR": str(tmp_path / "cache")})
    assert run.returncode == 0, run.stderr
    _warning(run.stderr, f"{LONG} joints", f"1 to {MAX_JOINTS} joints")
    answer = json.loads(run.stdout)
    assert answer["reached"] == [True] * 3
    assert np.abs(m.fkine_batch(answer["q"])[:, :3, 3] - P).max() < 1e-4


def test_auto_warns_once_and_c_still_refuses(monkeypatch):
    kernels.clear_cache()             # what the process could not build is forgotten too
    m = reconkin.loads(HEAD + JOINT * LONG)
    T = m.fkine(np.full(LONG, 0.1))
    with pytest.raises(MachineError, match=f"takes 1 to {MAX_JOINTS} joints"):
        ikine(m, T, backend="c")
    with pytest.warns(RuntimeWarning, match=f"no compiled solver for {LONG} joints") as got:
        first = ikine(m, T, seeds=256)
    assert len(got) == 1 and first.success
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = ikine(reconkin.loads(HEAD + JOINT * LONG), T, seeds=256)
        batch = ikine_batch(m, np.stack([T, T]), seeds=256)
    assert np.array_equal(again.q, first.q)
    assert batch.success.all()


_SELECT = """
import numpy as np, reconkin
from reconkin.catalogue import structures
from reconkin.select import sweep
codes = [s.code for s in list(structures(types="RRR", family="robot"))[:2]]
line = reconkin.load("pa10-6c").fkine_batch(np.zeros((2, 6)))
r = sweep("pa10-modules", line, "pose", codes, workers=1, progress=False)
print(r.summary.statuses.get("ok", 0), len(r.failed))
"""


def test_select_says_in_its_own_process_that_python_solves(tmp_path):
    """The fallback warning of a sweep reaches its user once (in the workers it would
    be lost in their stderr), and every structure is still evaluated."""
    env = _failing_compiler(tmp_path)
    calls = tmp_path / "calls"
    Path(env["CC"]).write_text(f"#!/bin/sh\necho \"$*\" >> {calls}\n"
                               "echo 'cc: internal error' >&2\nexit 1\n")
    run = subprocess.run([sys.executable, "-c", _SELECT], capture_output=True, text=True,
                         timeout=300, stdin=subprocess.DEVNULL, env=dict(os.environ, **env))
    assert run.returncode == 0, run.stderr
    said = [line for line in run.stderr.splitlines() if "no compiled solver" in line]
    assert len(said) == 1 and "failed with status 1" in said[0], run.stderr
    assert run.stdout.split() == ["2", "0"]
    builds = [line for line in calls.read_text().splitlines() if "--version" not in line]
    # each library tried once, here, not again in the worker: the solver's and the
    # closed form's
    assert len(builds) == len(set(builds)) == 2, builds
