"""bench/numeric.py and bench/selection.py run (tiny N, ``--quick``) so that they cannot rot;
they are not timing tests.

The peers (Pinocchio, the Robotics Toolbox; the ``bench`` extra) are used if they are
installed and reported as skipped, with the reason, if not.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"

pytestmark = pytest.mark.slow       # a benchmark process: about 15 s


def peers_installed() -> dict:
    return {name: importlib.util.find_spec(module) is not None
            for name, module in (("pinocchio", "pinocchio"), ("rtb", "roboticstoolbox"))}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    env = {**os.environ, "RECONKIN_CACHE_DIR": str(tmp_path_factory.mktemp("bench-cache"))}
    run = subprocess.run([sys.executable, str(BENCH / "numeric.py"), "--quick", "--json"],
                         capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


def test_quick_run_covers_both_machines(report):
    assert report["quick"] is True
    assert [r["key"] for r in report["results"]] == ["pa10-6c", "cnc-fig1b"]
    for res in report["results"]:
        whats = {row["what"] for row in res["rows"]}
        keys = [(row["what"], row["N"]) for row in res["rows"]]
        assert len(keys) == len(set(keys))                # one row per measurement and N
        assert "reconkin m.jacobian(q, backend='reference')" in whats
        assert "reconkin m.jacobian_batch(Q, backend='numpy')" in whats
        assert {"reconkin batch numpy", "reconkin single numpy"} <= res["errors"].keys()
        assert max(res["errors"].values()) < 1e-9
        assert res["memory"]["numpy"]["ratio"] > 1.0
        compiled = "reconkin m.jacobian_batch(Q, backend='c')" in whats
        assert compiled != ("reconkin c" in res["skipped"])      # measured or explained
        assert res["fresh"]["no-compiler"]["sympy"] is False     # the array reference
        assert res["fresh"]["reconkin"]["compiled"] is compiled  # on disk: from call 1


def test_peers_measured_or_skipped_with_reason(report):
    installed = peers_installed()
    for res in report["results"]:
        whats = {row["what"] for row in res["rows"]}
        pin = "pinocchio.computeFrameJacobian"
        if installed["pinocchio"]:
            assert pin in whats and pin in res["errors"]         # timed and checked
            (own,) = [row for row in res["rows"] if row["what"] == pin]
            assert own["vs_pinocchio"] == pytest.approx(1.0)
            seconds = {row["what"]: row["seconds"] for row in res["rows"]}
            assert all(row["vs_pinocchio"]
                       == pytest.approx(seconds[row["against"]] / row["seconds"])
                       for row in res["rows"])
            fkine = [r for r in res["rows"] if r["what"] == "reconkin m.fkine(q)"]
            assert all(r["against"].startswith("pinocchio.framesForwardKinematics")
                       for r in fkine)
            assert all(r["against"] == pin for r in res["rows"] if r["N"] > 1)
        else:
            assert "pip install pin" in res["skipped"][pin]
            assert all(row["vs_pinocchio"] is None for row in res["rows"])
        for key in ("rtb.ETS.jacob0", "rtb.DHRobot.jacob0"):
            if installed["rtb"]:
                assert key in whats and res["errors"][key] < 1e-9    # timed and checked
            else:
                assert "roboticstoolbox-python" in res["skipped"][key]


def test_select_bench_quick_run():
    """bench/selection.py --quick: a tiny sweep on 1 and 2 workers, projected to all."""
    run = subprocess.run([sys.executable, str(BENCH / "selection.py"), "--quick", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(run.stdout)
    assert report["quick"] is True and report["poses"] == 20
    assert [(r["what"], r["workers"]) for r in report["rows"]] == [("local", 1), ("local", 2)]
    for r in report["rows"]:
        assert r["structures"] == 4 and r["s_per_structure"] > 0
        assert r["projected_all_s"] == pytest.approx(r["s_per_structure"] * 3072)
