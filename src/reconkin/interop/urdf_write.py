"""URDF export: a machine as a URDF robot (the layout is in :mod:`reconkin.interop.urdf`)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import MachineError
from ..frames import rotation_to_rpy
from ..model import MachineModel as Machine, short_repr
from ._common import clean, fixed_parts, peer_joint, peer_joint_names, placements, si_scale

__all__ = ["to_urdf", "urdf_scale", "UNBOUNDED"]

#: The limits written for a T joint without limits (metres), read back as none.
UNBOUNDED = 1e9

_XML_INVALID = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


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
    what = f"URDF export of {short_repr(machine.name)}"
    moving = peer_joint_names(machine, {"base", "tool_joint"} | {
        f"joint{i}_dh" for i in range(1, machine.n + 1)}, what)
    for i, (joint, F) in enumerate(zip(machine.joints, fixed_parts(machine, scale)), 1):
        lo, hi = joint.limits
        kind = peer_joint(joint, i, "urdf", what)
        if joint.is_rotational and joint.qlim is None:
            kind = "continuous"
        elif not joint.is_rotational:
            lo, hi = ((-UNBOUNDED, UNBOUNDED) if joint.qlim is None
                      else (lo * scale, hi * scale))
        element = _joint(robot, moving[i - 1], kind, f"link{i - 1}", f"joint{i}_child")
        ET.SubElement(element, "axis", xyz="0 0 1")
        if kind != "continuous":
            ET.SubElement(element, "limit", lower=_number(lo), upper=_number(hi),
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
