"""Base and tool frames, joint limits and task spaces (issue "Moving the machine").

The Jacobian of the tool point is checked against central finite differences of the
tool pose ``base · ⁰Tₙ · tool``: its linear rows against dp/dq, its angular rows
against ω = vee(dR/dq · Rᵀ); the tool-axis rows against the derivative of the tool
axis direction.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import reconkin
from reconkin import Joint, Machine, MachineError, frames, tasks
from reconkin.model import Placement
from strategies import machine_and_q

small = st.floats(-300, 300, allow_nan=False).map(lambda x: round(x, 3))
angle = st.floats(-180, 180, allow_nan=False).map(lambda x: round(x, 2))
placements = st.builds(Placement, xyz=st.tuples(small, small, small),
                       rpy=st.tuples(angle, angle, angle))


@st.composite
def placed_machine_and_q(draw):
    """A random machine (degrees, mm) with a random base and tool, and a pose."""
    m, q = draw(machine_and_q(max_joints=6))
    m = Machine(m.name, m.joints, m.source, m.length_unit, m.angle_unit,
                base=draw(placements), tool=draw(placements))
    return m, q


def vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


def fd_jacobian(m: Machine, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of the tool pose: (dp/dq; vee(dR/dq Rᵀ)), world frame."""
    T = m.fkine(q)
    J = np.empty((6, m.n))
    for i in range(m.n):
        dq = np.zeros(m.n)
        dq[i] = h
        Tp, Tm = m.fkine(q + dq), m.fkine(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T)
    return J


def close(a, b, scale=1.0, rtol=1e-6):
    return np.allclose(a, b, rtol=0, atol=rtol * max(1.0, scale))


# --- rpy and placements ------------------------------------------------------------

def test_rpy_is_rz_ry_rx_about_fixed_axes():
    def Rx(t): return np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    def Ry(t): return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    def Rz(t): return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    r, p, y = 0.3, -1.1, 2.5
    assert np.allclose(frames.rpy_to_rotation(r, p, y), Rz(y) @ Ry(p) @ Rx(r), atol=1e-15)


@given(st.floats(-math.pi, math.pi), st.floats(-1.5, 1.5), st.floats(-math.pi, math.pi))
def test_rpy_round_trip(r, p, y):
    R = frames.rpy_to_rotation(r, p, y)
    assert np.allclose(frames.rpy_to_rotation(*frames.rotation_to_rpy(R)), R, atol=1e-12)


@given(st.floats(-math.pi, math.pi), st.floats(-1.5, 1.5), st.floats(-math.pi, math.pi))
def test_rotation_log_exp(r, p, y):
    R = frames.rpy_to_rotation(r, p, y)
    w = frames.rotation_log(R)
    theta = np.linalg.norm(w)
    assert theta <= math.pi + 1e-12
    K = frames.skew(w / theta) if theta > 0 else np.zeros((3, 3))
    back = np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * K @ K
    assert np.allclose(back, R, atol=1e-9)


def test_rotation_log_at_pi():
    R = frames.rpy_to_rotation(math.pi, 0, 0)
    assert np.allclose(np.abs(frames.rotation_log(R)), [math.pi, 0, 0])


# --- Jacobians of the tool point -------------------------------------------------------

@settings(max_examples=60, deadline=None)
@given(placed_machine_and_q())
def test_tool_point_jacobian_is_the_derivative_of_the_tool_pose(mq):
    m, q = mq
    J = m.jacobian(q)
    scale = float(np.abs(J).max())
    assert close(J, m.jacobian(q, method="newton-euler"), scale, 1e-9)
    assert close(J, fd_jacobian(m, q), scale, 1e-5)
    # the tool frame: diag(R_wtᵀ, R_wtᵀ) · J_world, both methods
    R = m.fkine(q)[:3, :3]
    J_ee = np.vstack([R.T @ J[:3], R.T @ J[3:]])
    assert close(m.jacobian(q, frame="end-effector"), J_ee, scale, 1e-9)
    assert close(m.jacobian(q, frame="end-effector", method="newton-euler"), J_ee, scale,
                 1e-9)


@settings(max_examples=40, deadline=None)
@given(placed_machine_and_q())
def test_tasks_select_rows(mq):
    m, q = mq
    J = m.jacobian(q)
    J_ee = m.jacobian(q, frame="end-effector")
    assert np.array_equal(m.jacobian(q, task="position"), J[:3])
    assert np.array_equal(m.jacobian(q, task="position", frame="end-effector"), J_ee[:3])
    assert np.array_equal(m.jacobian(q, task="tool-axis", frame="end-effector"), J_ee[:5])
    Jb = m.jacobian(q, task="tool-axis")
    assert Jb.shape == (5, m.n) and np.array_equal(Jb[:3], J[:3])
    # both frames of tool-axis: the same singular values
    s1 = np.linalg.svd(Jb, compute_uv=False)
    s2 = np.linalg.svd(J_ee[:5], compute_uv=False)
    assert np.allclose(s1, s2, rtol=0, atol=1e-9 * max(1.0, s1[0]))


@settings(max_examples=40, deadline=None)
@given(placed_machine_and_q())
def test_tool_axis_base_rows_are_the_rate_of_the_tool_axis(mq):
    """Rows 4, 5 of tool-axis (base frame) = x_t · dz/dq, y_t · dz/dq."""
    m, q = mq
    T = m.fkine(q)
    h = 1e-6
    J = m.jacobian(q, task="tool-axis")
    for i in range(m.n):
        dq = np.zeros(m.n)
        dq[i] = h
        Tp, Tm = m.fkine(q + dq), m.fkine(q - dq)
        dz = (Tp[:3, 2] - Tm[:3, 2]) / (2 * h)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        scale = max(1.0, float(np.abs(J[:, i]).max()))
        assert np.allclose(J[:3, i], dp, rtol=0, atol=1e-5 * scale)
        assert np.allclose(J[3:, i], [T[:3, 0] @ dz, T[:3, 1] @ dz], rtol=0, atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(placed_machine_and_q(), st.sampled_from(tasks.TASKS),
       st.sampled_from(["base", "end-effector"]))
def test_task_error_is_first_order_the_task_jacobian(mq, task, frame):
    m, q = mq
    rng = np.random.default_rng(abs(hash(task + frame)) % 2**32)
    dq = rng.normal(size=m.n) * 1e-6
    e = tasks.task_error(m.fkine(q), m.fkine(q + dq), task, frame)
    J = m.jacobian(q, task=task, frame=frame)
    scale = max(1.0, float(np.abs(J).max()))
    assert np.allclose(e, J @ dq, rtol=0, atol=1e-9 * scale)
    assert np.allclose(tasks.task_error(m.fkine(q), m.fkine(q), task, frame), 0, atol=1e-9)


def test_no_frames_unchanged():
    for name in ("pa10-6c", "cnc-fig1b"):
        m = reconkin.load(name)
        q = np.linspace(-1, 1, 6)
        from reconkin.kernels import jacobian as kj
        from reconkin.transforms import fkine_all
        assert np.array_equal(m.jacobian(q), kj(m, q))
        assert np.array_equal(m.fkine(q), fkine_all(m, q)[-1])
        ident = Machine(m.name, m.joints, m.source, m.length_unit, m.angle_unit,
                        base=Placement(), tool=Placement())
        assert not ident.has_frames
        assert np.array_equal(ident.jacobian(q), m.jacobian(q))
        assert np.array_equal(ident.fkine(q), m.fkine(q))
        assert m.manipulability(q) == ident.manipulability(q)


def test_bad_task():
    m = reconkin.load("pa10-6c")
    with pytest.raises(MachineError, match="unknown task 'orientation'"):
        m.jacobian([0] * 6, task="orientation")
    with pytest.raises(MachineError, match="task must be a string"):
        m.jacobian([0] * 6, task=["pose"])


# --- batches -------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["reference", "numpy"])
def test_batches_agree_with_single_calls(backend):
    m = reconkin.load("five-axis-head-head")
    rng = np.random.default_rng(1)
    Q = np.column_stack([rng.uniform(-300, 300, (8, 3)), rng.uniform(-3, 3, (8, 2))])
    T = m.fkine_batch(Q, backend=backend)
    for task in tasks.TASKS:
        for frame in ("base", "end-effector"):
            Jb = m.jacobian_batch(Q, frame=frame, task=task, backend=backend)
            for k, q in enumerate(Q):
                assert np.allclose(T[k], m.fkine(q), rtol=0, atol=1e-9)
                assert np.allclose(Jb[k], m.jacobian(q, frame=frame, task=task), rtol=0,
                                   atol=1e-9)
    s = m.sigma_min(Q, task="tool-axis")
    assert np.allclose(s, [m.sigma_min(q, task="tool-axis") for q in Q], atol=1e-12)


# --- the five-axis built-ins -----------------------------------------------------------

def test_five_axis_builtins():
    hh = reconkin.load("five-axis-head-head")
    tt = reconkin.load("five-axis-table-table")
    assert hh.types == "TTTRR" and tt.types == "RRTTT"
    for m in (hh, tt):
        assert "Bohez" in m.source and m.tool is not None
        assert np.isfinite(m.limits).all() and (m.limits[:, 0] < m.limits[:, 1]).all()
        assert m.fkine(np.zeros(5))[:3, 2] == pytest.approx([0, 0, -1])   # tool down
    T = hh.fkine([10, 20, -30, 0, 0])
    assert T[:3, 3] == pytest.approx([10, 20, 600 - 30 - 150 - 200])
    T = tt.fkine(np.zeros(5))
    assert T[:3, 3] == pytest.approx([0, 0, 400 - 120])


def test_head_head_tool_axis_singular_exactly_at_a_zero():
    m = reconkin.load("five-axis-head-head")
    rng = np.random.default_rng(7)
    for _ in range(20):
        x, y, z = rng.uniform(-300, 300, 3)
        c = rng.uniform(-math.pi, math.pi)
        at_zero = np.linalg.svd(m.jacobian([x, y, z, c, 0.0], task="tool-axis"),
                                compute_uv=False)
        assert at_zero[-1] < 1e-12 * at_zero[0]
        assert m.sigma_min([x, y, z, c, 0.0], task="tool-axis") < 1e-12
        assert m.condition_number([x, y, z, c, 0.0], task="tool-axis") == math.inf
        # the 6x5 pose Jacobian keeps full rank there
        assert m.sigma_min([x, y, z, c, 0.0], task="pose") > 0.1
        for a in rng.uniform(0.05, 1.9, 3) * rng.choice([-1, 1], 3):
            s = m.sigma_min([x, y, z, c, a], task="tool-axis")
            assert s > 0.1 * abs(math.sin(a)) > 0
    # σ_min of the 5x5 tends to 0 with A
    s = [m.sigma_min([0, 0, 0, 0.4, a], task="tool-axis") for a in (1e-1, 1e-2, 1e-3)]
    assert s[0] > s[1] > s[2] > 0 and s[2] < 2e-3


def test_measures_with_task():
    m = reconkin.load("pa10-6c")
    q = np.array([0.3, 0.5, 0.4, 0.2, 0.7, 0.1])
    from reconkin.singularity.measures import scaled_jacobian
    J = scaled_jacobian(m, m.jacobian(q))
    assert m.manipulability(q, task="position") == pytest.approx(
        np.prod(np.linalg.svd(J[:3], compute_uv=False)))
    assert m.manipulability(q, task="pose") == pytest.approx(m.manipulability(q))
    assert m.singular_values(q, task="tool-axis").shape == (5,)


# --- limits ---------------------------------------------------------------------------

def test_limits_units():
    m = Machine("m", (Joint("R", qlim=(-90, 180), angle_unit="deg"),
                      Joint("T", qlim=(-5, 5.5), angle_unit="deg"),
                      Joint("R", angle_unit="deg"),
                      Joint("R", qlim=(-720, 720), angle_unit="deg")), angle_unit="deg")
    L = m.limits
    assert L.shape == (4, 2)
    assert L[0] == pytest.approx([-math.pi / 2, math.pi])
    assert list(L[1]) == [-5, 5.5]
    assert list(L[2]) == [-math.inf, math.inf]
    assert L[3] == pytest.approx([-4 * math.pi, 4 * math.pi])      # never reduced


# --- files: round trip and bad inputs ---------------------------------------------------

@settings(max_examples=50, deadline=None)
@given(placed_machine_and_q(), st.lists(st.one_of(st.none(), st.tuples(small, small).map(
    sorted)), min_size=6, max_size=6), st.booleans(), st.booleans())
def test_round_trip_with_base_tool_qlim(mq, limits, has_base, has_tool):
    m, _ = mq
    joints = tuple(Joint(j.type, j.theta, j.d, j.a, j.alpha, j.angle_unit,
                         qlim=None if lim is None else tuple(lim))
                   for j, lim in zip(m.joints, limits))
    m = Machine(m.name, joints, m.source, m.length_unit, m.angle_unit,
                base=m.base if has_base else None, tool=m.tool if has_tool else None)
    text = reconkin.dumps(m)
    back = reconkin.loads(text)
    assert back == m
    assert reconkin.dumps(back) == text
    assert np.array_equal(back.limits, m.limits)


def test_save_load_builtins_exactly(tmp_path):
    for name in ("five-axis-head-head", "five-axis-table-table"):
        m = reconkin.load(name)
        reconkin.save(m, tmp_path / "m.toml")
        assert reconkin.load(tmp_path / "m.toml") == m


GOOD = """name = "x"
length_unit = "mm"
angle_unit = "deg"

[base]
xyz = [1, 2, 3]
rpy = [0, 0, 90]

[tool]
xyz = [0, 0, 100]

[[joints]]
type = "R"
theta = 0
d = 0
a = 100
alpha = 0
qlim = [-90, 90]
"""


@pytest.mark.parametrize("old, new, line, key", [
    ("qlim = [-90, 90]", "qlim = [90, -90]", 18, "lo <= hi"),
    ("qlim = [-90, 90]", "qlim = [-90]", 18, "'qlim'"),
    ("qlim = [-90, 90]", "qlim = [-90, nan]", 18, "'qlim'"),
    ("qlim = [-90, 90]", "qlim = [-90, inf]", 18, "'qlim'"),
    ("qlim = [-90, 90]", 'qlim = ["a", 1]', 18, "'qlim'"),
    ("qlim = [-90, 90]", "qlim = 5", 18, "'qlim'"),
    ("xyz = [1, 2, 3]", "xyz = [1, 2]", 6, "'xyz'"),
    ("xyz = [1, 2, 3]", 'xyz = [1, 2, "3"]', 6, "'xyz'"),
    ("xyz = [1, 2, 3]", "xyz = [1, 2, true]", 6, "'xyz'"),
    ("rpy = [0, 0, 90]", "rpy = [0, 0, 90, 0]", 7, "'rpy'"),
    ("rpy = [0, 0, 90]", "rpy = [0, 0, inf]", 7, "'rpy'"),
    ("xyz = [0, 0, 100]", "xyz = [0, 0, 1e300]", 10, "'xyz'"),
    ("xyz = [0, 0, 100]", "xzy = [0, 0, 100]", 10, "unknown key 'xzy'"),
])
def test_bad_inputs_name_file_line_key(old, new, line, key):
    assert reconkin.loads(GOOD).limits.shape == (1, 2)
    text = GOOD.replace(old, new)
    with pytest.raises(MachineError) as info:
        reconkin.loads(text, origin="m.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"m.toml:{line}: "), message
    assert key in message


def test_bad_placement_type():
    with pytest.raises(MachineError, match=r"^m.toml:\d+: 'tool' must be a table"):
        reconkin.loads(GOOD.replace("[tool]\nxyz = [0, 0, 100]\n", "") .replace(
            'angle_unit = "deg"\n', 'angle_unit = "deg"\ntool = 5\n'), origin="m.toml")
    with pytest.raises(MachineError, match="'base' must be a Placement"):
        Machine("m", (Joint("R"),), base=(0, 0, 0))
    with pytest.raises(MachineError, match="'xyz' must be a list of 3 numbers"):
        Placement(xyz=(1, 2))


def test_loaded_placement_values():
    m = reconkin.loads(GOOD)
    assert m.base == Placement((1, 2, 3), (0, 0, 90))
    assert m.tool == Placement((0, 0, 100), (0, 0, 0))
    assert m.joints[0].qlim == (-90, 90)
    T = m.fkine([0.0])
    # world: base (rotated 90° about z) · tip at (100, 0, 0) · tool 100 along z
    assert T[:3, 3] == pytest.approx([1, 102, 103])


# --- command line ---------------------------------------------------------------------

def test_cli_fk_and_jacobian_report_tool_frame(capsys):
    from reconkin.cli import main
    assert main(["fk", "five-axis-head-head", "--q", "0,0,0,0,0.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tool"]["xyz"] == [0, 0, 200] and "pose" in out and "position" in out
    assert main(["fk", "five-axis-head-head", "--q", "0,0,0,0,0.5"]) == 0
    assert "tool frame" in capsys.readouterr().out
    assert main(["jacobian", "five-axis-head-head", "--q", "0,0,0,0,0.5", "--task",
                 "tool-axis", "--frame", "end-effector", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["task"] == "tool-axis" and len(out["jacobian"]) == 5
    assert out["rows"] == ["vx", "vy", "vz", "wx", "wy"]
    m = reconkin.load("five-axis-head-head")
    assert np.allclose(out["jacobian"], m.jacobian([0, 0, 0, 0, 0.5], frame="end-effector",
                                                   task="tool-axis"))
    assert main(["jacobian", "pa10-6c", "--q", "0.1,0.2,0.3,0.4,0.5,0.6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["task"] == "pose" and "tool" not in out and len(out["jacobian"]) == 6


def test_measures_bad_q_is_machine_error():
    m = reconkin.load("five-axis-head-head")
    with pytest.raises(MachineError):
        m.sigma_min([[1, 2], [3]], task="tool-axis")
    with pytest.raises(MachineError):
        m.manipulability([0, 0, 0], task="position")


def test_task_functions_check_their_frame_and_inputs():
    from reconkin.tasks import select_rows, task_error
    J = np.zeros((6, 5))
    for bad in ("wrold", "ee", None):
        with pytest.raises(MachineError, match="frame"):
            select_rows(J, "position", bad)
        with pytest.raises(MachineError, match="frame"):
            task_error(np.eye(4), np.eye(4), "pose", bad)
    with pytest.raises(MachineError, match="R_tool"):
        select_rows(J, "tool-axis", "base")
