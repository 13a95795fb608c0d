"""Why an inverse-kinematics call failed, and the task of a path taken from its targets."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.frames import pose_from_xyzrpy
from reconkin.ik import ikine
from reconkin.ik.reasons import reach
from reconkin.path import Targets, follow, read_poses


def test_beyond_reach():
    m = reconkin.load("pa10-6c")            # d1 + a2 + d4 + d6 = 317 + 450 + 480 + 70
    sol = ikine(m, pose_from_xyzrpy(0, 0, 1400))
    assert not sol.success
    assert sol.reason.endswith("beyond the machine's reach (the target is 1400 mm from "
                               "the base, the tool point at most 1317 mm)"), sol.reason


def test_reach_bounds_every_pose():
    for name in ("puma560", "five-axis-head-head", "five-axis-table-table"):
        m = reconkin.load(name)
        lim = m.limits
        Q = np.random.default_rng(0).uniform(lim[:, 0], lim[:, 1], (2000, m.n))
        assert np.linalg.norm(m.fkine_batch(Q)[:, :3, 3], axis=1).max() <= reach(m)


@pytest.mark.parametrize("name, q, blocked", [
    ("five-axis-head-head", [100, 50, -500, 0.5, 0.6], "q3 (limit -450 mm, needs -500)"),
    ("puma560", [0.2, -1.2, 0.3, 0.1, 0.5, 0.2], "q2 (limit -0.7854 rad, needs -1.2)"),
])
def test_blocked_by_a_joint_limit(name, q, blocked):
    """The target is the pose of joint values beyond one limit: no configuration
    within the limits reaches it, the same joint values without limits do."""
    m = reconkin.load(name)
    task = "tool-axis" if m.n == 5 else "pose"
    sol = ikine(m, m.fkine(q), task=task)
    assert not sol.success
    assert sol.reason.endswith(f"blocked by the joint limit of {blocked}: reached with "
                               f"the limits removed"), sol.reason


def test_near_a_singularity():
    """5 mm beyond the outstretched arm, within the reach bound: the best attempt
    ends with the elbow straight."""
    m = reconkin.load("pa10-6c")
    sol = ikine(m, pose_from_xyzrpy(1005, 0, 317), task="position")
    assert not sol.success and sol.residual.position == pytest.approx(5, abs=1e-3)
    assert "not converged near a singularity (sigma_min" in sol.reason, sol.reason


def test_not_converged():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sol = ikine(m, T, q0=np.full(6, 0.5), max_iterations=1, restarts=0, method="numeric")
    assert not sol.success
    assert sol.reason.endswith("rad: not converged"), sol.reason
    assert ikine(m, T, q0=np.full(6, 0.5), method="numeric").reason == "converged"


def _axis_file(tmp_path, m, Q):
    T = m.fkine_batch(Q)
    rows = [[*t[:3, 3].tolist(), *t[:3, 2].tolist()] for t in T]
    path = tmp_path / "axes.csv"
    path.write_text("x,y,z,i,j,k\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows))
    return path


def test_follow_takes_the_task_of_the_targets(tmp_path):
    m = reconkin.load("five-axis-head-head")
    Q = np.linspace([100, 50, -100, 0.5, 0.6], [120, 60, -120, 0.6, 0.7], 5)
    task, poses = read_poses(_axis_file(tmp_path, m, Q))
    assert task == "tool-axis" and isinstance(poses, Targets) and poses.task == task
    r = follow(m, poses)
    assert r.task == "tool-axis" and r.reached.all()
    z = m.fkine_batch(r.q)[:, :3, 2]
    assert np.abs(z - m.fkine_batch(Q)[:, :3, 2]).max() < 1e-6
    assert follow(m, poses[1:3]).task == "tool-axis"
    assert pickle.loads(pickle.dumps(poses)).task == "tool-axis"
    assert follow(m, poses, task="position").task == "position"
    with pytest.raises(MachineError, match=r"^task 'pose': the poses are tool-axis "
                                           r"targets .* task 'tool-axis' or 'position'$"):
        follow(m, poses, task="pose")
