"""URDF import, first half: the XML of a URDF robot to the chain of its joints.

Only the ``<link>`` and ``<joint>`` elements of ``<robot>`` itself are read; the
document is parsed by the standard library after refusing document type declarations
(so no entity is ever expanded). :mod:`reconkin.interop.urdf_dh` makes the DH table
of the chain.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ..errors import MachineError
from ..frames import placement_matrix
from ..model import MAX_LENGTH, short_repr
from ._common import SI_SCALE
from .urdf_write import UNBOUNDED

__all__ = ["UrdfJoint", "parse_robot", "chain_joints", "MAX_ORIGIN"]

#: Largest coordinate of a joint's origin (metres): a machine's largest length
#: (:data:`reconkin.model.MAX_LENGTH`) in its smallest unit, millimetres.
MAX_ORIGIN = MAX_LENGTH * min(SI_SCALE.values())

_DTD = re.compile(r"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST)", re.IGNORECASE)


def parse_robot(text: object, origin: str) -> ET.Element:
    """The ``<robot>`` element of URDF ``text``, or a MachineError naming ``origin``."""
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
    return root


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


def chain_joints(root: ET.Element, base_link: "str | None", tip_link: "str | None"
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
