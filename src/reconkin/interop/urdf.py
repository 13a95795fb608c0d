"""URDF: a machine as a URDF robot, and the DH table of a URDF serial chain.

Export (:func:`to_urdf`) writes SI units: lengths converted from the machine's
``length_unit`` (``mm``, ``cm``, ``m``, ``in``; any other unit is refused), angles and
limits of R joints in radians. The layout makes every DH frame a link::

    world --base (fixed)--> link0 --joint1--> joint1_child --joint1_dh (fixed)--> link1
      ... --jointn--> jointn_child --jointn_dh (fixed)--> linkn --tool_joint (fixed)--> tool

``base`` holds the base placement, ``joint<i>`` (``revolute``, ``continuous`` or
``prismatic``, axis z, origin identity) the motion of joint i about or along
``z_{i−1}``, ``joint<i>_dh`` the rest of row i (``Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` at q = 0),
``tool_joint`` the tool placement; a joint with a name (``name = "C"`` in its machine
file) gives it to its moving joint in place of ``joint<i>``. So the pose of ``link<i>``
is ``base · ⁰T_i`` and that of ``tool`` is reconkin's tool pose, at the same q (T joints
in metres). An R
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
from dataclasses import replace
from pathlib import Path

from ..errors import MachineError
from ..machine import Machine
from ..model import short_repr
from ._common import SI_SCALE
from ._residual import UrdfResidual, residual
from .urdf_dh import dh_from_chain
from .urdf_read import chain_joints, parse_robot
from .urdf_write import UNBOUNDED, to_urdf, urdf_scale

__all__ = ["to_urdf", "from_urdf", "loads_urdf", "urdf_scale", "UNBOUNDED", "UrdfResidual",
           "ANGLE_TOL", "RESIDUAL_TOL"]

#: Angles and axis directions within this (rad) of exact are made exact by default
#: (0, ±π/2 or π; parallel or perpendicular): it covers π written to 9 digits
#: (``3.141592653`` is 5.9e-10 from π) and more.
ANGLE_TOL = 1e-6
#: The default largest pose difference allowed between the file and the recovered
#: machine (positions relative to the chain's reach, orientations in radians).
RESIDUAL_TOL = 1e-5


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
    root = parse_robot(text, origin)
    try:
        joints = chain_joints(root, base_link, tip_link)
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
