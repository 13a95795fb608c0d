"""URDF: a machine as a URDF robot, and the DH table of a URDF serial chain.

Export (:func:`to_urdf`) writes SI units: lengths converted from the machine's
``length_unit`` (``mm``, ``cm``, ``m``, ``in``; any other unit is refused), angles and
limits of R joints in radians. The layout makes every DH frame a link::

    world --base (fixed)--> link0 --joint1--> joint1_child --joint1_dh (fixed)--> link1
      ... --jointn--> jointn_child --jointn_dh (fixed)--> linkn --tool_joint (fixed)--> tool

``base`` holds the base placement, ``joint<i>`` (``revolute``, ``continuous`` or
``prismatic``, axis z, origin identity) the motion of joint i about or along
``z_{i−1}``, ``joint<i>_dh`` the rest of row i (``Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` at q = 0),
``tool_joint`` the tool placement; so the pose of ``link<i>`` is ``base · ⁰T_i`` and
that of ``tool`` is reconkin's tool pose, at the same q (T joints in metres). An R
joint without limits is ``continuous``; a T joint without limits gets
``lower="-1e9" upper="1e9"`` (URDF requires limits on a prismatic joint), which
:func:`from_urdf` reads back as no limits. ``effort`` and ``velocity`` are written as
0 (unknown: reconkin is kinematics only).

Import (:func:`from_urdf`, :func:`loads_urdf`) follows the chain from ``base_link``
to ``tip_link`` through ``revolute``, ``continuous``, ``prismatic`` and ``fixed``
joints (only the ``<link>`` and ``<joint>`` elements of ``<robot>`` itself: a
``<transmission>``'s ``<joint>`` is not a joint) and recovers a standard DH table with
base and tool frames by the classic construction: ``z_{i−1}`` is the axis of joint i at
q = 0, ``x_i`` the common normal of consecutive axes (for parallel axes the one
through the previous origin, d_i = 0; for collinear axes the previous x, a_i = d_i =
0), frame 0 on the first axis nearest the base link's origin, frame n on the tip's z
axis (on a parallel of the last axis through the tip's origin when the two axes are
within 3° of parallel); fixed joints fold into the neighbouring transforms.

Values within ``angle_tol`` (default :data:`ANGLE_TOL`, 1e-6 rad) of exact are made
exact first: origin angles near a multiple of π/2 (π written ``3.141592653``), axis
components near 0, and consecutive axes near parallel or perpendicular; so nearly
parallel axes give the parallel-axis rows, not a common normal far away (whose large
d values cancel, losing about ``log10(1/sin γ)`` digits for an angle γ between the
axes). The machine is then compared with the file's own forward kinematics at 49
joint vectors (:mod:`reconkin.interop._residual`); the residual, the largest pose
difference, is in the machine's ``source`` (and returned with ``report=True``), and
a residual above ``residual_tol`` (default :data:`RESIDUAL_TOL`: 1e-5 of the chain's
reach, 1e-5 rad) is refused. The table may differ from the one exported by
equivalent choices (the sign of an x axis, with θ offsets of 180° and twists of
opposite sign; d moved between rows along parallel axes; a last row that puts frame
n on the tool's z axis).

The XML is read with the standard library after refusing document type
declarations (so no entity is ever expanded) and files over 1 MiB; nothing of the
file is evaluated.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import MachineError
from ..frames import placement_matrix, rotation_to_rpy
from ..model import MAX_LENGTH, Joint, Machine, Placement, short_repr
from ._common import SI_SCALE, clean, fixed_parts, peer_joint, placements, si_scale
from ._residual import UrdfResidual, residual

__all__ = ["to_urdf", "from_urdf", "loads_urdf", "urdf_scale", "UNBOUNDED", "UrdfResidual",
           "ANGLE_TOL", "RESIDUAL_TOL"]

#: The limits written for a T joint without limits (metres), read back as none.
UNBOUNDED = 1e9
#: Angles and axis directions within this (rad) of exact are made exact by default
#: (0, ±π/2 or π; parallel or perpendicular): it covers π written to 9 digits
#: (``3.141592653`` is 5.9e-10 from π) and more.
ANGLE_TOL = 1e-6
#: The least ``angle_tol`` used (rad): differences of rounding only.
ROUNDING_ANGLE = 1e-12
#: The default largest pose difference allowed between the file and the recovered
#: machine (positions relative to the chain's reach, orientations in radians).
RESIDUAL_TOL = 1e-5
#: Frame n goes on the tip's z axis when it makes at least this sine with the last joint
#: axis (or is parallel to it), else on a parallel of the last axis through the tip
#: origin: a common normal of nearly parallel axes lies far away and costs digits.
TIP_SINE = 0.05
#: Lengths below this fraction of the chain's size are 0 (rounding).
LENGTH_TOL = 1e-12
#: Largest coordinate of a joint's origin (metres): a machine's largest length
#: (:data:`reconkin.model.MAX_LENGTH`) in its smallest unit, millimetres.
MAX_ORIGIN = MAX_LENGTH * min(SI_SCALE.values())

_XML_INVALID = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_DTD = re.compile(r"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST)", re.IGNORECASE)


def urdf_scale(machine: Machine) -> float:
    """Metres per length unit of ``machine`` (what :func:`to_urdf` multiplies by)."""
    return si_scale(machine.length_unit, f"URDF export of {short_repr(machine.name)}")


def _xml_text(text: str) -> str:
    """``text`` without the characters XML 1.0 cannot hold (control characters other
    than tab and newlines), each replaced by U+FFFD; quotes, ``<``, ``&`` and newlines
    are escaped by the writer."""
    return _XML_INVALID.sub("\ufffd", text)


def _number(x: float) -> str:
    return repr(float(x) + 0.0)


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    """An ``<origin xyz rpy>`` of the 4×4 ``T`` (nothing for the identity)."""
    if np.array_equal(T, np.eye(4)):
        return
    rpy = rotation_to_rpy(T[:3, :3])
    ET.SubElement(parent, "origin", xyz=" ".join(_number(v) for v in T[:3, 3]),
                  rpy=" ".join(_number(clean(v, 1e-15)) for v in rpy))


def _joint(robot: ET.Element, name: str, kind: str, parent: str, child: str,
           origin: np.ndarray | None = None) -> ET.Element:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if origin is not None:
        _origin(joint, origin)
    return joint


def to_urdf(machine: Machine) -> str:
    """The machine as URDF text (SI units; see the module docstring for the layout).

    Raises
    ------
    MachineError
        The machine's ``length_unit`` is not one of mm, cm, m, in.

    Examples
    --------
    >>> import reconkin
    >>> text = to_urdf(reconkin.load("pa10-6c"))
    >>> '<link name="tool" />' in text, '<joint name="joint6" type="continuous">' in text
    (True, True)
    """
    if not isinstance(machine, Machine):
        raise MachineError(f"to_urdf: expected a Machine, got {type(machine).__name__}")
    scale = urdf_scale(machine)
    base, tool = placements(machine, scale)
    robot = ET.Element("robot", name=_xml_text(machine.name))
    names = ["world", "link0"]
    for i in range(1, machine.n + 1):
        names += [f"joint{i}_child", f"link{i}"]
    for name in names + ["tool"]:
        ET.SubElement(robot, "link", name=name)
    _joint(robot, "base", "fixed", "world", "link0", base)
    for i, (joint, F) in enumerate(zip(machine.joints, fixed_parts(machine, scale)), 1):
        lo, hi = joint.limits
        kind = peer_joint(joint, i, "urdf", f"URDF export of {short_repr(machine.name)}")
        if joint.is_rotational and joint.qlim is None:
            kind = "continuous"
        elif not joint.is_rotational:
            lo, hi = ((-UNBOUNDED, UNBOUNDED) if joint.qlim is None
                      else (lo * scale, hi * scale))
        moving = _joint(robot, f"joint{i}", kind, f"link{i - 1}", f"joint{i}_child")
        ET.SubElement(moving, "axis", xyz="0 0 1")
        if kind != "continuous":
            ET.SubElement(moving, "limit", lower=_number(lo), upper=_number(hi),
                          effort="0", velocity="0")
        _joint(robot, f"joint{i}_dh", "fixed", f"joint{i}_child", f"link{i}", F)
    _joint(robot, "tool_joint", "fixed", f"link{machine.n}", "tool", tool)
    ET.indent(robot)
    text = _char_refs(ET.tostring(robot, encoding="unicode"))
    return '<?xml version="1.0"?>\n' + text + "\n"


def _char_refs(xml: str) -> str:
    """``xml`` with every character that is not printable (a bidirectional override
    U+202E in a name, which would reorder the file's text on screen) but the line
    breaks of its indentation written as a character reference (``&#x202E;``)."""
    if xml.isprintable():
        return xml
    return "".join(ch if ch.isprintable() or ch == "\n" else f"&#x{ord(ch):X};" for ch in xml)


# --- reading ----------------------------------------------------------------------------

@dataclass(frozen=True)
class UrdfJoint:
    """A joint of a URDF file as written: ``origin`` (4×4) from its ``xyz`` and ``rpy``,
    ``axis`` a unit vector (0 for none), ``limits`` None for none (or
    ±:data:`UNBOUNDED` on a prismatic joint), ``mimic`` whether it follows another."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple
    axis: np.ndarray
    limits: "tuple[float, float] | None"
    mimic: bool
    origin: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", placement_matrix(self.xyz, self.rpy))

    @property
    def moving(self) -> bool:
        return self.kind != "fixed"


def _floats(text: "str | None", count: int, default: tuple, what: str,
            bound: float = math.inf) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    parts = text.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise MachineError(f"{what} must be {count} numbers, got {short_repr(text)}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise MachineError(f"{what} must be {count} finite numbers, got {short_repr(text)}")
    if not all(abs(v) <= bound for v in values):
        raise MachineError(f"{what} must be within ±{bound:g}, got {short_repr(text)}")
    return np.array(values)


def _attribute(element: ET.Element, key: str, what: str) -> str:
    value = element.get(key)
    if value is None:
        raise MachineError(f"{what} has no {key!r} attribute")
    return value


def _read_joint(element: ET.Element) -> UrdfJoint:
    name = _attribute(element, "name", "a <joint>")
    what = f"joint {short_repr(name)}"
    kind = _attribute(element, "type", what)
    links = []
    for tag in ("parent", "child"):
        node = element.find(tag)
        if node is None:
            raise MachineError(f"{what}: no <{tag}> element")
        links.append(_attribute(node, "link", f"{what}: <{tag}>"))
    node = element.find("origin")
    xyz = _floats(None if node is None else node.get("xyz"), 3, (0, 0, 0),
                  f"{what}: origin xyz (m)", MAX_ORIGIN)
    rpy = _floats(None if node is None else node.get("rpy"), 3, (0, 0, 0),
                  f"{what}: origin rpy")
    node = element.find("axis")
    axis = _floats(None if node is None else node.get("xyz"), 3, (1, 0, 0), f"{what}: axis")
    norm = float(np.linalg.norm(axis))
    limits = None
    node = element.find("limit")
    if kind in ("revolute", "prismatic") and node is not None:
        lo = _floats(node.get("lower"), 1, (0,), f"{what}: limit lower")[0]
        hi = _floats(node.get("upper"), 1, (0,), f"{what}: limit upper")[0]
        if not lo <= hi:
            raise MachineError(f"{what}: limit lower {lo:g} is above upper {hi:g}")
        if not (kind == "prismatic" and lo <= -UNBOUNDED and hi >= UNBOUNDED):
            limits = (float(lo), float(hi))
    return UrdfJoint(name, kind, links[0], links[1], tuple(xyz), tuple(rpy),
                     axis / norm if norm > 1e-12 else np.zeros(3), limits,
                     element.find("mimic") is not None)


def _check_row(joint: UrdfJoint) -> None:
    """MachineError unless the chain's ``joint`` can be (part of) a row of a DH table."""
    what = f"joint {short_repr(joint.name)}"
    if joint.kind not in ("revolute", "continuous", "prismatic", "fixed"):
        raise MachineError(f"{what}: type {short_repr(joint.kind)} cannot be a row of a DH "
                           f"table (revolute, continuous, prismatic and fixed joints can)")
    if joint.mimic:
        raise MachineError(f"{what}: a mimic joint follows another joint; a DH table has "
                           f"one independent variable per joint")
    if joint.moving and not joint.axis.any():
        raise MachineError(f"{what}: its axis has no direction; a DH table cannot "
                           f"represent it")


def _names(names: "list[str]", most: int = 6) -> str:
    """``'a', 'b', 'c'`` for a message, the first ``most`` names and how many more."""
    shown = ", ".join(short_repr(n) for n in names[:most])
    return shown if len(names) <= most else f"{shown} and {len(names) - most} more"


def _tree(root: ET.Element) -> "tuple[list[str], dict[str, UrdfJoint], dict]":
    """The robot's links, the joint above each link and the joints below each, checked:
    known links, one parent joint per link, no loop. Only the ``<link>`` and ``<joint>``
    elements of ``<robot>`` itself count (the ``<joint>`` of a ``<transmission>`` names
    an actuated joint, it is not one); a link or joint name defined twice is refused."""
    links = [_attribute(e, "name", "a <link>") for e in root.findall("link")]
    if not links:
        raise MachineError("the robot has no links")
    seen: set[str] = set()
    for link in links:
        if link in seen:
            raise MachineError(f"link {short_repr(link)} is defined twice")
        seen.add(link)
    parent_of: dict[str, UrdfJoint] = {}
    children: dict[str, list[UrdfJoint]] = {}
    names: set[str] = set()
    for j in (_read_joint(e) for e in root.findall("joint")):
        if j.name in names:
            raise MachineError(f"joint {short_repr(j.name)} is defined twice")
        names.add(j.name)
        for link in (j.parent, j.child):
            if link not in seen:
                raise MachineError(f"joint {short_repr(j.name)}: unknown link "
                                   f"{short_repr(link)}")
        if j.child in parent_of:
            raise MachineError(f"link {short_repr(j.child)} has two parent joints "
                               f"({short_repr(parent_of[j.child].name)}, "
                               f"{short_repr(j.name)}): a loop, not a serial chain")
        parent_of[j.child] = j
        children.setdefault(j.parent, []).append(j)
    _refuse_loop(links, parent_of)
    return links, parent_of, children


def _refuse_loop(links: "list[str]", parent_of: "dict[str, UrdfJoint]") -> None:
    """MachineError naming the links and joints of a loop of parent joints, if any
    (each link is walked up once: linear time)."""
    rooted: set[str] = set()
    for link in links:
        path: list[str] = []
        on_path: set[str] = set()
        while link not in rooted and link in parent_of:
            if link in on_path:
                loop = path[path.index(link):]
                raise MachineError(
                    f"links {_names(loop)} form a loop (joints "
                    f"{_names([parent_of[n].name for n in loop])}): a URDF robot is a tree")
            path.append(link)
            on_path.add(link)
            link = parent_of[link].parent
        rooted.update(path)


def _chain(root: ET.Element, base_link: "str | None", tip_link: "str | None"
           ) -> list[UrdfJoint]:
    """The joints from ``base_link`` to ``tip_link`` (defaults: the only root, the only
    leaf below ``base_link``)."""
    links, parent_of, children = _tree(root)
    known = set(links)
    for given, what in ((base_link, "base_link"), (tip_link, "tip_link")):
        if given is not None and given not in known:
            raise MachineError(f"{what}: unknown link {short_repr(given)} (links: "
                               f"{_names(links)})")
    if base_link is None:
        roots = [n for n in links if n not in parent_of]
        if len(roots) > 1:
            raise MachineError(f"the robot has {len(roots)} root links ({_names(roots)}); "
                               f"give base_link to choose the chain")
        base_link = roots[0]
    if tip_link is None:
        link = base_link
        while children.get(link):
            below = children[link]
            if len(below) > 1:
                raise MachineError(f"link {short_repr(link)} branches into "
                                   f"{_names([j.child for j in below])}; "
                                   f"give tip_link to choose the chain")
            link = below[0].child
        tip_link = link
    if tip_link == base_link:
        raise MachineError(f"base_link and tip_link are the same link "
                           f"{short_repr(base_link)}")
    path, link = [], tip_link
    while link != base_link and link in parent_of:
        path.append(parent_of[link])
        link = parent_of[link].parent
    if link != base_link:
        raise MachineError(f"tip_link {short_repr(tip_link)} is not below base_link "
                           f"{short_repr(base_link)}")
    for joint in path[::-1]:
        _check_row(joint)
    return path[::-1]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _sign_towards(x: np.ndarray, x_prev: np.ndarray) -> np.ndarray:
    """``±x``, the one closer to ``x_prev`` (the smaller θ offset)."""
    return -x if float(x @ x_prev) < 0 else x


def _snap_angle(angle: float, tol: float) -> float:
    """``angle`` (rad), or the multiple of π/2 within ``tol`` of it."""
    k = round(angle / (math.pi / 2))
    exact = math.pi / 2 * k + 0.0
    return exact if abs(angle - exact) <= tol else angle


def _snapped(joint: UrdfJoint, tol: float) -> UrdfJoint:
    """``joint`` with every origin rpy angle within ``tol`` of a multiple of π/2 made
    that multiple and every component of its unit axis within ``tol`` of 0 made 0."""
    small = (np.abs(joint.axis) <= tol) & (joint.axis != 0)
    rpy = tuple(_snap_angle(v, tol) for v in joint.rpy)
    if rpy == joint.rpy and not small.any():
        return joint
    return replace(joint, rpy=rpy, axis=_unit(np.where(small, 0.0, joint.axis))
                   if small.any() else joint.axis)


def _snap_axis(z: np.ndarray, w: np.ndarray, tol: float) -> "tuple[np.ndarray, bool]":
    """The unit direction ``w`` made exactly parallel (±z) or perpendicular to the unit
    ``z`` when it is within ``tol`` (rad) of it, and whether it is parallel."""
    cos = float(z @ w)
    if float(np.linalg.norm(np.cross(z, w))) <= tol:
        return (z if cos > 0 else -z), True
    if abs(cos) <= tol:
        return _unit(w - cos * z), False
    return w, False


def _next_frame(o: np.ndarray, x: np.ndarray, z: np.ndarray, p: np.ndarray,
                w: np.ndarray, size: float, tol: float):
    """DH frame on the axis ``(p, w)`` after the frame ``(o, x, z)``, ``w`` snapped by
    :func:`_snap_axis`, and the row ``(θ, d, a, α)`` between the two:
    ``(o', x', w', (θ, d, a, α))``."""
    w, parallel = _snap_axis(z, w, tol)
    r = p - o
    if not parallel:                                    # skew or intersecting axes
        c = np.cross(z, w)
        s = float(np.linalg.norm(c))
        # feet of the common normal, o + t z and p + u w, in the form that loses the
        # fewest digits for nearly parallel axes (an error of ε|r|/s, not ε|r|/s²)
        t = float(np.cross(r, w) @ c) / (s * s)
        u = float(np.cross(r, z) @ c) / (s * s)
        foot, o_next = o + t * z, p + u * w
        x_next = _sign_towards(c / s, x)
        d = t
    else:                                               # parallel or collinear
        perp = r - float(r @ z) * z
        dist = float(np.linalg.norm(perp))
        if dist > LENGTH_TOL * size:
            x_next = _sign_towards(perp / dist, x)
            o_next = p - float(r @ w) * w
        else:
            x_next, o_next = x, o
        foot, d = o, 0.0
    a = float((o_next - foot) @ x_next)
    theta = math.atan2(float(np.cross(x, x_next) @ z), float(x @ x_next))
    alpha = math.atan2(float(np.cross(z, w) @ x_next), float(z @ w))
    return o_next, x_next, w, (theta, d, a, alpha)


def _frame(o: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 2] = x, z
    T[:3, 1] = np.cross(z, x)
    T[:3, 3] = o
    return T


def _placement(T: np.ndarray, scale: float, size: float, angle_unit: str
               ) -> "Placement | None":
    xyz = [_length(v, scale, size) for v in T[:3, 3]]
    rpy = [clean(v, 1e-15) for v in rotation_to_rpy(T[:3, :3])]
    if angle_unit == "deg":
        rpy = [_degrees(v) for v in rpy]
    placement = Placement(xyz=tuple(xyz), rpy=tuple(rpy))
    return None if placement.is_identity else placement


def _length(value: float, scale: float, size: float) -> float:
    """A length of the chain (metres) in the machine's unit, with the rounding noise
    of the conversion removed: 0 below ``LENGTH_TOL · size``, else the nearest number
    of 12 significant digits when it is within ``1e-14 · size`` (20.299999999999983 mm
    is 20.3 mm)."""
    value = clean(value, LENGTH_TOL * size) / scale
    short = float(f"{value:.12g}")
    return short if abs(short - value) * scale <= 1e-14 * size else value


def _degrees(angle: float) -> float:
    """``angle`` (rad) in degrees, rounding noise (< 1e-11°) around an integer removed."""
    value = math.degrees(angle)
    nearest = round(value)
    return float(nearest) if abs(value - nearest) < 1e-11 else value


def dh_from_chain(joints: list[UrdfJoint], *, name: str, source: str, length_unit: str,
                  angle_unit: str, angle_tol: float) -> Machine:
    """The standard DH machine of a chain of URDF joints (the module docstring), the
    joints snapped by :func:`_snapped` and consecutive axes by :func:`_snap_axis` within
    ``angle_tol`` (rad, at least :data:`ROUNDING_ANGLE`)."""
    tol = max(angle_tol, ROUNDING_ANGLE)
    joints = [_snapped(j, tol) for j in joints]
    scale = SI_SCALE[length_unit]
    P = np.eye(4)
    axes, moving = [], []
    for joint in joints:
        P = P @ joint.origin
        if joint.moving:
            axes.append((P[:3, 3].copy(), P[:3, :3] @ joint.axis))
            moving.append(joint)
    if not moving:
        raise MachineError("no revolute, continuous or prismatic joint between base_link "
                           "and tip_link")
    tip = P
    size = 1.0 + max(float(np.abs(j.origin[:3, 3]).sum()) for j in joints)
    p1, z0 = axes[0]
    o = p1 - float(p1 @ z0) * z0               # on the first axis, nearest the base origin
    x = np.array([1.0, 0, 0]) - z0[0] * z0
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0, 1.0, 0]) - z0[1] * z0
    x, z = _unit(x), _unit(z0)
    base = _frame(o, x, z)
    rows = []
    last = axes[-1][1]
    tip_z = tip[:3, 2]
    sine = float(np.linalg.norm(np.cross(last, tip_z)))
    if tol < sine < TIP_SINE:
        tip_z = last        # frame n on a parallel of the last axis, not far away
    targets = axes[1:] + [(tip[:3, 3], tip_z)]
    for joint, (p, w) in zip(moving, targets):
        o, x, z, row = _next_frame(o, x, z, p, _unit(w), size, tol)
        rows.append((joint, row))
    tool = np.linalg.solve(_frame(o, x, z), tip)
    out = []
    for joint, (theta, d, a, alpha) in rows:
        rot = joint.kind != "prismatic"
        angles = [clean(theta, 1e-15), clean(alpha, 1e-15)]
        if angle_unit == "deg":
            angles = [_degrees(v) for v in angles]
        qlim = joint.limits
        if qlim is not None:
            qlim = (tuple(_degrees(v) for v in qlim) if rot and angle_unit == "deg"
                    else qlim if rot else tuple(v / scale for v in qlim))
        out.append(Joint("R" if rot else "T", theta=angles[0],
                         d=_length(d, scale, size), a=_length(a, scale, size),
                         alpha=angles[1],
                         angle_unit=angle_unit, qlim=qlim))
    return Machine(name=name, joints=tuple(out), source=source, length_unit=length_unit,
                   angle_unit=angle_unit, base=_placement(base, scale, size, angle_unit),
                   tool=_placement(tool, scale, size, angle_unit))


def _tolerance(value: object, key: str, most: float, zero: bool = True) -> float:
    """``value`` as a float in [0, most] ((0, most] without ``zero``), else MachineError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise MachineError(f"from_urdf: {key} must be a number, got {type(value).__name__}")
    if not 0 <= value <= most or (value == 0 and not zero):
        low = "[0" if zero else "(0"
        raise MachineError(f"from_urdf: {key} must be in {low}, {most:g}], got "
                           f"{short_repr(value)}")
    return float(value)


def loads_urdf(text: str, base_link: "str | None" = None, tip_link: "str | None" = None,
               *, length_unit: str = "m", angle_unit: str = "rad", name: "str | None" = None,
               angle_tol: float = ANGLE_TOL, residual_tol: float = RESIDUAL_TOL,
               report: bool = False, origin: str = "<string>"
               ) -> "Machine | tuple[Machine, UrdfResidual]":
    """The machine of the serial chain of URDF ``text`` from ``base_link`` to
    ``tip_link`` (defaults: the only root, and the only leaf below ``base_link``).

    Parameters
    ----------
    text : str
        The URDF document.
    base_link, tip_link : str, optional
        Link names. Without ``base_link`` the robot must have one root link; without
        ``tip_link`` the chain below ``base_link`` must not branch. Links outside the
        chain are not read further (other branches, other trees).
    length_unit : {"m", "mm", "cm", "in"}
        Unit of the machine's lengths (the URDF's metres converted).
    angle_unit : {"rad", "deg"}
        Unit of the machine's θ, α, rpy and R-joint limits.
    name : str, optional
        The machine's name; default the robot's name.
    angle_tol : float
        Radians (default :data:`ANGLE_TOL`, 1e-6; at most 0.01): origin angles within
        it of a multiple of π/2 are that multiple, axis components within it of 0 are
        0, and consecutive joint axes within it of parallel or perpendicular are so.
    residual_tol : float
        The largest pose difference allowed between the file's links and the
        machine's over sampled joint vectors (default :data:`RESIDUAL_TOL`, 1e-5):
        positions relative to the chain's reach, orientations in radians
        (:mod:`reconkin.interop._residual`).
    report : bool
        Also return the :class:`UrdfResidual` (position, angle, link, reach, samples).
    origin : str
        Names the text in error messages.

    Returns
    -------
    Machine or (Machine, UrdfResidual)
        The machine, its ``source`` naming the file and the residual.

    Raises
    ------
    MachineError
        One line: not XML, a document type declaration, not a ``<robot>``, a loop,
        several root links without ``base_link``, a branch without ``tip_link``, an
        unknown link, a joint type other than revolute, continuous, prismatic or
        fixed (naming the joint), a residual above ``residual_tol`` (naming the link).
    """
    if length_unit not in SI_SCALE:
        raise MachineError(f"from_urdf: length_unit must be one of {', '.join(SI_SCALE)}, "
                           f"got {short_repr(length_unit)}")
    if angle_unit not in ("rad", "deg"):
        raise MachineError(f"from_urdf: angle_unit must be 'rad' or 'deg', got "
                           f"{short_repr(angle_unit)}")
    angle_tol = _tolerance(angle_tol, "angle_tol", 0.01)
    residual_tol = _tolerance(residual_tol, "residual_tol", math.inf, zero=False)
    if not isinstance(text, str):
        raise MachineError(f"{origin}: URDF text must be a str, got {type(text).__name__}")
    if _DTD.search(text):
        raise MachineError(f"{origin}: a document type declaration (<!DOCTYPE>, "
                           f"<!ENTITY>) is refused in a URDF file")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise MachineError(f"{origin}: not XML: {exc}") from None
    if root.tag != "robot":
        raise MachineError(f"{origin}: not a URDF file: the root element is "
                           f"<{short_repr(root.tag)}>, not <robot>")
    try:
        joints = _chain(root, base_link, tip_link)
        title = name if name is not None else (root.get("name") or "URDF robot")
        machine = dh_from_chain(joints, name=title if title.strip() else "URDF robot",
                                source=f"URDF {origin}", length_unit=length_unit,
                                angle_unit=angle_unit, angle_tol=angle_tol)
        found = residual(machine, joints, residual_tol)
    except MachineError as exc:
        raise MachineError(f"{origin}: {exc}") from None
    machine = replace(machine, source=f"URDF {origin} ({found})")
    return (machine, found) if report else machine


def from_urdf(path: "str | os.PathLike", base_link: "str | None" = None,
              tip_link: "str | None" = None, **options
              ) -> "Machine | tuple[Machine, UrdfResidual]":
    """The machine of the URDF file ``path`` (a regular UTF-8 file of at most 1 MiB):
    :func:`loads_urdf` with the same options.

    Examples
    --------
    >>> import os, tempfile, reconkin
    >>> path = os.path.join(tempfile.mkdtemp(), "ur5.urdf")
    >>> _ = open(path, "w").write(reconkin.load("ur5").to_urdf())
    >>> m = from_urdf(path, length_unit="mm", angle_unit="deg")
    >>> m.n, m.types, m.length_unit
    (6, 'RRRRRR', 'mm')
    >>> m, found = from_urdf(path, report=True)
    >>> found.position < 1e-12 and found.angle < 1e-12, found.samples
    (True, 49)
    """
    from ..io import read_text
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str):
        raise MachineError(f"from_urdf: the path must be a str or a path, got "
                           f"{type(path).__name__}")
    return loads_urdf(read_text(Path(path), "URDF file"), base_link, tip_link,
                      origin=path, **options)
