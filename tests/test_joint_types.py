"""Joint types as objects: a new type (helical) is one JointType and nothing else."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

import reconkin
from reconkin import joint_types
from reconkin.joint_types import JointType

PITCH = 0.05                     # length per radian


@pytest.fixture
def helical():
    """The helical joint ``θ = θ_table + q, d = d_table + p·q``, registered as "H"."""
    kind = joint_types.register(JointType("H", "helical", (1, PITCH)))
    yield kind
    joint_types.unregister("H")


def _machine():
    J = reconkin.Joint
    return reconkin.Machine("screw", (J("R", d=0.3, a=0.1, alpha=math.pi / 2),
                                      J("H", theta=0.2, d=0.1, a=0.4, alpha=-0.7),
                                      J("T", theta=0.3, a=0.05, alpha=math.pi / 2),
                                      J("H", d=-0.2, a=0.1, alpha=0.4)), length_unit="m")


def _reference_fkine(m: reconkin.Machine, q) -> np.ndarray:
    """``Π Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` with the joint variables added by hand: θ += q for
    R and H, d += q for T, d += p·q for H."""
    T = np.eye(4)
    for j, qi in zip(m.joints, q):
        th = j.theta_rad + (qi if j.type in "RH" else 0.0)
        d = j.d + (qi if j.type == "T" else PITCH * qi if j.type == "H" else 0.0)
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(j.alpha_rad), math.sin(j.alpha_rad)
        T = T @ np.array([[ct, -st * ca, st * sa, j.a * ct], [st, ct * ca, -ct * sa, j.a * st],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def _reference_jacobian(m: reconkin.Machine, q, h: float = 1e-6) -> np.ndarray:
    """Central differences of :func:`_reference_fkine`: linear rows from the position,
    angular rows from the rotation (vee of dR·Rᵀ)."""
    J = np.zeros((6, m.n))
    R = _reference_fkine(m, q)[:3, :3]
    for i in range(m.n):
        dq = np.eye(m.n)[i] * h
        Tp, Tm = _reference_fkine(m, q + dq), _reference_fkine(m, q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


NO_CC = pytest.mark.skipif(not (shutil.which("cc") or shutil.which("gcc")),
                           reason="no C compiler")


@pytest.mark.parametrize("backend", ["reference", "numpy", pytest.param("c", marks=NO_CC)])
@pytest.mark.parametrize("method", ["vector", "newton-euler"])
def test_a_helical_joint_defined_here_has_the_right_fkine_and_jacobian(helical, method,
                                                                       backend):
    m = _machine()
    assert m.types == "RHTH" and m.joints[1].kind is helical
    rng = np.random.default_rng(7)
    for q in rng.uniform(-2, 2, (3, m.n)):
        np.testing.assert_allclose(m.fkine(q), _reference_fkine(m, q), atol=1e-12)
        J = m.jacobian(q, method=method, backend=backend)
        np.testing.assert_allclose(J, _reference_jacobian(m, q), atol=1e-8)


def test_the_helical_pitch_is_the_linear_part_along_the_axis(helical):
    m = _machine()
    q = np.array([0.3, -0.4, 0.2, 1.1])
    J = m.jacobian(q, backend="reference")
    z3 = np.array(m.fkine_all(q))[3][:3, 2]             # axis of joint 4: z of frame 3
    assert J[:3, 3] @ z3 == pytest.approx(PITCH)        # (z × r)·z = 0: only p·z left
    assert J[3:, 3] == pytest.approx(z3)


def test_a_registered_letter_reads_from_a_machine_file_and_an_unknown_one_does_not(helical):
    text = ('name = "h"\nlength_unit = "m"\nangle_unit = "rad"\n'
            '[[joints]]\ntype = "H"\ntheta = 0\nd = 0\na = 1\nalpha = 0\n')
    assert reconkin.loads(text).joints[0].kind is helical
    with pytest.raises(reconkin.MachineError, match="'type' must be 'R', 'T' or 'H', got 'X'"):
        reconkin.loads(text.replace('"H"', '"X"'))


def test_register_refuses_a_taken_letter_and_bad_weights():
    with pytest.raises(reconkin.MachineError, match="'R' is already registered"):
        joint_types.register(JointType("R", "again", (1, 0)))
    with pytest.raises(reconkin.MachineError, match="weights must be"):
        JointType("Q", "bent", (0.5, 1))
    with pytest.raises(reconkin.MachineError, match="built in"):
        joint_types.unregister("T")
    with pytest.raises(reconkin.MachineError, match="joint 'type' must be 'R' or 'T', got 'H'"):
        reconkin.Joint("H")


@pytest.mark.parametrize("convert, peer", [("to_urdf", "URDF"), ("to_pinocchio", "Pinocchio"),
                                           ("to_rtb", "Robotics Toolbox")])
def test_a_type_without_a_peer_joint_is_refused_in_one_line(helical, convert, peer):
    if convert != "to_urdf":
        pytest.importorskip("pinocchio" if convert == "to_pinocchio" else "roboticstoolbox")
    with pytest.raises(reconkin.MachineError,
                       match=f"joint 2: type 'H' \\(helical\\) has no {peer} joint$"):
        getattr(reconkin.interop, convert)(_machine())


def test_the_polynomial_model_of_the_singularity_analysis_refuses_a_helical_joint(helical):
    from reconkin.singularity.polys import PolyChain
    with pytest.raises(reconkin.MachineError,
                       match=r"^joint 2: type 'H' \(helical\) has no polynomial model"):
        PolyChain(_machine())
