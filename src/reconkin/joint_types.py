"""Joint types: what a joint's variable does to its DH row, and everything that follows.

A joint of a standard DH table moves its row linearly in the joint variable ``q``
(the paper's eq. 3, with the table values as offsets)::

    θ = θ_table + R·q        d = d_table + T·q

``(R, T)`` are the type's **weights**: ``(1, 0)`` for a rotational joint, ``(0, 1)``
for a translational one. They are also the joint's contribution to the Jacobian,
column ``R [z × r; z] + T [z; 0]`` (eq. 14–19), so a type with other weights (a
helical joint: ``(1, p)`` for a pitch ``p``) needs no other equation.

A :class:`JointType` carries, besides its weights, the unit of its variable (an angle
or a length: limits, display and files), the range that sampling draws unlimited
values from, and its names in the peer libraries (URDF, Pinocchio, Robotics
Toolbox). Machine files and :class:`~reconkin.model.Joint` name a type by its letter;
:func:`joint_type` resolves the letter, and :func:`register` adds a new type.

This module is data: it imports nothing of the package but :mod:`reconkin.errors` and
:mod:`reconkin.options`.

Examples
--------
>>> joint_type("R").weights, joint_type("T").unit
((1, 0), 'length')
>>> link_parameters(joint_type("T"), 0.5, 2.0, 0.25)      # (θ, d) at q = 0.25
(0.5, 2.25)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import MachineError
from .options import short_repr

__all__ = ["JointType", "REVOLUTE", "PRISMATIC", "joint_type", "register", "letters",
           "unregister", "link_parameters", "UNITS"]

#: The units a joint variable can have: radians (degrees in a file written so) or
#: the machine's length unit.
UNITS = ("angle", "length")


@dataclass(frozen=True)
class JointType:
    """One kind of joint.

    Parameters
    ----------
    letter : str
        One capital letter, the type's name in machine files and ``Joint(letter)``.
    name : str
        A word for messages (``"rotational"``).
    weights : (R, T)
        ``∂θ/∂q`` and ``∂d/∂q`` (eq. 3). ``R`` is the integer 1 (the angle is
        ``θ_table + q``: the variable is an angle) or 0 (θ fixed: the variable is a
        length, and ``T`` must not vanish); ``T`` is the integer 0 or 1 where it is
        exact (the kinematics skips the products they make vanish), any real number
        else (a helical joint's pitch).
    urdf, pinocchio, toolbox : str or None
        The joint's name in a URDF (``"revolute"``), Pinocchio (``"RZ"`` for
        ``JointModelRZ``) and the Robotics Toolbox (``"RevoluteDH"``); None where
        the peer has no such joint (the conversion then refuses the machine).
    """

    letter: str
    name: str
    weights: tuple
    urdf: str | None = None
    pinocchio: str | None = None
    toolbox: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.letter, str) and len(self.letter) == 1
                and self.letter.isascii() and self.letter.isupper()):
            raise MachineError(f"a joint type's letter must be one capital letter, got "
                               f"{self.letter!r}")
        R, T = self.weights
        if (type(R) is not int or R not in (0, 1) or isinstance(T, bool)
                or not isinstance(T, (int, float)) or not math.isfinite(T) or R == T == 0):
            raise MachineError(f"joint type {self.letter!r}: weights must be (1, T) or "
                               f"(0, T), T a finite number, not (0, 0); got "
                               f"{self.weights!r}")

    @property
    def unit(self) -> str:
        """The unit of the joint variable and its limits, one of :data:`UNITS`: an
        angle (radians in the library) when it turns θ, else a length."""
        return UNITS[0] if self.weights[0] == 1 else UNITS[1]

    @property
    def is_rotational(self) -> bool:
        """True when the variable is an angle (radians in the library)."""
        return self.weights[0] == 1

    def sampling_range(self, length: float) -> tuple[float, float]:
        """The range unlimited values of this joint are drawn from: ``(-π, π)`` for an
        angle, ``(-length, length)`` for a length (the machine's characteristic
        length)."""
        return (-math.pi, math.pi) if self.is_rotational else (-length, length)


def link_parameters(kind: JointType, theta: Any, d: Any, q: Any) -> tuple[Any, Any]:
    """``(θ, d)`` of a row with its joint variable added (eq. 3), in any algebra.

    The one place the joint variable enters a DH row. Only ``+`` and ``*`` are used,
    so ``theta``, ``d`` and ``q`` may be floats, NumPy arrays, SymPy or SymEngine
    expressions, or C expressions (:mod:`reconkin.native.cemit`).

    Parameters
    ----------
    kind : JointType
    theta, d : scalar
        The table's θ (radians) and d.
    q : scalar
        The joint variable.
    """
    R, T = kind.weights                      # R is 0 or 1; a weight 1 adds q itself
    if R:
        theta = theta + q
    if T:
        d = d + q if T == 1 else d + T * q
    return theta, d


REVOLUTE = JointType("R", "rotational", (1, 0), urdf="revolute", pinocchio="RZ",
                     toolbox="RevoluteDH")
PRISMATIC = JointType("T", "translational", (0, 1), urdf="prismatic", pinocchio="PZ",
                      toolbox="PrismaticDH")

_REGISTRY: dict[str, JointType] = {"R": REVOLUTE, "T": PRISMATIC}


def letters() -> tuple[str, ...]:
    """The letters of the known joint types, in the order they were registered."""
    return tuple(_REGISTRY)


def _expected() -> str:
    names = [repr(k) for k in _REGISTRY]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def joint_type(letter: object, what: str = "joint 'type'") -> JointType:
    """The joint type named by ``letter``, or a one-line MachineError naming ``what``.

    >>> joint_type("X")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: joint 'type' must be 'R' or 'T', got 'X'
    """
    kind = _REGISTRY.get(letter) if isinstance(letter, str) else None
    if kind is None:
        raise MachineError(f"{what} must be {_expected()}, got {short_repr(letter)}")
    return kind


def register(kind: JointType) -> JointType:
    """Make ``kind`` known by its letter: ``Joint(kind.letter)`` and machine files then
    accept it. A letter already taken raises MachineError.

    The kinematics (forward kinematics, both Jacobian methods, in every backend that
    is generated from :mod:`reconkin.kinematics`) follow from the weights alone;
    a peer library is reached only where the type names its joint there.
    """
    if kind.letter in _REGISTRY:
        raise MachineError(f"joint type {kind.letter!r} is already registered")
    _REGISTRY[kind.letter] = kind
    return kind


def unregister(letter: str) -> None:
    """Forget the type registered as ``letter`` (not ``"R"`` or ``"T"``); machines
    already built with it keep it."""
    if letter in ("R", "T"):
        raise MachineError(f"joint type {letter!r} is built in and cannot be unregistered")
    joint_type(letter)
    del _REGISTRY[letter]
