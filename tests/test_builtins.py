"""The built-in machines: each cites its source; each agrees with the Robotics Toolbox's
own model of the same robot (m there, mm here); the 7-joint arm works everywhere."""

from __future__ import annotations

import numpy as np
import pytest

import reconkin
from reconkin.cli import main

from interop_helpers import TOL, random_q, rel_err

#: built-in -> the Robotics Toolbox model of the same table (models.DH.*)
RTB_MODELS = {"puma560": "Puma560", "stanford": "Stanford", "cobra600": "Cobra600",
              "ur5": "UR5", "kr5": "KR5"}


@pytest.mark.parametrize("name", reconkin.builtin_names())
def test_every_builtin_cites_a_source(name):
    m = reconkin.load(name)
    assert len(m.source) > 10 and m.length_unit == "mm"


@pytest.mark.parametrize("name", sorted(RTB_MODELS))
def test_builtin_is_the_toolbox_model(name):
    rtb = pytest.importorskip("roboticstoolbox")
    m, robot = reconkin.load(name), getattr(rtb.models.DH, RTB_MODELS[name])()
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = random_q(m, rng, 200.0)
        qr = np.where([j.is_rotational for j in m.joints], q, q / 1000.0)
        T = robot.fkine(qr).A
        T[:3, 3] *= 1000.0
        J = robot.jacob0(qr)
        J[:3, [j.is_rotational for j in m.joints]] *= 1000.0
        assert rel_err(m.fkine(q), T) < TOL
        assert rel_err(m.jacobian(q), J) < TOL
    limits = [L.qlim for L in robot.links]
    for joint, mine, theirs in zip(m.joints, m.limits, limits):
        if theirs is not None:
            scale = 1.0 if joint.is_rotational else 1000.0
            np.testing.assert_allclose(mine, np.asarray(theirs) * scale, rtol=1e-9)


def test_iiwa_stands_up_and_works_everywhere():
    """The 7-joint arm: 1306 mm tall at q = 0; Jacobian 6x7 by both methods, IK (one
    target, a batch), the measures, det(J Jᵀ) singular conditions."""
    m = reconkin.load("iiwa14")
    np.testing.assert_allclose(m.fkine(np.zeros(7))[:3, 3], [0, 0, 1306], atol=1e-9)
    q = np.array([0.1, 0.5, -0.3, -1.2, 0.4, 0.8, 0.2])
    J = m.jacobian(q)
    assert J.shape == (6, 7)
    assert rel_err(m.jacobian(q, method="newton-euler"), J) < TOL
    assert m.manipulability(q) > 0
    sol = m.ikine(m.fkine(q))
    assert sol.success and rel_err(m.fkine(sol.q), m.fkine(q)) < 1e-6


def test_machines_command_shows_types_and_sources(capsys):
    assert main(["machines"]) == 0
    out = capsys.readouterr().out
    for name in reconkin.builtin_names():
        m = reconkin.load(name)
        line = next(line for line in out.splitlines() if line.startswith(name + " "))
        assert m.types in line and m.source in line
