"""Joints and machines: a serial chain described by a standard Denavit–Hartenberg table.

This module holds the data and its validation only and imports nothing of the
package but :mod:`reconkin.errors`, :mod:`reconkin.options`,
:mod:`reconkin.joint_types` (data too) and :mod:`reconkin.support.display` (its tables,
standard library only). :class:`MachineModel` is a machine's data; the algorithms
are functions of it in the modules above, and :class:`reconkin.Machine`
(:mod:`reconkin.machine`) is the same data with those algorithms as its methods.

Every joint follows the paper's link transform (Filiposka, Djuric, ElMaraghy 2014,
equation 1, named in its text but not printed there), standard DH:
``A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``.
The joint variable ``q_i`` adds to the table value: ``θ_i = q_i + θ_table`` for a
rotational joint (type ``"R"``), ``d_i = q_i + d_table`` for a translational joint
(type ``"T"``); this is the paper's ``R_i θ_i + T_i θ_DHi`` and ``R_i d_DHi + T_i d_i``
(Table 1, equation 3) with the table values as offsets. A joint's letter names a
:class:`~reconkin.joint_types.JointType` (:attr:`Joint.kind`), which says so.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np

from .support.display import Tabular, machine_repr, machine_table
from .errors import MachineError
from .joint_types import JointType, joint_type
from .options import FRAMES, METHODS, short_repr
from .values import (MAX_ANGLE, MAX_LENGTH, check_qlim, check_text, finite_number,
                     number_list, real_numbers, reduced_radians)

__all__ = ["Joint", "MachineModel", "joint_name_problem", "Placement", "ModifiedTable",
           "DHRow", "JOINT_TYPES", "ANGLE_UNITS", "CONVENTIONS", "METHODS", "FRAMES",
           "MAX_JOINTS", "MAX_LENGTH", "MAX_ANGLE", "check_text", "short_repr",
           "real_numbers", "reduced_radians"]

#: The letters of the built-in joint types (:func:`reconkin.joint_types.letters` also
#: lists the registered ones).
JOINT_TYPES = ("R", "T")
ANGLE_UNITS = ("deg", "rad")
#: The DH conventions a table may be written in: standard (``A_i = Rz(θ_i) Tz(d_i)
#: Tx(a_i) Rx(α_i)``) and modified (Craig: ``Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)``).
CONVENTIONS = ("standard", "modified")

#: Most joints of a machine. The numeric work is linear in n, but the symbolic work
#: (codegen, singularities, ``jacobian --symbolic``) grows exponentially with n: a
#: general 12-joint table already takes seconds, a 16-joint one minutes.
MAX_JOINTS = 64
@dataclass(frozen=True)
class Joint:
    """One joint and its link: a row of a standard DH table.

    Parameters
    ----------
    type : {"R", "T"} or a registered letter
        ``"R"`` rotational (the joint variable adds to θ), ``"T"`` translational
        (the joint variable adds to d). The paper's ``R_i = 1, T_i = 0`` and
        ``R_i = 0, T_i = 1`` (equation 3). The letter names a
        :class:`~reconkin.joint_types.JointType` (:attr:`kind`); see
        :func:`reconkin.joint_types.register` for others.
    theta : float
        θ of the table, in ``angle_unit``: the offset added to q for an R joint, the
        fixed angle of a T joint.
    d : float
        d of the table, in the machine's length unit: the offset added to q for a T
        joint, the fixed offset of an R joint.
    a : float
        Link length, in the machine's length unit.
    alpha : float
        Link twist, in ``angle_unit``; any value (the GKM's restricted set of
        twists is a property of :mod:`reconkin.gkm`, not of a joint).
    angle_unit : {"rad", "deg"}
        Unit of ``theta`` and ``alpha`` as written; kept so that a machine file
        saves back exactly as it was read.
    qlim : (lo, hi), optional
        Range of the joint variable ``q`` (not of θ or d): ``angle_unit`` for an R
        joint, the machine's length unit for a T joint; ``lo <= hi``, finite. None
        (the default): no limits. Stored as written, so that a file saves back
        exactly; :attr:`MachineModel.limits` gives them in the library's units.
    name : str, optional
        The axis name that every output uses for the joint (``"C"``, ``"X"``): 1 to
        16 characters, a letter then letters, digits or underscores (as a G-code
        word). Empty (the default): the joint is ``q{i}``, i its place in the
        machine. The rules that involve the other joints (unique ignoring case,
        never another joint's default name) are checked by :class:`MachineModel`
        (:func:`joint_name_problem`).

    Examples
    --------
    >>> j = Joint("R", theta=0, d=317, a=0, alpha=-90, angle_unit="deg")
    >>> round(j.alpha_rad, 6)
    -1.570796
    """

    type: str
    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    angle_unit: str = "rad"
    qlim: "tuple[float, float] | None" = None
    name: str = ""

    def __post_init__(self) -> None:
        joint_type(self.type)
        if not isinstance(self.angle_unit, str) or self.angle_unit not in ANGLE_UNITS:
            raise MachineError(f"'angle_unit' must be 'deg' or 'rad', got "
                               f"{short_repr(self.angle_unit)}")
        for key in ("d", "a"):
            finite_number(getattr(self, key), f"joint '{key}'", MAX_LENGTH)
        for key in ("theta", "alpha"):
            finite_number(getattr(self, key), f"joint '{key}'", MAX_ANGLE,
                           f" {self.angle_unit}")
        if self.qlim is not None:
            object.__setattr__(self, "qlim", check_qlim(self.qlim, self.type,
                                                        self.angle_unit))

    @property
    def limits(self) -> tuple[float, float]:
        """``qlim`` in the library's units (rad for R, the length unit for T) as
        floats; ``(-inf, inf)`` when the joint has none. Degrees are converted with
        ``math.radians``, never reduced (a range of [-360, 360] stays two turns)."""
        if self.qlim is None:
            return (-math.inf, math.inf)
        lo, hi = (float(x) for x in self.qlim)
        if self.is_rotational and self.angle_unit == "deg":
            return (math.radians(lo), math.radians(hi))
        return (lo, hi)

    @property
    def kind(self) -> JointType:
        """The joint type the letter :attr:`type` names."""
        return joint_type(self.type)

    @property
    def is_rotational(self) -> bool:
        """True when the joint variable is an angle (an R joint: the paper's R_i = 1)."""
        return self.kind.is_rotational

    @property
    def theta_rad(self) -> float:
        """θ of the table in radians; degrees beyond ±180 reduced modulo 360 exactly
        first (see :func:`reduced_radians`)."""
        return reduced_radians(self.theta, self.angle_unit)

    @property
    def alpha_rad(self) -> float:
        """α of the table in radians, as :attr:`theta_rad`."""
        return reduced_radians(self.alpha, self.angle_unit)


@dataclass(frozen=True)
class Placement:
    """A fixed frame: the base of a machine on its table (world), or its tool on
    the last DH frame.

    Parameters
    ----------
    xyz : (x, y, z)
        Origin, in the machine's length unit.
    rpy : (roll, pitch, yaw)
        Orientation in the machine's angle unit, about fixed axes (the URDF
        convention): ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``.

    The transform is ``[[R, xyz], [0, 1]]`` (:func:`reconkin.frames.placement_matrix`).
    Values are stored as written (ints stay ints) so that a file saves back exactly.

    Examples
    --------
    >>> Placement(xyz=(0, 0, 120)).is_identity
    False
    """

    xyz: tuple = (0, 0, 0)
    rpy: tuple = (0, 0, 0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "xyz", number_list(self.xyz, "'xyz'", 3, MAX_LENGTH))
        object.__setattr__(self, "rpy", number_list(self.rpy, "'rpy'", 3, MAX_ANGLE))

    @property
    def is_identity(self) -> bool:
        """True when every value is 0 (the transform is the identity)."""
        return not any(self.xyz) and not any(self.rpy)

    def rpy_rad(self, angle_unit: str) -> tuple[float, float, float]:
        """``rpy`` in radians, read in ``angle_unit`` (as θ and α are: see
        :func:`reduced_radians`)."""
        return tuple(reduced_radians(float(a), angle_unit) for a in self.rpy)


@dataclass(frozen=True)
class ModifiedTable:
    """A table written in the modified DH convention (Craig; Khalil–Kleinfinger), as
    written: row i is a :class:`Joint` whose ``alpha`` and ``a`` are α_{i−1} and
    a_{i−1} (the twist and length of the link *before* joint i), and whose ``theta``,
    ``d``, ``type`` and ``qlim`` are those of joint i, as in Craig's tables and the
    Robotics Toolbox's MDH classes. ``base`` is the base placement as written.

    A :class:`Machine` keeps it to describe and save itself as written; its kinematics
    use the equivalent standard table (:mod:`reconkin.convention`).
    """

    joints: tuple
    base: "Placement | None" = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "joints", tuple(self.joints))
        except TypeError:
            raise MachineError("modified table: 'joints' must be a sequence of Joint") \
                from None
        if not all(isinstance(j, Joint) for j in self.joints):
            raise MachineError("modified table: every row must be a Joint")
        if self.base is not None and not isinstance(self.base, Placement):
            raise MachineError("modified table: 'base' must be a Placement or None")


@dataclass(frozen=True)
class MachineModel(Tabular):
    """A serial machine's data: a named chain of :class:`Joint` rows of a standard DH
    table, with its base and tool placements.

    Parameters
    ----------
    name : str
        Human-readable name.
    joints : sequence of Joint
        At least one joint; all written in ``angle_unit``.
    source : str
        Where the DH table was published.
    length_unit : str
        A label for the unit of every length (d, a, and the joint variable of a T
        joint); lengths are never rescaled.
    angle_unit : {"deg", "rad"}
        Unit of θ and α in the table. Joint variables of R joints are always radians
        in the library (the command-line tool reads degrees with ``--degrees``).
    base : Placement, optional
        Where frame 0 of the DH table stands in the world (the machine's table, or
        workshop); None: the world frame is frame 0.
    tool : Placement, optional
        The tool frame in the last DH frame n (tool length, tool orientation); None:
        the tool point is the origin of frame n.
    modified : ModifiedTable, optional
        For a machine described in the modified convention: the table as written.
        ``joints``, ``base`` and ``tool`` are then its exact standard equivalent
        (made by :func:`reconkin.convention.from_modified`; the kinematics use
        them), and :attr:`convention` is ``"modified"``.

    Attributes
    ----------
    dh : tuple of DHRow
        The table as rows of floats in radians, for the numeric kernels (made from
        ``joints`` with the machine; not a parameter, not compared).

    Notes
    -----
    This class is the data only: a frozen value, equal to another of the same
    fields, hashable, picklable. :class:`reconkin.Machine` adds the algorithms as
    methods (``fkine``, ``jacobian``, ...); what they make from a machine and keep is
    in its compiled state (:func:`reconkin.compiled`), never in the machine.

    Conventions shared by every method: the Jacobian is the geometric Jacobian of
    the tool point (the origin of the last frame when there is no tool), rows
    ``(v, ω)``, columns the joints; a joint's column is ``[z × (p − p_{i−1}); z]``
    for R and ``[z; 0]`` for T, in the world frame (``base · ⁰T_i``). The pose is
    ``base · ⁰Tₙ · tool``; see :mod:`reconkin.frames`.

    Examples
    --------
    >>> import reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> m.n, m.types
    (6, 'RRRRRR')
    """

    name: str
    joints: tuple[Joint, ...]
    source: str = ""
    length_unit: str = ""
    angle_unit: str = "rad"
    base: "Placement | None" = None
    tool: "Placement | None" = None
    modified: "ModifiedTable | None" = None
    dh: "tuple[DHRow, ...]" = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.modified is not None:
            if not isinstance(self.modified, ModifiedTable):
                raise MachineError(f"machine 'modified' must be a ModifiedTable or None, "
                                   f"got {type(self.modified).__name__}")
            if len(self.modified.joints) != len(tuple(self.joints)):
                raise MachineError("machine 'modified': its table has "
                                   f"{len(self.modified.joints)} rows, the machine "
                                   f"{len(tuple(self.joints))} joints")
        for key in ("base", "tool"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, Placement):
                raise MachineError(f"machine {key!r} must be a Placement or None, got "
                                   f"{type(value).__name__}")
        if not isinstance(self.name, str) or not self.name.strip():
            raise MachineError("machine 'name' must be a non-empty string")
        check_text(self.name, "machine 'name'")
        check_text(self.source, "machine 'source'")
        check_text(self.length_unit, "machine 'length_unit'")
        if not isinstance(self.angle_unit, str) or self.angle_unit not in ANGLE_UNITS:
            raise MachineError(f"'angle_unit' must be 'deg' or 'rad', got "
                               f"{short_repr(self.angle_unit)}")
        if isinstance(self.joints, (str, bytes, dict)):
            raise MachineError(f"machine 'joints' must be a sequence of Joint, got "
                               f"{type(self.joints).__name__}")
        try:
            object.__setattr__(self, "joints", tuple(self.joints))
        except TypeError:
            raise MachineError(f"machine 'joints' must be a sequence of Joint, got "
                               f"{type(self.joints).__name__}") from None
        if not self.joints:
            raise MachineError(f"machine {self.name!r} has no joints")
        if len(self.joints) > MAX_JOINTS:
            raise MachineError(f"machine {short_repr(self.name)} has {len(self.joints)} "
                               f"joints; at most {MAX_JOINTS} are supported")
        for i, joint in enumerate(self.joints, start=1):
            if not isinstance(joint, Joint):
                raise MachineError(f"joint {i} must be a Joint, got {type(joint).__name__}")
            if joint.angle_unit != self.angle_unit:
                raise MachineError(
                    f"joint {i}: angle unit {joint.angle_unit!r} differs from the machine's "
                    f"{self.angle_unit!r}")
        problem = joint_name_problem([j.name for j in self.joints])
        if problem is not None:
            raise MachineError(f"joint {problem[0]}: {problem[1]}")
        if self.modified is not None and ([j.name for j in self.modified.joints]
                                          != [j.name for j in self.joints]):
            raise MachineError("machine 'modified': the names of its table's rows differ "
                               "from those of the joints")
        object.__setattr__(self, "dh", tuple(DHRow.of(j) for j in self.joints))

    # --- display ----------------------------------------------------------------
    def __repr__(self) -> str:
        """One line: name, joints, types, units, base and tool
        (:func:`reconkin.support.display.machine_repr`); ``str()``, notebooks and IPython
        show the DH table (:func:`reconkin.support.display.machine_table`)."""
        return machine_repr(self)

    def _table(self):
        return machine_table(self)

    # --- description -----------------------------------------------------------
    @property
    def convention(self) -> str:
        """``"modified"`` when the machine was described by a modified DH table
        (:attr:`modified`), else ``"standard"``."""
        return "standard" if self.modified is None else "modified"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names as every output shows them: the name a joint was given,
        else ``q{i}`` (``('q1', 'q2', ...)`` for a machine without names).

        Examples
        --------
        >>> MachineModel("m", (Joint("R", name="C"), Joint("T"))).joint_names
        ('C', 'q2')
        """
        return tuple(j.name or f"q{i}" for i, j in enumerate(self.joints, start=1))

    @property
    def types(self) -> str:
        """Joint types as a string, e.g. ``'TTTRRR'``."""
        return "".join(j.type for j in self.joints)

    @property
    def limits(self) -> np.ndarray:
        """Joint limits in the library's units, shape ``(n, 2)``: rad for R joints,
        the length unit for T joints; ``-inf``/``inf`` where a joint has no ``qlim``.

        Examples
        --------
        >>> MachineModel("m", (Joint("R", qlim=(-90, 90), angle_unit="deg"),),
        ...         angle_unit="deg").limits.round(4)
        array([[-1.5708,  1.5708]])
        """
        return np.array([j.limits for j in self.joints], dtype=float).reshape(self.n, 2)

    @property
    def has_frames(self) -> bool:
        """True when the base or the tool is not the identity (the frame maths of
        :mod:`reconkin.frames` applies)."""
        return ((self.base is not None and not self.base.is_identity)
                or (self.tool is not None and not self.tool.is_identity))

    def check_q(self, q: Sequence[float] | np.ndarray, what: str = "q") -> np.ndarray:
        """Return ``q`` as a float array of shape ``(n,)`` or raise MachineError
        (:func:`real_numbers`; ``what`` names the argument in the message).

        Parameters
        ----------
        q : array_like, shape (n,)
            Joint variables: radians for R joints, the length unit for T joints.
        what : str, default "q"
        """
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (self.n,):
            if np.isfinite(q).all():
                return q
        where = f"{self.name}: {what}"
        arr = real_numbers(q, where).astype(float)
        if arr.shape != (self.n,):
            raise MachineError(f"{where}: expected {self.n} joint values, got shape "
                               f"{arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise MachineError(f"{where}: joint values must be finite, got "
                               f"{short_repr(arr.tolist(), 80)}")
        return arr


#: What a joint's name looks like: a letter, then at most 15 letters, digits or
#: underscores (ASCII, so that it is a word of G-code and of every file format).
_JOINT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,15}")


def joint_name_problem(names: Sequence[object]) -> "tuple[int, str] | None":
    """What is wrong with the names of a machine's joints, if anything: ``(i,
    message)`` for the first bad one (i 1-based; the message names the value), else
    None. An empty name is the default ``q{i}``. A name is 1 to 16 characters, a
    letter then letters, digits or underscores; the names are unique ignoring case
    (G-code words are), and none is the default name of another joint.

    Examples
    --------
    >>> joint_name_problem(["C", "", "A"]) is None
    True
    >>> joint_name_problem(["q2", ""])
    (1, "name 'q2' is the default name of joint 2; give it another name")
    """
    for i, name in enumerate(names, start=1):
        if not isinstance(name, str):
            return i, f"name must be a string, got {short_repr(name)}"
        if name and not _JOINT_NAME.fullmatch(name):
            return i, (f"name {short_repr(name)} is not a name: 1 to 16 characters, a "
                       f"letter then letters, digits or underscores")
        default = re.fullmatch(r"q([1-9][0-9]*)", name.lower())
        if default and int(default.group(1)) != i and int(default.group(1)) <= len(names):
            return i, (f"name {short_repr(name)} is the default name of joint "
                       f"{default.group(1)}; give it another name")
    seen: dict[str, int] = {}
    for i, name in enumerate(names, start=1):
        key = (name or f"q{i}").lower()
        if key in seen:
            return i, (f"name {short_repr(name)} is also the name of joint {seen[key]} "
                       f"(names are unique ignoring case)")
        seen[key] = i
    return None


class DHRow(NamedTuple):
    """One row of a machine's table as plain floats in radians, for the numeric kernels.

    ``ca``/``sa`` are cos α / sin α (the paper's K_c, K_s, eq. 4–5); a twist that is
    a multiple of 90° gets exact 0 and ±1 (a float ``cos(pi/2)`` would be 6e-17).
    """

    rot: bool
    theta: float
    d: float
    a: float
    ca: float
    sa: float

    @classmethod
    def of(cls, joint: Joint, zero_tol: float = 1e-15) -> "DHRow":
        """The row of ``joint``; |cos α| or |sin α| below ``zero_tol`` becomes exactly 0
        (the float cos(π/2) is 6.1e-17, not 0)."""
        alpha = joint.alpha_rad
        ca, sa = math.cos(alpha), math.sin(alpha)
        return cls(joint.is_rotational, joint.theta_rad, float(joint.d), float(joint.a),
                   0.0 if abs(ca) < zero_tol else ca, 0.0 if abs(sa) < zero_tol else sa)
