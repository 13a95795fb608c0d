"""Every solution of a target (reconkin.ik.ikine_all): each returned solution checked
with fkine here and with the Robotics Toolbox, no duplicates, the generating
configuration found, the wraps of an R joint that turns twice, the singular set
named, bad inputs refused in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reconkin
from reconkin.errors import MachineError
from reconkin.singularity.measures import characteristic_length

CASES = [("pa10-6c", "pose"), ("puma560", "pose"), ("cnc-fig1b", "pose"),
         ("five-axis-head-head", "tool-axis"), ("five-axis-table-table", "tool-axis")]
TARGETS = 50


def _targets(m, task, count=TARGETS, seed=0):
    """Configurations uniform within the limits (R joints without limits in ±π), at
    least 0.05 from a singularity (σ_min of the scaled task Jacobian), and their
    targets by the machine's own forward kinematics."""
    rng = np.random.default_rng(seed)
    lim = np.where(np.isfinite(m.limits), m.limits, np.sign(m.limits) * np.pi)
    Q = rng.uniform(lim[:, 0], lim[:, 1], (6 * count, m.n))
    Q = Q[m.singular_values(Q, task=task)[:, -1] > 0.05][:count]
    assert len(Q) == count
    return Q, m.fkine_batch(Q)


def _reaches(F, T, task, L):
    """fkine F (…, 4, 4) reproduces the target T, recomputed here."""
    ok = np.linalg.norm(F[..., :3, 3] - T[..., :3, 3], axis=-1) <= 1e-6 * L * 1.0001
    if task == "pose":
        c = (np.einsum("...ij,...ij->...", F[..., :3, :3], T[..., :3, :3]) - 1) / 2
        return ok & (np.arccos(np.clip(c, -1, 1)) <= 2e-6)
    c = np.einsum("...i,...i->...", F[..., :3, 2], T[..., :3, 2])
    return ok & (np.arccos(np.clip(c, -1, 1)) <= 2e-6)


def _separation(m, A, B):
    """Largest joint difference between rows of A and B (R joints modulo 2π unless
    their range spans more than a turn; T joints in units of L)."""
    L = characteristic_length(m)
    span = m.limits[:, 1] - m.limits[:, 0]
    rot = np.array([j.is_rotational for j in m.joints])
    d = np.abs(A[:, None] - B[None])
    mod = rot & ~(np.isfinite(span) & (span > 2 * np.pi))
    d[..., mod] = np.abs(np.remainder(d[..., mod] + np.pi, 2 * np.pi) - np.pi)
    d[..., ~rot] /= L
    return d.max(axis=-1)


METHODS = [(name, task, method) for name, task in CASES
           for method in ("closed-form", "numeric")]


@pytest.fixture(scope="module", params=METHODS, ids=[f"{c[0]}-{c[2]}" for c in METHODS])
def solved(request):
    name, task, method = request.param
    m = reconkin.load(name)
    Q, Ts = _targets(m, task)
    return m, task, Q, Ts, m.ikine_all_batch(Ts, task=task, method=method)


def test_every_solution_reaches_the_target(solved):
    m, task, Q, Ts, r = solved
    L = characteristic_length(m)
    assert r.method in ("numeric", "closed-form") and r.q.shape[:2] == r.branch.shape
    for i in range(len(Q)):
        S = r.q[i, :r.count[i]]
        assert r.count[i] >= 1 and np.isnan(r.q[i, r.count[i]:]).all()
        assert _reaches(m.fkine_batch(S), Ts[i], task, L).all()
        lim = m.limits
        assert ((S >= lim[:, 0]) & (S <= lim[:, 1])).all()


def test_no_duplicates_and_distinct_labels(solved):
    m, task, Q, Ts, r = solved
    for i in range(len(Q)):
        S = r.q[i, :r.count[i]]
        d = _separation(m, S, S)
        np.fill_diagonal(d, np.inf)
        assert d.min() > 1e-3
        names = list(r.branch[i, :r.count[i]])
        assert len(set(names)) == len(names) and all(names)
        assert (r.branch[i, r.count[i]:] == "").all()


def test_the_generating_configuration_is_found(solved):
    m, task, Q, Ts, r = solved
    found = [_separation(m, r.q[i, :r.count[i]], Q[i:i + 1]).min(initial=np.inf) < 1e-5
             for i in range(len(Q))]
    rate = float(np.mean(found))
    least = 1.0 if r.method == "closed-form" else 0.95
    assert rate >= least, f"{m.name}: generating configuration found for {rate:.0%}"


def test_the_robotics_toolbox_agrees(solved):
    pytest.importorskip("roboticstoolbox")
    m, task, Q, Ts, r = solved
    robot = m.to_rtb()
    L = characteristic_length(m)
    for i in range(0, len(Q), 5):
        for q in r.q[i, :r.count[i]]:
            assert _reaches(robot.fkine(q).A, Ts[i], task, L)


def test_one_target_is_the_batch_of_one(solved):
    m, task, Q, Ts, r = solved
    one = m.ikine_all(Ts[0], task=task, method=r.method)
    np.testing.assert_array_equal(one.q, r.q[0, :r.count[0]])
    assert one.branch == tuple(r.branch[0, :r.count[0]]) and one.singular is None


def test_puma_has_eight_solutions_without_limits():
    m = reconkin.load("puma560")
    _, Ts = _targets(m, "pose", 20, seed=3)
    r = m.ikine_all_batch(Ts, within_limits=False)
    assert r.count.mean() >= 6
    assert (r.count == 8).mean() >= 0.9
    configs = {tuple(sorted(r.branch[i, :r.count[i]])) for i in range(len(Ts))}
    assert configs == {("LDF", "LDN", "LUF", "LUN", "RDF", "RDN", "RUF", "RUN")}


def test_the_puma_labels_are_the_robotics_toolbox_configurations():
    rtb = pytest.importorskip("roboticstoolbox")
    puma = rtb.models.DH.Puma560()
    m = reconkin.load("puma560")
    sols = m.ikine_all(m.fkine([0.3, 0.5, -1.0, 0.2, 0.7, 0.1]), within_limits=False)
    for branch, q in zip(sols.branch, sols.q):
        T = puma.fkine(q)
        theirs = puma.ikine_a(T, branch.lower()).q
        assert np.allclose(puma.fkine(theirs).A, T.A, atol=1e-9)
        assert _separation(m, theirs[None], q[None])[0, 0] < 1e-6, branch


def test_labels_of_the_classical_configurations():
    m = reconkin.load("pa10-6c")
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sols = m.ikine_all(m.fkine(q))
    assert sorted(sols.branch) == ["LDF", "LDN", "LUF", "LUN", "RDF", "RDN", "RUF", "RUN"]
    flip = q + [0, 0, 0, np.pi, 0, np.pi]
    flip[4] = -q[4]
    k = int(np.argmin(_separation(m, sols.q, flip[None])))
    j = int(np.argmin(_separation(m, sols.q, q[None])))
    assert sols.branch[j][:2] == sols.branch[k][:2] and {sols.branch[j][2],
                                                          sols.branch[k][2]} == {"N", "F"}


PA10_TURNS = """
name = "PA10 with a wrist that turns twice"
length_unit = "mm"
angle_unit = "deg"
[[joints]]
type = "R"
theta = 0
d = 317
a = 0
alpha = -90
[[joints]]
type = "R"
theta = -90
d = 0
a = 450
alpha = 0
[[joints]]
type = "R"
theta = 90
d = 0
a = 0
alpha = 90
[[joints]]
type = "R"
theta = 0
d = 480
a = 0
alpha = -90
[[joints]]
type = "R"
theta = 0
d = 0
a = 0
alpha = 90
[[joints]]
type = "R"
theta = 0
d = 70
a = 0
alpha = 0
qlim = [-360, 360]
"""


def test_a_joint_that_turns_twice_gives_each_wrap(tmp_path):
    path = tmp_path / "turns.toml"
    path.write_text(PA10_TURNS)
    m = reconkin.load(path)
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    sols = m.ikine_all(m.fkine(q))
    assert len(sols.q) == 16
    assert _reaches(m.fkine_batch(sols.q), m.fkine(q), "pose",
                    characteristic_length(m)).all()
    for s in sols.q:
        other = s.copy()
        other[5] += -2 * np.pi if s[5] > 0 else 2 * np.pi
        assert np.abs(sols.q - other).max(axis=1).min() < 1e-12
    assert len(set(sols.branch)) == 16
    free = m.ikine_all(m.fkine(q), within_limits=False)
    assert len(free.q) == 8 and (np.abs(free.q) <= np.pi).all()


def test_a_singular_target_names_the_free_joints():
    m = reconkin.load("pa10-6c")
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.0, 0.1])
    sols = m.ikine_all(m.fkine(q))
    assert sols.singular is not None and "\n" not in sols.singular
    assert "q4, q6 are free" in sols.singular
    sample = [float(x) for x in sols.singular.split("q = [")[1].rstrip("]").split(",")]
    assert _reaches(m.fkine(np.array(sample)), m.fkine(q), "pose", 1e4)
    wrist = [b for b, s in zip(sols.branch, sols.q) if abs(math.sin(s[4])) < 1e-6]
    assert sorted(wrist) == ["LU0", "RU0"]


def test_the_pole_of_a_five_axis_machine():
    m = reconkin.load("five-axis-head-head")
    sols = m.ikine_all(m.fkine([100, -50, -200, 0.5, 0.0]), task="tool-axis")
    assert sols.branch == ("A0",) and "q4 is free" in sols.singular
    m = reconkin.load("five-axis-table-table")           # C turns, X and Y follow
    sols = m.ikine_all(m.fkine([0.5, 0.0, 100, -50, -200]), task="tool-axis")
    assert sols.branch == ("A0",) and "q1, q3, q4 are free" in sols.singular


def test_a_redundant_task_says_its_solutions_are_samples():
    m = reconkin.load("cnc-fig1b")
    T = m.fkine([100, 200, 300, 0.4, 0.7, 0.3])
    sols = m.ikine_all(T, task="position")
    assert sols.singular.startswith("redundant: 6 joints for 3 task rows")
    assert np.allclose(m.fkine_batch(sols.q)[:, :3, 3], T[:3, 3], atol=1e-3)


@pytest.mark.parametrize("call, message", [
    (lambda m: m.ikine_all(np.eye(3)), "T must"),
    (lambda m: m.ikine_all(np.stack([np.eye(4)] * 2)), "ikine_all_batch"),
    (lambda m: m.ikine_all_batch(np.eye(4)), "ikine_all for one"),
    (lambda m: m.ikine_all(np.eye(4), task="elbow"), "task"),
    (lambda m: m.ikine_all(np.eye(4), starts=0), "starts"),
])
def test_bad_input_is_one_line(call, message):
    with pytest.raises(MachineError, match=message) as info:
        call(reconkin.load("pa10-6c"))
    assert "\n" not in str(info.value)


def test_an_unreachable_target_has_no_solution():
    m = reconkin.load("puma560")
    T = np.eye(4)
    T[:3, 3] = [5000.0, 0.0, 0.0]
    sols = m.ikine_all(T)
    assert sols.q.shape == (0, 6) and sols.branch == () and sols.singular is None
    r = m.ikine_all_batch(np.stack([T, m.fkine([0.3, 0.5, -1.0, 0.2, 0.7, 0.1])]))
    assert r.count[0] == 0 and r.count[1] >= 1 and r.q.shape[2] == 6


def test_the_python_iteration_finds_the_same_solutions():
    m = reconkin.load("puma560")
    T = m.fkine([0.3, 0.5, -1.0, 0.2, 0.7, 0.1])
    a = m.ikine_all(T, within_limits=False, backend="reference")
    b = m.ikine_all(T, within_limits=False)
    assert a.branch == b.branch and len(a.branch) == 8
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)


def test_no_targets():
    m = reconkin.load("puma560")
    r = m.ikine_all_batch(np.zeros((0, 4, 4)))
    assert r.q.shape == (0, 0, 6) and r.count.shape == (0,) and r.singular == ()


def test_the_results_print_as_tables():
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
    text = str(m.ikine_all(T, method="numeric"))
    assert text.startswith("IK solutions: 8 (numeric)") and "RUN" in text
    text = str(m.ikine_all_batch(np.stack([T, T]), method="numeric"))
    assert text.startswith("IK solutions of 2 targets (numeric)") and text.count("RUN") == 2


def test_chunks_of_targets_give_the_same_answers(monkeypatch):
    from reconkin.ik import branches
    m = reconkin.load("puma560")
    _, Ts = _targets(m, "pose", 12, seed=5)
    whole = m.ikine_all_batch(Ts)
    monkeypatch.setattr(branches, "_CHUNK", 5)
    parts = m.ikine_all_batch(Ts)
    np.testing.assert_array_equal(whole.count, parts.count)
    np.testing.assert_array_equal(whole.branch, parts.branch)
    np.testing.assert_allclose(whole.q, parts.q, atol=1e-9)


XYZ = """
name = "three slides"
length_unit = "mm"
angle_unit = "deg"
[[joints]]
type = "T"
theta = 0
d = 0
a = 0
alpha = 90
[[joints]]
type = "T"
theta = 90
d = 0
a = 0
alpha = 90
[[joints]]
type = "T"
theta = 0
d = 0
a = 0
alpha = 0
"""


def test_a_machine_of_slides_has_one_labelled_solution():
    m = reconkin.loads(XYZ)
    sols = m.ikine_all(m.fkine([1.0, 2.0, 3.0]), task="position")
    assert sols.branch == ("T",) and sols.singular is None
    np.testing.assert_allclose(sols.q, [[1.0, 2.0, 3.0]], atol=1e-6)
