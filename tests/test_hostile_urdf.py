"""URDF files as they come: nearly parallel axes, π written to 9 digits, transmissions,
several roots, loops, joints off the chain. A file gives the robot's own table (its
poses those of Pinocchio's reading of the same file) with the residual reported, or
exactly one line; never a silent model, never a hang."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reconkin import MachineError
from reconkin.frames import rotation_to_rpy, rpy_to_rotation
from reconkin.interop.urdf import ANGLE_TOL, UrdfResidual, from_urdf, loads_urdf

DATA = Path(__file__).parent / "data"
TIMEOUT = 60


def joint(name, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", kind="revolute"):
    limit = ('<limit lower="-3" upper="3" effort="0" velocity="0"/>' if kind != "fixed"
             else "")
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<axis xyz="{axis}"/>{limit}</joint>')


def robot(*joints: str, links=("base", "l1", "l2", "l3", "tool"), extra: str = "") -> str:
    body = "".join(f'<link name="{n}"/>' for n in links)
    return f'<robot name="r">{body}{"".join(joints)}{extra}</robot>'


def three_axes(rpy2="0 0 0", rpy3="0 0 0", axis2="0 0 1", axis3="0 0 1") -> str:
    """Three parallel axes 0.3 m and 0.25 m apart (a planar arm), the second and third
    tilted by the given origins or axes, and a tool 0.1 m beyond."""
    return robot(joint("j1", "base", "l1", "0 0 0.1"),
                 joint("j2", "l1", "l2", "0.3 0 0", rpy2, axis2),
                 joint("j3", "l2", "l3", "0.25 0 0", rpy3, axis3),
                 joint("t", "l3", "tool", "0.1 0 0", kind="fixed"))


def pinocchio_tip(text: str, tip: str, q: np.ndarray) -> np.ndarray:
    """Pinocchio's pose of link ``tip`` at ``q`` (the joints from its root to ``tip``,
    in order; the others at 0), Pinocchio reading the file itself."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(text)
    data = model.createData()
    fid = model.getFrameId(tip)
    x = pin.neutral(model)
    for k, value in zip(list(model.supports[model.frames[fid].parentJoint])[1:], q):
        i = model.idx_qs[k]
        x[i:i + model.nqs[k]] = ([math.cos(value), math.sin(value)] if model.nqs[k] == 2
                                 else [value])
    pin.framesForwardKinematics(model, data, x)
    return data.oMf[fid].homogeneous


def assert_poses_of_the_file(text: str, tip: str, tol: float, poses: int = 8, **options):
    m = loads_urdf(text, tip_link=tip, **options)
    rng = np.random.default_rng(7)
    for _ in range(poses):
        q = np.array([rng.uniform(*j.limits) for j in m.joints])
        np.testing.assert_allclose(m.fkine(q), pinocchio_tip(text, tip, q), atol=tol)
    return m


def assert_one_line(info, *words: str) -> None:
    text = str(info.value)
    assert "\n" not in text, text
    for w in words:
        assert w in text, text


# --- nearly parallel axes -------------------------------------------------------------

def turned() -> str:
    """The second axis tilted by 1.2e-10 rad from the others, written in a frame turned
    by rpy (0.3, 0.4, 0) (no component of the file is near 0: the axes' own snap), the
    third joint's origin turned back."""
    R = rpy_to_rotation(0.3, 0.4, 0.0)

    def text(v):
        return " ".join(repr(float(x)) for x in v)
    return three_axes("0.3 0.4 0", text(rotation_to_rpy(R.T)),
                      axis2=text(R.T @ [7e-11, 1e-10, 1.0])).replace(
        'xyz="0.25 0 0"', f'xyz="{text(R.T @ [0.25, 0, 0])}"')


TILTED = {
    "rpy": three_axes("0 1.02e-10 0", "0 9.8e-11 0"),
    "axis": three_axes(axis2="1.02e-10 0 1", axis3="-9.8e-11 0 1"),
    "turned": turned(),
}


@pytest.mark.parametrize("case", sorted(TILTED))
def test_nearly_parallel_axes_give_the_planar_arm(case):
    """Axes 1e-10 rad from parallel, straddling the old parallel test, gave d of 1e9 m
    and a tool 0.3 m from the file's; now they are parallel: a = 0.3, 0.25, 0.1."""
    text = TILTED[case]
    m = assert_poses_of_the_file(text, "tool", 1e-9)
    assert max(abs(j.d) for j in m.joints) < 1.0
    assert sorted(abs(j.a) for j in m.joints) == pytest.approx([0.1, 0.25, 0.3], abs=1e-9)
    assert "residual" in m.source


def test_without_snapping_the_residual_refuses_a_wrong_table():
    """Tilts straddling the rounding level (1e-12 rad) with ``angle_tol=0``: one pair
    of axes is taken as parallel, the other is not, the table loses its digits: the
    residual names the first link it is wrong at."""
    text = three_axes("0 1.02e-12 0", "0 9.8e-13 0")
    with pytest.raises(MachineError) as info:
        loads_urdf(text, angle_tol=0)
    assert_one_line(info, "differs from the file", "link 'l1'", "residual_tol=1e-05")
    assert_poses_of_the_file(text, "tool", 1e-9)           # the default snaps them


def test_snapping_beyond_the_residual_is_refused():
    """A real tilt of 5 mrad snapped by a large ``angle_tol`` is not the file."""
    text = three_axes("0 0.005 0")
    with pytest.raises(MachineError) as info:
        loads_urdf(text, angle_tol=0.01)
    assert_one_line(info, "differs from the file", "link")
    m = assert_poses_of_the_file(text, "tool", 1e-9)       # 5 mrad is a real tilt
    assert max(abs(j.d) for j in m.joints) > 10            # far common normal, but right


def test_nearly_perpendicular_axes_are_perpendicular():
    """An axis 1e-9 rad from perpendicular to the previous one, in a direction that no
    component of the file shows: the twist is exactly ±π/2."""
    R = np.array([[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)],
                  [0, math.sin(0.3), math.cos(0.3)]])
    world = np.array([math.sqrt(0.5), math.sqrt(0.5), 1e-9])
    axis = " ".join(repr(float(v)) for v in R.T @ world)
    text = robot(joint("j1", "base", "l1"), joint("j2", "l1", "l2", "0.2 0 0", "0.3 0 0",
                                                  axis),
                 joint("t", "l2", "tool", "0 0.1 0", kind="fixed"),
                 links=("base", "l1", "l2", "tool"))
    m = assert_poses_of_the_file(text, "tool", 1e-8)
    assert abs(m.joints[0].alpha) == math.pi / 2
    assert abs(loads_urdf(text, angle_tol=0).joints[0].alpha) != math.pi / 2


# --- a real file: the AL5D of the Robotics Toolbox -------------------------------------

def test_al5d_comes_back_as_the_robot():
    """π written as 3.141592653 gave d = 3.0e8 m and a tool 3.0e8 m away for a 0.4 m
    arm. The table is the arm's: |d1| = 68.58 mm, a = 2, 146.79, 177.51 mm, twists
    exact multiples of π/2; its poses are Pinocchio's of the file to 1e-8."""
    text = (DATA / "al5d.urdf").read_text()
    m, found = from_urdf(DATA / "al5d.urdf", report=True)
    assert [abs(j.d) for j in m.joints] == [0.06858, 0, 0, 0]
    assert [abs(j.a) for j in m.joints] == [0.002, 0.14679, 0.17751, 0]
    assert all(j.alpha / (math.pi / 2) == round(j.alpha / (math.pi / 2)) for j in m.joints)
    assert m.tool is None or max(map(abs, m.tool.xyz)) < 1e-12
    assert_poses_of_the_file(text, "link4", 1e-8)
    assert isinstance(found, UrdfResidual) and found.samples == 49
    assert 1e-12 < found.angle < 1e-8 and found.position < 1e-8
    assert f"residual {found.position:.1e} m, {found.angle:.1e} rad" in m.source
    with pytest.raises(MachineError) as info:                  # a tolerance too strict
        from_urdf(DATA / "al5d.urdf", residual_tol=1e-12)
    assert_one_line(info, "al5d.urdf", "differs from the file", "link 'link")


def test_angle_tol_default_covers_pi_to_nine_digits():
    assert abs(3.141592653 - math.pi) < ANGLE_TOL
    assert abs(1.570796325 - math.pi / 2) < ANGLE_TOL


def rtbdata_files() -> list[Path]:
    try:
        import rtbdata
    except ImportError:
        return []
    return sorted((Path(rtbdata.__file__).parent / "xacro").rglob("*.urdf"))


TIPS = ("tool0", "link7", "link4")


@pytest.mark.parametrize("path", rtbdata_files(), ids=lambda p: p.name)
def test_robotics_toolbox_urdf_files(path):
    """Every URDF file of the Robotics Toolbox's data package: the chain to its tool
    link has Pinocchio's poses of the file (to 1e-8: π written to 9 digits)."""
    text = path.read_text()
    tip = next(t for t in TIPS if f'<link name="{t}"' in text)
    assert_poses_of_the_file(text, tip, 1e-8, poses=4)


XACROS = {"trossen_descriptions/urdf/px100.urdf.xacro": "/ee_arm_link",
          "qut_frankie_description/robots/panda_arm_hand.urdf.xacro": "panda_hand"}


@pytest.mark.parametrize("path", sorted(XACROS))
def test_robotics_toolbox_xacro_files(path):
    """Two xacro models of the Toolbox's data, expanded: the PincherX 100 comes with
    ``<transmission>`` blocks and mimic fingers (it was refused: "joint 'waist' has no
    'type' attribute"), the Panda with its hand's mimic finger."""
    rtbdata = pytest.importorskip("rtbdata")
    xacrodoc = pytest.importorskip("xacrodoc")
    root = Path(rtbdata.__file__).parent / "xacro"
    xacrodoc.packages.update_package_cache({d.name: str(d) for d in root.iterdir()
                                            if d.is_dir()})
    text = xacrodoc.XacroDoc.from_file(root / path).to_urdf_string()
    assert_poses_of_the_file(text, XACROS[path], 1e-12, poses=4)


# --- structure: transmissions, roots, loops, joints off the chain ----------------------

TRANSMISSION = ('<transmission name="t1"><type>transmission_interface/SimpleTransmission'
                '</type><joint name="j1"><hardwareInterface>EffortJointInterface'
                '</hardwareInterface></joint><actuator name="m1"><mechanicalReduction>1'
                '</mechanicalReduction></actuator></transmission>'
                '<gazebo><joint name="stray"/></gazebo>')


def test_transmissions_are_not_joints():
    """A ``<transmission>`` names the joint it drives with a ``<joint>`` of its own,
    which has no type: it was read as a joint of the robot ("has no 'type'")."""
    plain = three_axes()
    with_blocks = plain.replace("</robot>", TRANSMISSION + "</robot>")
    a, b = loads_urdf(plain), loads_urdf(with_blocks)
    assert a.joints == b.joints and (a.base, a.tool) == (b.base, b.tool)


def test_joints_off_the_chain_are_not_rows():
    """A gripper's mimic and a floating joint off the chain do not stop the arm."""
    text = three_axes().replace("</robot>", '<link name="finger"/><link name="free"/>'
                                + joint("f", "l3", "finger", kind="prismatic")
                                .replace("</joint>", '<mimic joint="j3"/></joint>')
                                + joint("g", "l2", "free", kind="floating") + "</robot>")
    assert loads_urdf(text, tip_link="tool").n == 3
    with pytest.raises(MachineError) as info:
        loads_urdf(text, tip_link="finger")
    assert_one_line(info, "joint 'f'", "mimic")


def test_several_roots_are_named():
    text = three_axes().replace("</robot>", '<link name="stray"/><link name="other"/>'
                                + joint("s", "stray", "other") + "</robot>")
    for kwargs in ({}, {"tip_link": "tool"}):
        with pytest.raises(MachineError) as info:
            loads_urdf(text, **kwargs)
        assert_one_line(info, "2 root links ('base', 'stray')", "base_link")
    assert loads_urdf(text, base_link="base").n == 3
    assert loads_urdf(text, base_link="stray").n == 1


LOOPS = {
    "two": (robot(joint("j1", "base", "l1"), joint("j2", "l1", "l2"),
                  joint("j3", "l2", "l1"), links=("base", "l1", "l2")),
            "two parent joints"),
    "no root": (robot(joint("j1", "l1", "l2"), joint("j2", "l2", "l1"), links=("l1", "l2")),
                "links 'l1', 'l2' form a loop (joints 'j2', 'j1')"),
    "self": (robot(joint("j1", "base", "base"), links=("base",)),
             "links 'base' form a loop"),
    "beside": (robot(joint("j1", "base", "l1"), joint("j2", "l2", "l3"),
                     joint("j3", "l3", "l2"), links=("base", "l1", "l2", "l3")),
               "form a loop"),
}


@pytest.mark.parametrize("case", sorted(LOOPS))
@pytest.mark.parametrize("base", [None, "l2"])
def test_loops_are_refused_in_one_line(case, base):
    text, words = LOOPS[case]
    if base is not None and 'name="l2"' not in text:
        base = None
    with pytest.raises(MachineError) as info:
        loads_urdf(text, base_link=base)
    assert_one_line(info, words)


def test_base_link_inside_a_loop_never_hangs():
    """``base_link`` on a loop walked down it for ever; in a process with a timeout."""
    text, _ = LOOPS["no root"]
    code = ("import reconkin\ntry:\n    reconkin.loads_urdf(%r, base_link='l1')\n"
            "except reconkin.MachineError as exc:\n    print(exc)\n" % text)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("\n") == 1 and "form a loop" in proc.stdout


@pytest.mark.parametrize("options, words", [
    ({"angle_tol": -1e-6}, "angle_tol must be in [0, 0.01]"),
    ({"angle_tol": 0.5}, "angle_tol must be in [0, 0.01]"),
    ({"angle_tol": math.nan}, "angle_tol must be in"),
    ({"angle_tol": "1e-6"}, "angle_tol must be a number, got str"),
    ({"angle_tol": True}, "angle_tol must be a number, got bool"),
    ({"angle_tol": 1e-6j}, "angle_tol must be a number, got complex"),
    ({"residual_tol": 0}, "residual_tol must be in (0, inf]"),
    ({"residual_tol": -1}, "residual_tol must be in (0, inf]"),
])
def test_bad_tolerances(options, words):
    with pytest.raises(MachineError) as info:
        loads_urdf(three_axes(), **options)
    assert_one_line(info, words)



@pytest.mark.parametrize("xyz", ["1e300 0 0", "0 1e10 0"])
@pytest.mark.parametrize("at", ["j2", "t"])
def test_origins_beyond_reach_are_refused_naming_the_joint(xyz, at):
    """An origin of 1e300 m (whose square overflows) or of 1e10 m is one line naming
    the joint, never a traceback from the linear algebra nor a line about a DH 'a'."""
    far = {name: xyz if name == at else near for name, near in
           (("j2", "0.3 0 0"), ("t", "0.1 0 0"))}
    text = robot(joint("j1", "base", "l1", "0 0 0.1"), joint("j2", "l1", "l2", far["j2"]),
                 joint("t", "l2", "tool", far["t"], kind="fixed"),
                 links=("base", "l1", "l2", "tool"))
    with pytest.raises(MachineError) as info:
        loads_urdf(text, length_unit="mm")
    assert_one_line(info, f"joint '{at}': origin xyz (m) must be within ±1e+09")
