"""The structures of the CNC-R GKM: Tables 1 and 2 as data, concrete machines.

A :class:`Configuration` is one of the 3,072 structures (joint types and twists), a
:class:`Geometry` the fixed DH values of its rows; :func:`specialise` joins them into a
:class:`~reconkin.Machine`, :func:`configuration_of` and :func:`geometry_of` take
one apart (Filiposka, Djuric, ElMaraghy 2014, Tables 1, 2, eq. 3–5).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

from ..errors import MachineError
from ..joint_types import joint_type
from ..machine import Machine
from ..model import ANGLE_UNITS, Joint

__all__ = [
    "Configuration", "Geometry", "TWIST_CHOICES", "TYPE_CHOICES", "N_JOINTS",
    "N_CONFIGURATIONS", "configurations", "configuration_of", "geometry_of", "specialise",
    "control_values",
]


N_JOINTS = 6
#: Joint types Table 1 allows, per joint (joints 4–6 rotational).
TYPE_CHOICES: tuple[str, ...] = ("RT", "RT", "RT", "R", "R", "R")
#: Twists (degrees) Table 1 allows, per joint, in enumeration order; 180 stands for ±180.
TWIST_CHOICES: tuple[tuple[int, ...], ...] = (
    (90, -90), (0, 90, -90, 180), (0, 90, -90, 180), (90, -90), (90, -90), (0, 90, -90))
_TWIST_RULES = ("α1 must be ±90°", "α2 must be 0°, ±90° or 180°",
                "α3 must be 0°, ±90° or 180°", "α4 must be ±90°", "α5 must be ±90°",
                "α6 must be 0° or ±90°")
N_CONFIGURATIONS = math.prod(len(t) for t in TYPE_CHOICES) * math.prod(
    len(t) for t in TWIST_CHOICES)


def control_values(twist_deg: int) -> tuple[int, int]:
    """``(K_s, K_c) = (sin α, cos α)`` of a twist that is a multiple of 90° (eq. 4, 5).

    Examples
    --------
    >>> control_values(-90), control_values(180)
    ((-1, 0), (0, -1))
    """
    k = round(twist_deg / 90) % 4
    return ((0, 1), (1, 0), (0, -1), (-1, 0))[k]


def _normal_twist(value: float, tol_deg: float = 1e-9) -> int | None:
    """A twist in degrees as the integer multiple of 90 in (−180, 180], or None."""
    k = round(value / 90)
    if abs(value - 90 * k) > tol_deg:
        return None
    t = (90 * k) % 360
    return t - 360 if t > 180 else t


@dataclass(frozen=True)
class Configuration:
    """One structure of the CNC-R GKM: a joint type and a twist per joint (Table 1).

    Parameters
    ----------
    types : str
        Six letters ``"R"``/``"T"``, e.g. ``"TTTRRR"``; joints 4–6 must be ``"R"``.
    twists : tuple of int
        Six twists in degrees, each allowed by Table 1 for its joint (see
        :data:`TWIST_CHOICES`); −180 is accepted and stored as 180.

    Raises
    ------
    MachineError
        A joint breaks Table 1; the message names the joint and the rule.

    Examples
    --------
    >>> c = Configuration.from_code("T90.T90.T0.R-90.R90.R0")
    >>> c.R, c.T
    ((0, 0, 0, 1, 1, 1), (1, 1, 1, 0, 0, 0))
    >>> c.Ks, c.Kc
    ((1, 1, 0, -1, 1, 0), (0, 0, 1, 0, 0, 1))
    >>> Configuration("RRRTRR", (90, 0, 0, 90, 90, 0))
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: joint 4: type 'T' breaks Table 1: joints 4-6 are rotational
    """

    types: str
    twists: tuple[int, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.types, str) or len(self.types) != N_JOINTS:
            raise MachineError(f"a CNC-R GKM configuration has {N_JOINTS} joint types, "
                               f"got {self.types!r}")
        twists = tuple(self.twists)
        if len(twists) != N_JOINTS:
            raise MachineError(f"a CNC-R GKM configuration has {N_JOINTS} twists, got "
                               f"{len(twists)}")
        norm = []
        for i, (kind, twist) in enumerate(zip(self.types, twists), start=1):
            if kind not in "RT":
                raise MachineError(f"joint {i}: type must be 'R' or 'T', got {kind!r}")
            if kind not in TYPE_CHOICES[i - 1]:
                raise MachineError(f"joint {i}: type {kind!r} breaks Table 1: joints 4-6 "
                                   f"are rotational")
            t = _normal_twist(float(twist)) if isinstance(twist, (int, float)) else None
            if t is None or t not in TWIST_CHOICES[i - 1]:
                raise MachineError(f"joint {i}: twist {twist!r}° breaks Table 1: "
                                   f"{_TWIST_RULES[i - 1]}")
            norm.append(t)
        object.__setattr__(self, "twists", tuple(norm))

    @classmethod
    def from_code(cls, code: str) -> "Configuration":
        """Parse a :attr:`code` such as ``"R-90.R0.R90.R-90.R90.R0"``."""
        parts = str(code).split(".")
        if len(parts) != N_JOINTS or any(len(p) < 2 for p in parts):
            raise MachineError(f"configuration code {code!r}: expected {N_JOINTS} parts "
                               f"like 'R-90' joined by dots")
        try:
            twists = tuple(int(p[1:]) for p in parts)
        except ValueError:
            raise MachineError(f"configuration code {code!r}: twists must be integers "
                               f"(degrees)") from None
        return cls("".join(p[0] for p in parts), twists)

    @property
    def code(self) -> str:
        """Type letter and twist in degrees per joint, joined by dots (the catalogue's key)."""
        return ".".join(f"{k}{t}" for k, t in zip(self.types, self.twists))

    @property
    def R(self) -> tuple[int, ...]:
        """The paper's R_i (1 rotational, 0 translational), i = 1..6 (eq. 3): the
        weights of the joint types."""
        return tuple(joint_type(k).weights[0] for k in self.types)

    @property
    def T(self) -> tuple[int, ...]:
        """The paper's T_i = 1 − R_i, i = 1..6 (eq. 3)."""
        return tuple(joint_type(k).weights[1] for k in self.types)

    @property
    def Ks(self) -> tuple[int, ...]:
        """K_si = sin α_i, i = 1..6 (eq. 4, Table 2)."""
        return tuple(control_values(t)[0] for t in self.twists)

    @property
    def Kc(self) -> tuple[int, ...]:
        """K_ci = cos α_i, i = 1..6 (eq. 5, Table 2)."""
        return tuple(control_values(t)[1] for t in self.twists)

    def __str__(self) -> str:
        return self.code


@lru_cache(maxsize=1)
def _all_configurations() -> tuple[Configuration, ...]:
    out = []
    for types in itertools.product(*TYPE_CHOICES):
        for twists in itertools.product(*TWIST_CHOICES):
            out.append(Configuration("".join(types), twists))
    return tuple(out)


def configurations() -> tuple[Configuration, ...]:
    """Every structure Tables 1 and 2 allow, :data:`N_CONFIGURATIONS` (3072) of them.

    The order is fixed: joint types vary slowest (``R`` before ``T``, joint 1 first),
    then the twists in the order of :data:`TWIST_CHOICES`.

    Examples
    --------
    >>> cs = configurations()
    >>> cs[0].code, cs[-1].code
    ('R90.R0.R0.R90.R90.R0', 'T-90.T180.T180.R-90.R-90.R-90')
    """
    return _all_configurations()


@dataclass(frozen=True)
class Geometry:
    """The geometry of a GKM structure: θ_DHi, d_DHi, a_i of the six rows (Table 1).

    For a rotational joint θ_DHi is the offset added to the joint variable and d_DHi
    the fixed offset; for a translational joint θ_DHi is the fixed angle and d_DHi
    the offset added to the joint variable, as for concrete machines.

    Parameters
    ----------
    theta, d, a : tuple of float, each of length 6
        θ_DH in ``angle_unit``; d_DH and a in ``length_unit``.
    angle_unit : {"deg", "rad"}
    length_unit : str
        A label; lengths are never rescaled.

    Examples
    --------
    >>> g = Geometry((0,) * 6, (317, 0, 0, 480, 0, 70), (0, 450, 0, 0, 0, 0))
    >>> g.rows[1]
    (0, 0, 450)
    """

    theta: tuple[float, ...]
    d: tuple[float, ...]
    a: tuple[float, ...]
    angle_unit: str = "deg"
    length_unit: str = "mm"

    def __post_init__(self) -> None:
        for key in ("theta", "d", "a"):
            values = tuple(getattr(self, key))
            if len(values) != N_JOINTS:
                raise MachineError(f"geometry '{key}' needs {N_JOINTS} values, got "
                                   f"{len(values)}")
            object.__setattr__(self, key, values)
        if self.angle_unit not in ANGLE_UNITS:
            raise MachineError(f"'angle_unit' must be 'deg' or 'rad', got {self.angle_unit!r}")

    @property
    def rows(self) -> tuple[tuple[float, float, float], ...]:
        """``(θ_DH, d_DH, a)`` per joint."""
        return tuple(zip(self.theta, self.d, self.a))


def geometry_of(machine: Machine) -> Geometry:
    """The θ, d, a columns of a 6-joint machine's table, in its own units."""
    if machine.n != N_JOINTS:
        raise MachineError(f"{machine.name}: the CNC-R GKM has {N_JOINTS} joints, got "
                           f"{machine.n}")
    js = machine.joints
    return Geometry(tuple(j.theta for j in js), tuple(j.d for j in js),
                    tuple(j.a for j in js), machine.angle_unit, machine.length_unit)


def configuration_of(machine: Machine, tol_deg: float = 1e-7) -> Configuration:
    """The reconfigurable parameters (joint types, twists) of a concrete machine.

    Parameters
    ----------
    machine : Machine
    tol_deg : float, default 1e-7
        A twist within this many degrees of a value of Table 1 counts as that value
        (a table in radians holds rounded multiples of π/2).

    Raises
    ------
    MachineError
        The machine is not a structure of the CNC-R GKM; the message names the
        machine, the joint and the Table 1 rule it breaks.
    """
    if machine.n != N_JOINTS:
        raise MachineError(f"{machine.name}: the CNC-R GKM has {N_JOINTS} joints, got "
                           f"{machine.n}")
    twists = []
    for i, j in enumerate(machine.joints, start=1):
        deg = math.degrees(j.alpha_rad) if machine.angle_unit == "rad" else j.alpha
        t = _normal_twist(deg, tol_deg=tol_deg)
        twists.append(t if t is not None else round(deg, 6))
    try:
        return Configuration(machine.types, tuple(twists))
    except MachineError as exc:
        raise MachineError(f"{machine.name}: {exc}") from None


def specialise(config: Configuration | str, geometry: Geometry,
               name: str | None = None, source: str = "CNC-R GKM") -> Machine:
    """The concrete machine of a configuration and a geometry.

    Parameters
    ----------
    config : Configuration or str
        A configuration or its :attr:`~Configuration.code`.
    geometry : Geometry
    name : str, optional
        Defaults to ``"GKM <code>"``.
    source : str

    Examples
    --------
    >>> import reconkin
    >>> pa10 = reconkin.load("pa10-6c")
    >>> m = specialise(configuration_of(pa10), geometry_of(pa10))
    >>> m.joints == pa10.joints
    True
    """
    if isinstance(config, str):
        config = Configuration.from_code(config)
    deg = geometry.angle_unit == "deg"
    joints = tuple(
        Joint(kind, theta=th, d=d, a=a, alpha=(tw if deg else math.radians(tw)),
              angle_unit=geometry.angle_unit)
        for kind, tw, (th, d, a) in zip(config.types, config.twists, geometry.rows))
    return Machine(name or f"GKM {config.code}", joints, source=source,
                   length_unit=geometry.length_unit, angle_unit=geometry.angle_unit)
