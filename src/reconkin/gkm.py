"""The CNC-R Global Kinematic Model (GKM): one symbolic family of 6-joint machines.

Filiposka, Djuric, ElMaraghy 2014, Tables 1 and 2 and Fig. 2. Joints 1–3 are
rotational or translational (the paper's ``R_i``, ``T_i``, eq. 3, with
``R_i + T_i = 1``); joints 4–6 are rotational. Every twist is written through its
control values ``K_si = sin α_i``, ``K_ci = cos α_i`` (eq. 4, 5), restricted by
Table 1 to

====  =====================  ==========================================
joint  α_i (degrees)          (K_s, K_c)
====  =====================  ==========================================
1      ±90                    (±1, 0)
2, 3   0, 90, −90, 180        (0, 1), (1, 0), (−1, 0), (0, −1)
4, 5   ±90                    (±1, 0)
6      0, ±90                 (0, 1), (±1, 0)
====  =====================  ==========================================

(+180° and −180° are one rotation, written 180). That gives
``2³ · 2 · 4 · 4 · 2 · 2 · 3 = 3072`` structures, each a :class:`Configuration`.
The geometry of a structure (θ_DHi, d_DHi, a_i of every row) is a
:class:`Geometry`; :func:`specialise` joins the two into a concrete
:class:`~reconkin.model.Machine`, and :func:`configuration_of` /
:func:`geometry_of` take a machine apart again.

Examples
--------
>>> import reconkin
>>> from reconkin import gkm
>>> c = gkm.configuration_of(reconkin.load("pa10-6c"))
>>> c.code
'R-90.R0.R90.R-90.R90.R0'
>>> gkm.configuration_of(reconkin.load("cnc-fig1b")).code
'T90.T90.T0.R-90.R90.R0'
>>> len(gkm.configurations()) == gkm.N_CONFIGURATIONS == 3072
True
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from .errors import MachineError
from .model import ANGLE_UNITS, FRAMES, METHODS, Joint, Machine

__all__ = [
    "Configuration", "Geometry", "TWIST_CHOICES", "TYPE_CHOICES", "N_JOINTS",
    "N_CONFIGURATIONS", "configurations", "configuration_of", "geometry_of", "specialise",
    "control_values", "GKMSymbols", "gkm_symbols", "raw_link_parameters", "derive",
    "sampler", "substitution", "unified_form", "unified_jacobian", "unified_rotation",
    "specialised_jacobian", "METHOD_FRAME", "gkm_identities",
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
        """The paper's R_i (1 rotational, 0 translational), i = 1..6 (eq. 3)."""
        return tuple(int(k == "R") for k in self.types)

    @property
    def T(self) -> tuple[int, ...]:
        """The paper's T_i = 1 − R_i, i = 1..6 (eq. 3)."""
        return tuple(int(k == "T") for k in self.types)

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


# --- the unified symbolic family -----------------------------------------------------

#: The frame each method gives natively: vector -> base (eq. 19), Newton–Euler ->
#: end-effector (eq. 18).
METHOD_FRAME = {"vector": "base", "newton-euler": "end-effector"}


class GKMSymbols(NamedTuple):
    """The symbols of the unified model, in one engine.

    ``q`` joint variables q1..q6; ``R``, ``T`` the joint-type controls of joints 1–3
    (eq. 3); ``theta``, ``d``, ``a`` the geometry θ_DHi, d_DHi, a_i; ``Ks``, ``Kc`` the
    twist controls (eq. 4, 5). Names as :func:`reconkin.transforms.geometry_symbols`
    (``theta1``, ``d1``, ``a1``, ``Ks1``, ``Kc1``), plus ``R1..R3``, ``T1..T3``.
    """

    q: tuple
    R: tuple
    T: tuple
    theta: tuple
    d: tuple
    a: tuple
    Ks: tuple
    Kc: tuple


@lru_cache(maxsize=None)
def gkm_symbols(engine: str = "sympy") -> GKMSymbols:
    """The unified model's symbols in ``engine`` (``"sympy"`` or ``"symengine"``)."""
    from .engines import get_engine
    eng = get_engine(engine)

    def many(prefix: str, n: int = N_JOINTS) -> tuple:
        return tuple(eng.symbol(f"{prefix}{i}") for i in range(1, n + 1))
    return GKMSymbols(many("q"), many("R", 3), many("T", 3), many("theta"), many("d"),
                      many("a"), many("Ks"), many("Kc"))


def raw_link_parameters(S: GKMSymbols, i: int) -> tuple[Any, Any]:
    """Angle and offset of link ``i`` (0-based) as Table 1 writes them.

    Joints 1–3: ``R_i (q_i + θ_DHi) + T_i θ_DHi`` and ``R_i d_DHi + T_i (q_i + d_DHi)``
    (the joint variable is added to the table value); joints 4–6:
    ``q_i + θ_DHi`` and ``d_DHi``.
    """
    if i < 3:
        return (S.R[i] * (S.q[i] + S.theta[i]) + S.T[i] * S.theta[i],
                S.R[i] * S.d[i] + S.T[i] * (S.q[i] + S.d[i]))
    return S.q[i] + S.theta[i], S.d[i]


def _links(S: GKMSymbols, eng) -> list[tuple]:
    """The links ``(C, S, d, a, Ks, Kc)`` of the unified model (Table 1, eq. 1, 4, 5)."""
    out = []
    for i in range(N_JOINTS):
        angle, d = raw_link_parameters(S, i)
        out.append((eng.cos(angle), eng.sin(angle), d, S.a[i], S.Ks[i], S.Kc[i]))
    return out


def _weights(S: GKMSymbols) -> list[tuple]:
    """``(R_i, T_i)`` of the paper's eq. 3: symbols for joints 1–3, rotational 4–6."""
    return [(S.R[i], S.T[i]) for i in range(3)] + [(1, 0)] * (N_JOINTS - 3)


def gkm_identities(S, eng) -> dict:
    """Replacements valid on every CNC-R GKM structure (Tables 1, 2).

    Parameters
    ----------
    S : reconkin.gkm.GKMSymbols
        The family's symbols in engine ``eng``.
    eng : reconkin.engines.Engine

    Returns
    -------
    dict
        Raw subexpression -> simpler exact equal, for ``xreplace``.
    """
    rules: dict = {}
    for i in range(3):
        angle, d = raw_link_parameters(S, i)
        short = S.theta[i] + S.R[i] * S.q[i]          # R + T = 1
        rules[eng.cos(angle)] = eng.cos(short)
        rules[eng.sin(angle)] = eng.sin(short)
        rules[d] = S.d[i] + S.T[i] * S.q[i]
        rules[S.R[i] ** 2] = S.R[i]                    # R binary
        rules[S.T[i] ** 2] = S.T[i]
    for i in (0, 3, 4):                                # alpha = ±90: Kc = 0, Ks² = 1
        rules[S.Kc[i]] = eng.number(0)
        rules[S.Ks[i] ** 2] = eng.number(1)
    return rules


def derive(method: str = "vector", engine: str = "sympy") -> tuple[list, list]:
    """The unified Jacobian as derived, unsimplified, and ``^0R_6``.

    Parameters
    ----------
    method : {"vector", "newton-euler"}
        ``"vector"``: the paper's eq. 14–17 and 19, base frame; column i is
        ``R_i [z_{i−1} × (p_6 − p_{i−1}); z_{i−1}] + T_i [z_{i−1}; 0]``.
        ``"newton-euler"``: eq. 8–11 (corrected: a T joint adds no angular velocity) and 18, end-effector
        frame; joint i starts with ``ω = R_i z``, ``v = T_i z``.
    engine : {"sympy", "symengine"}

    Returns
    -------
    entries : list, length 36
        Row-major ``(6, 6)`` Jacobian, rows ``(v, ω)`` of the origin of frame 6.
    rotation : list, length 9
        Row-major ``^0R_6`` (for eq. 21).
    """
    from .algebra import symbolic_algebra
    from .engines import get_engine
    from .kinematics import chain, jacobian_columns, rotation_of
    if method not in METHODS:
        raise MachineError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    eng = get_engine(engine)
    S = gkm_symbols(engine)
    alg = symbolic_algebra(engine)
    links = _links(S, eng)
    cols, frames = jacobian_columns(links, _weights(S), alg, method)
    tip = (frames if frames is not None else chain(links, alg))[-1]
    entries = [cols[c][r] for r in range(6) for c in range(N_JOINTS)]
    return entries, list(rotation_of(tip))


def sampler(engine: str = "sympy", lengths: float = 500.0):
    """Random points of the family: allowed configurations, geometry, joint values.

    Returns a callable ``(n, rng) -> {symbol: ndarray (n,)}`` for
    :func:`reconkin.simplify.check_equal`; each point draws its own configuration
    (R_i ∈ {0, 1}, T_i = 1 − R_i, (K_s, K_c) from Table 2), angles in [−π, π] and
    lengths in [−``lengths``, ``lengths``].
    """
    S = gkm_symbols(engine)

    def sample(n: int, rng: np.random.Generator) -> dict:
        out: dict = {}
        for i in range(3):
            r = rng.integers(0, 2, n).astype(float)
            out[S.R[i]], out[S.T[i]] = r, 1.0 - r
        for i in range(N_JOINTS):
            ks = np.array([control_values(t) for t in TWIST_CHOICES[i]], dtype=float)
            pick = ks[rng.integers(0, len(ks), n)]
            out[S.Ks[i]], out[S.Kc[i]] = pick[:, 0], pick[:, 1]
            out[S.theta[i]] = rng.uniform(-math.pi, math.pi, n)
            out[S.q[i]] = rng.uniform(-math.pi, math.pi, n)
            out[S.d[i]] = rng.uniform(-lengths, lengths, n)
            out[S.a[i]] = rng.uniform(-lengths, lengths, n)
        return out
    return sample


@lru_cache(maxsize=8)
def unified_form(method: str = "vector", engine: str = "sympy", check: bool = True,
                 rtol: float = 1e-9):
    """The unified Jacobian simplified (:func:`reconkin.simplify.simplify_unified`).

    Cached per arguments (the result is immutable); :func:`derive` and
    :func:`reconkin.simplify.simplify_unified` do the work uncached.

    Returns
    -------
    reconkin.simplify.CSEForm
        Shape ``(6, 6)``, in the method's own frame (:data:`METHOD_FRAME`), checked
        against the raw derivation at random points of the family unless ``check``
        is False.

    Examples
    --------
    >>> f = unified_form("vector")
    >>> f.shape, f.nonzero()
    ((6, 6), 33)
    """
    from .engines import get_engine
    from .simplify import simplify_unified
    raw, _ = derive(method, engine)
    eng = get_engine(engine)
    return simplify_unified(raw, gkm_identities(gkm_symbols(engine), eng), eng, sampler(engine),
                            check=check, rtol=rtol)


def unified_rotation(simplified: bool = True) -> "Any":
    """``^0R_6`` of the family as a SymPy 3×3 Matrix (for eq. 21)."""
    import sympy as sp
    from .engines import get_engine
    _, rot = derive("vector")
    if simplified:
        rot = get_engine("sympy").replace(rot, gkm_identities(gkm_symbols(), get_engine("sympy")))
    return sp.Matrix(3, 3, rot)


def unified_jacobian(method: str = "vector", frame: str | None = None,
                     simplified: bool = True) -> "Any":
    """The unified CNC-R GKM Jacobian (the paper's eq. 18, 19) as a SymPy ``(6, 6)`` Matrix.

    Parameters
    ----------
    method : {"vector", "newton-euler"}
    frame : {"base", "end-effector"}, optional
        Default: the method's own (:data:`METHOD_FRAME`); the other one is reached by
        eq. 21, ``J_base = diag(⁰R_6, ⁰R_6) · J_ee``.
    simplified : bool, default True
        Apply the family's identities (checked at random points); otherwise the raw
        derivation.

    Returns
    -------
    sympy.Matrix, shape (6, 6)
        In the symbols of :func:`gkm_symbols`; rows ``(v, ω)`` of the origin of
        frame 6; geometric Jacobian.
    """
    import sympy as sp
    from .jacobian.frames import symbolic_base_to_ee, symbolic_ee_to_base
    frame = METHOD_FRAME[method] if frame is None and method in METHOD_FRAME else frame
    if frame not in FRAMES:
        raise MachineError(f"unknown frame {frame!r}: expected one of {', '.join(FRAMES)}")
    if simplified:
        J = unified_form(method).matrix()
    else:
        J = sp.Matrix(6, 6, derive(method)[0])
    if frame == METHOD_FRAME[method]:
        return J
    R = unified_rotation(simplified)
    return symbolic_ee_to_base(J, R) if frame == "base" else symbolic_base_to_ee(J, R)


def substitution(config: Configuration, geometry: Geometry | None = None) -> dict:
    """Exact values of the reconfigurable parameters (and geometry) of one structure.

    Returns
    -------
    dict
        SymPy symbol -> exact number: ``R_i``, ``T_i``, ``Ks_i``, ``Kc_i``; with
        ``geometry`` also ``theta_i`` (radians, exact), ``d_i``, ``a_i``.
    """
    import sympy as sp
    from .transforms import exact_angle, exact_length
    S = gkm_symbols()
    out: dict = {}
    for i in range(3):
        out[S.R[i]], out[S.T[i]] = sp.Integer(config.R[i]), sp.Integer(config.T[i])
    for i in range(N_JOINTS):
        out[S.Ks[i]], out[S.Kc[i]] = sp.Integer(config.Ks[i]), sp.Integer(config.Kc[i])
    if geometry is not None:
        for i, (th, d, a) in enumerate(geometry.rows):
            out[S.theta[i]] = exact_angle(th, geometry.angle_unit)
            out[S.d[i]], out[S.a[i]] = exact_length(d), exact_length(a)
    return out


def specialised_jacobian(config: Configuration | str, geometry: Geometry,
                         method: str = "vector", simplify: bool = True,
                         check: bool = True) -> "Any":
    """The unified Jacobian with one structure substituted, a SymPy ``(6, 6)`` Matrix.

    Equal to ``specialise(config, geometry).symbolic_jacobian(method, frame)`` in the
    method's own frame; with ``simplify`` the entries go through
    :func:`reconkin.simplify.simplify_machine_jacobian`.

    Examples
    --------
    >>> import reconkin
    >>> pa10 = reconkin.load("pa10-6c")
    >>> J = specialised_jacobian(configuration_of(pa10), geometry_of(pa10))
    >>> J[:3, 5].T
    Matrix([[0, 0, 0]])
    """
    from .simplify import check_equal, simplify_machine_jacobian
    if isinstance(config, str):
        config = Configuration.from_code(config)
    form = unified_form(method).subs(substitution(config, geometry))
    J = form.matrix()
    machine = specialise(config, geometry)
    if check:
        direct = machine.symbolic_jacobian(method, METHOD_FRAME[method])
        check_equal(list(direct), list(J), _q_sampler(machine),
                    what=f"specialised {config.code} Jacobian")
    return simplify_machine_jacobian(machine, J, check=check) if simplify else J


def _q_sampler(machine: Machine):
    from .simplify import _machine_sampler
    return _machine_sampler(machine)
