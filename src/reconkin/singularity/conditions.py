"""Symbolic singular conditions of a machine: det J factored, each factor classified.

The paper (Filiposka, Djuric, ElMaraghy 2014) ends: "The next step is to find singular
conditions for this complex model". :func:`conditions` takes that step for any machine.

Method
------
1. The Jacobian (paper eq. 14–17, rows ``(v, ω)``) is built as polynomials in the sines
   and cosines of the angles (:mod:`reconkin.singularity.polys`), in frame-1
   coordinates. A rotation ``diag(R, R)`` of all columns and a change of the reference
   point, ``v_c = v_p + ω × (c − p)`` (a unimodular block-triangular factor), both keep
   det J.
2. ``"wrist-decoupled"`` (n = 6, joints 4–6 rotational, axes 4–6 meeting in one point,
   checked as an exact polynomial identity): at the wrist centre c the Jacobian is
   block lower-triangular, so ``det J = det J11 · det J22``, with J11 the
   linear velocity of c produced by joints 1–3 and J22 the wrist axes
   ``[z3 z4 z5]``, computed in frame 3. ``"full"``: the 6×6 determinant (n = 6,
   otherwise). ``"gram"`` (n ≠ 6): ``det(JᵀJ)`` for n < 6, ``det(JJᵀ)`` for n > 6,
   equal (Cauchy–Binet) to the sum of the squared maximal minors of J; it vanishes
   exactly where the rank drops below ``min(6, n)``, i.e. where every maximal minor
   does. The conditions reported are the factors of the square-free part of the
   greatest common divisor of the maximal minors (the hypersurfaces on which the rank
   drops); the Gram determinant itself is computed and factored like det J when it is
   small enough (``determinant``, e.g. ``11025000000*sin(q2)**2`` for a SCARA), else
   ``None`` with a note.
3. Determinants of polynomial matrices are expanded without division and reduced with
   ``sin² + cos² = 1`` after every product; the result is factored over the rationals
   (``PolyElement.factor_list``), each factor is put back in trigonometric form and,
   when it has at most :data:`TRIGSIMP_TERMS` terms, passed through
   ``sympy.trigsimp``, which recognises sums of angles (``s2·c3 + c2·s3 → sin(q2 +
   q3)``); larger factors are shown in their normal form (trigsimp took tens of
   seconds on them and made them longer).
4. Checks (the first two can be skipped with ``check=False``, for timing only): every
   simplified factor equals its polynomial at random points; the product of the
   factors equals the numeric ``det J`` (or Gram determinant) of the core Jacobian
   :meth:`reconkin.Machine.jacobian` at random poses; points on each condition are
   found numerically and the Jacobian is verified rank-deficient there. A failure
   raises :class:`CheckError`.

Factors of constant sign
------------------------
A factor on which no real pose is found may have no real zero at all (e.g.
``0.022·cos q3 + 1``): it is then no singular condition. When the factor has numeric
coefficients and involves rotational joints only, it is a 2π-periodic trigonometric
polynomial; a grid over ``[-π, π]^k`` of its k joints and a bound ``D_j`` of each
partial derivative (:func:`_trig_bounds`) prove ``|f| ≥ min_grid |f| − Σ_j D_j·h/2``
(h the grid spacing). When that bound is positive and the grid has one sign, the
factor goes to :attr:`SingularityReport.nonvanishing` (a :class:`NonvanishingFactor`
with the sign and the bound), not to ``factors``; it stays in ``determinant``
(``constant · Π factors · Π nonvanishing``), which the product check verifies. A factor
with geometry symbols or a translational joint, or whose bound cannot be proved, is
kept as a condition and a note says so.

Display: each factor is shown primitive: its rational content is divided out exactly
into ``constant`` (integer coprime coefficients when they are rational); a factor with
float coefficients (twists whose sine and cosine are not exact) is divided by its
largest absolute coefficient, so the largest is ±1.

Numbers are exact internally; they print (:func:`reconkin.transforms.format_expr`) as
the decimals they came from: a length 431.8, held as ``2159/5``, shows as ``431.8``.
Factors whose integer coefficients would reach 10^6 (lengths computed in floating
point) have a power of ten divided out instead, so they show as short decimals.

Classes
-------
Decided geometrically at the points found on each condition (tolerance ``geom_tol``):

- ``"wrist"``: the last three axes (all rotational) are coplanar, typically two of them
  aligned (``sin q5 = 0``);
- ``"elbow"``: rotational joints 2 and 3 move the wrist centre along the same line:
  the arm is stretched or folded. For any arm (n ≠ 6, no spherical wrist, a
  translational joint 2): a condition in one rotational joint k (not joint 1, not a
  wrist joint) where the velocities of the wrist centre (the meeting point of the
  last three axes; else a point on the last rotational axis; else the last origin)
  produced by the arm's joints lose rank, joint k moving that point and the point off
  the first axis: the SCARA's ``sin q2 = 0``, a 7-joint arm's ``sin q4 = 0``;
- ``"shoulder"``: the wrist centre lies on the first axis (rotational joint 1) or, for
  an arm with a shoulder offset, joint 1 moves it within the plane that joints 2 and 3
  still span (their two velocity columns of J11 independent);
- ``"translational"``: the axes of the translational joints become dependent
  (parallel, or three coplanar);
- ``"geometry"``: a factor in the geometry symbols only (no joint): where it holds the
  structure is singular everywhere;
- ``"other"``: none of these, or no real point was found on the condition.

Symbolic geometry
-----------------
``geometry="symbolic"`` makes every θ, d, a and the twist's sine and cosine of the
table a symbol (``theta{i}``, ``d{i}``, ``a{i}``, ``Ks{i}``, ``Kc{i}``, as in
:func:`reconkin.transforms.geometry_symbols`); ``substitutions`` fixes any of them to
numbers, so a partially symbolic structure is one call::

    subs = {**table_values(m, ("theta", "Ks", "Kc")), "a4": 0, "a5": 0, "d5": 0}
    conditions(m, geometry="symbolic", substitutions=subs)

keeps the twists and offsets of ``m``, fixes a spherical wrist and leaves the other
lengths symbolic. Conditions then read in those symbols; the checks use random values
for the symbols left. A symbolic twist (``Ks_i``, ``Kc_i`` not substituted) is
reduced with ``Ks_i² + Kc_i² = 1`` in the ring (``Ks_i`` at most linear) and kept out
of the half-angle factorisation (:class:`~reconkin.singularity.polys.HalfAngleFactorizer`):
the PA10 with only ``a4 = a5 = d5 = 0`` fixed took about 40 s, now about 4 s.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np
import sympy as sp

from ..errors import MachineError
from ..model import Joint, Machine
from ..transforms import (exact_angle, exact_length, format_expr, geometry_symbols,
                          joint_symbols)
from .polys import (GEOMETRY_KINDS, HalfAngleFactorizer, PolyChain, TooLarge,
                    parse_substitutions)

__all__ = ["conditions", "Condition", "NonvanishingFactor", "SingularityReport",
           "CheckError", "table_values", "METHODS", "CLASSES", "has_spherical_wrist"]

METHODS = ("auto", "wrist-decoupled", "full", "gram")
CLASSES = ("wrist", "elbow", "shoulder", "translational", "geometry", "other")


class CheckError(RuntimeError):
    """A symbolic result disagreed with the numeric Jacobian: a bug, never bad input."""


@dataclass(frozen=True)
class Condition:
    """One irreducible factor ``expr`` of the determinant: the machine is singular
    where ``expr = 0``.

    Attributes
    ----------
    expr : sympy.Expr
        The factor, in q1..qn and the geometry symbols left symbolic.
    joints : tuple of int
        The joints (1-based) whose variables appear in ``expr``.
    cls : str
        One of :data:`CLASSES` (see the module docstring).
    power : int
        Multiplicity of the factor in the determinant.
    block : {"arm", "wrist", "full", "gram"}
        Where it came from: ``det J11``, ``det J22``, the full det J, or the Gram
        determinant.
    points : int
        Number of points found on ``expr = 0`` at which the Jacobian was verified
        rank-deficient (0: none found, e.g. a factor without real zeros).
    """

    expr: sp.Expr
    joints: tuple[int, ...]
    cls: str
    power: int = 1
    block: str = "full"
    points: int = 0

    def __str__(self) -> str:
        return f"{format_expr(self.expr)} = 0"

    def to_json(self) -> dict:
        """A dict whose ``expr`` is a string that ``sympy.sympify`` parses."""
        return {"expr": format_expr(self.expr), "condition": str(self), "class": self.cls,
                "joints": list(self.joints), "power": self.power, "block": self.block,
                "points_checked": self.points}


@dataclass(frozen=True)
class NonvanishingFactor:
    """A factor of the determinant that never vanishes on the joint space: not a
    singular condition, but part of the product (``determinant = constant · Π
    factors · Π nonvanishing``).

    Proved by a grid over ``[-π, π]^k`` of its k (rotational) joints and a bound of
    its partial derivatives (module docstring, "Factors of constant sign").

    Attributes
    ----------
    expr : sympy.Expr
        The factor, in q1..qn only (numeric coefficients).
    joints : tuple of int
        The joints (1-based) whose variables appear in ``expr``.
    power : int
        Multiplicity of the factor in the determinant.
    block : {"arm", "wrist", "full", "gram"}
        As for :class:`Condition`.
    sign : {1, -1}
        The sign of ``expr`` everywhere.
    lower_bound : float
        A proved lower bound of ``|expr|`` over all poses (> 0).
    grid : int
        Number of grid points of the proof.
    """

    expr: sp.Expr
    joints: tuple[int, ...]
    power: int
    block: str
    sign: int
    lower_bound: float
    grid: int

    def __str__(self) -> str:
        return f"{format_expr(self.expr)} != 0"

    def to_json(self) -> dict:
        """A dict whose ``expr`` is a string that ``sympy.sympify`` parses."""
        return {"expr": format_expr(self.expr), "joints": list(self.joints),
                "power": self.power, "block": self.block, "sign": self.sign,
                "lower_bound": self.lower_bound, "grid_points": self.grid}


@dataclass(frozen=True)
class SingularityReport:
    """What :func:`conditions` found.

    Attributes
    ----------
    machine : str
    n : int
    method : {"wrist-decoupled", "full", "gram"}
    quantity : str
        ``"det J"``, ``"det(J^T J)"`` (n < 6) or ``"det(J J^T)"`` (n > 6).
    constant : sympy.Expr
        The numeric (or geometric) constant of the factorisation (a Float when the
        geometry has angles whose sine and cosine are not exact).
    factors : tuple of Condition
        The singular conditions.
    determinant : sympy.Expr or None
        ``constant · Π factor**power · Π nonvanishing**power`` (for ``"gram"`` the Gram
        determinant, its factors being those of the gcd of the maximal minors);
        ``None`` when not computed (``complete`` False, or a Gram determinant too large).
    nonvanishing : tuple of NonvanishingFactor
        Factors proved never to vanish: part of the product, not conditions.
    singular_everywhere : bool
        The quantity is identically zero: the structure never has full rank.
    complete : bool
        False when the polynomials grew past ``max_terms`` (then ``notes`` says so).
    geometry : {"numeric", "symbolic"}
    substitutions : dict
        Geometry symbol name -> value, as applied.
    notes : tuple of str
    seconds : float
        Wall time of the call.
    """

    machine: str
    n: int
    method: str
    quantity: str
    constant: sp.Expr
    factors: tuple[Condition, ...]
    determinant: sp.Expr | None
    singular_everywhere: bool
    complete: bool = True
    geometry: str = "numeric"
    substitutions: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    nonvanishing: tuple[NonvanishingFactor, ...] = ()

    def to_json(self) -> dict:
        """A JSON-ready dict; every expression is a string ``sympy.sympify`` parses."""
        return {
            "machine": self.machine, "n": self.n, "method": self.method,
            "quantity": self.quantity, "geometry": self.geometry,
            "substitutions": {k: format_expr(v) for k, v in self.substitutions.items()},
            "constant": _json_expr(self.constant),
            "determinant": _json_expr(self.determinant),
            "singular_everywhere": self.singular_everywhere, "complete": self.complete,
            "factors": [c.to_json() for c in self.factors],
            "nonvanishing": [c.to_json() for c in self.nonvanishing],
            "notes": list(self.notes),
            "seconds": round(self.seconds, 4),
        }


def _json_expr(expr) -> str | None:
    """``format_expr(expr)``, or ``None`` (JSON null) for a value that is missing or not
    finite (the ``nan`` constant of an incomplete report): JSON has no NaN/Infinity."""
    if expr is None:
        return None
    expr = sp.sympify(expr)
    if expr.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        return None
    return format_expr(expr)


def table_values(machine: Machine, kinds: Iterable[str] = GEOMETRY_KINDS
                 ) -> dict[str, sp.Expr]:
    """The machine's own table values as exact substitutions, by geometry-symbol name.

    Parameters
    ----------
    machine : Machine
    kinds : iterable of {"theta", "d", "a", "Ks", "Kc"}
        Which columns to take (θ in radians; ``Ks``/``Kc`` the twist's sine and cosine,
        paper eq. 4–5).

    Examples
    --------
    >>> import reconkin
    >>> table_values(reconkin.load("pa10-6c"), ("Ks",))["Ks1"]
    -1
    """
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in GEOMETRY_KINDS]
    if bad:
        raise MachineError(f"table_values: unknown kind {bad[0]!r}: expected one of "
                           f"{', '.join(GEOMETRY_KINDS)}")
    out: dict[str, sp.Expr] = {}
    for i, j in enumerate(machine.joints, start=1):
        alpha = exact_angle(j.alpha, j.angle_unit)
        values = {"theta": exact_angle(j.theta, j.angle_unit), "d": exact_length(j.d),
                  "a": exact_length(j.a), "Ks": sp.sin(alpha), "Kc": sp.cos(alpha)}
        for k in kinds:
            out[f"{k}{i}"] = values[k]
    return out


# --- the polynomial determinants --------------------------------------------------------

def has_spherical_wrist(pc: PolyChain) -> bool:
    """Joints n−2..n rotational and their axes through one point, the origin of frame
    n−1 (standard DH: ``a_{n-2} = a_{n-1} = d_{n-1} = 0`` in the usual case), checked
    as exact polynomial identities: ``z × (c − o) = 0`` for each of the three axes."""
    m = pc.machine
    if m.n != 6 or m.types[3:] != "RRR":
        return False
    F = pc.frames_from(3)                 # ^3T_3 .. ^3T_6
    c = F[2][1]                           # origin of frame 5 in frame 3
    for k in (0, 1, 2):
        R, p = F[k]
        z = [R[r][2] for r in range(3)]
        if any(pc.cross(z, [pc.reduce(a - b) for a, b in zip(c, p)])):
            return False
    return True


def _wrist_decoupled(pc: PolyChain):
    """[("arm", det J11), ("wrist", det J22)] at the wrist centre (module docstring,
    step 2; the columns are the paper's eq. 14–15)."""
    F = pc.frames_in_1()
    c = F[5][1]                                           # wrist centre, frame 1
    arm = pc.jacobian_columns(F, c, (1, 2, 3))
    J11 = [[arm[j][0][r] for j in range(3)] for r in range(3)]
    F3 = pc.frames_from(3)
    J22 = [[F3[j][0][r][2] for j in range(3)] for r in range(3)]   # [z3 z4 z5], frame 3
    return [("arm", pc.det(J11)), ("wrist", pc.det(J22))]


def _rows(pc: PolyChain):
    """The Jacobian, 6 lists of n ring elements, frame-1 axes, at the last origin."""
    F = pc.frames_in_1()
    cols = pc.jacobian_columns(F, F[pc.machine.n][1], range(1, pc.machine.n + 1))
    return [[cols[j][0][r] if r < 3 else cols[j][1][r - 3] for j in range(len(cols))]
            for r in range(6)]


def _full(pc: PolyChain):
    """[("full", det J)], J in frame-1 axes at the origin of the last frame."""
    return [("full", pc.det(_rows(pc)))]


def _maximal_minors(pc: PolyChain) -> list:
    """Every maximal minor of J: the n×n row subsets (n < 6) or 6×6 column subsets
    (n > 6). By Cauchy–Binet det(JᵀJ) (or det(JJᵀ)) is the sum of their squares."""
    M = _rows(pc)
    n = pc.machine.n
    if n < 6:
        subs = ([[M[r][j] for j in range(n)] for r in S]
                for S in itertools.combinations(range(6), n))
    else:
        subs = ([[M[r][j] for j in S] for r in range(6)]
                for S in itertools.combinations(range(n), 6))
    return [pc.det(sub) for sub in subs]


# --- numeric instances for the checks ---------------------------------------------------

@dataclass
class _Instance:
    """A numeric machine standing for a (possibly symbolic) structure."""

    machine: Machine
    values: dict            # geometry symbol -> float, for the symbols left
    length: float           # characteristic length of this instance


def _instances(machine: Machine, pc: PolyChain, count: int, rng) -> list[_Instance]:
    if pc.geometry == "numeric":
        return [_Instance(machine, {}, _scale(machine))]
    out = []
    for _ in range(count):
        values, joints = {}, []
        for i, j in enumerate(machine.joints, start=1):
            g = geometry_symbols(i)
            val = {}
            for kind in ("theta", "d", "a"):
                sym = g[kind]
                if sym in pc.subs:
                    val[kind] = float(pc.subs[sym])
                else:
                    val[kind] = (rng.uniform(-np.pi, np.pi) if kind == "theta"
                                 else rng.choice([-1, 1]) * rng.uniform(0.3, 1.5))
                    values[sym] = val[kind]
            if g["Ks"] in pc.subs:
                alpha = math.atan2(float(pc.subs[g["Ks"]]), float(pc.subs[g["Kc"]]))
            else:
                alpha = rng.uniform(-np.pi, np.pi)
                values[g["Ks"]], values[g["Kc"]] = math.sin(alpha), math.cos(alpha)
            joints.append(Joint(j.type, theta=val["theta"], d=val["d"], a=val["a"],
                                alpha=alpha, angle_unit="rad"))
        inst = Machine(machine.name, tuple(joints), machine.source, machine.length_unit, "rad")
        out.append(_Instance(inst, values, _scale(inst)))
    return out


def _scale(m: Machine) -> float:
    """A characteristic length of ``m``: Σ|a_i| + Σ|d_i| of its rotational joints, or 1."""
    total = sum(abs(j.a) for j in m.joints) + sum(abs(j.d) for j in m.joints
                                                  if j.is_rotational)
    return total if total > 0 else 1.0


def _random_q(inst: _Instance, rng, k: int) -> np.ndarray:
    rot = np.array([j.is_rotational for j in inst.machine.joints])
    Q = rng.uniform(-np.pi, np.pi, (k, inst.machine.n))
    Q[:, ~rot] = rng.uniform(-2, 2, (k, int((~rot).sum()))) * inst.length
    return Q


def _quantity(J: np.ndarray) -> float:
    n = J.shape[1]
    if n == 6:
        return float(np.linalg.det(J))
    return float(np.linalg.det(J.T @ J if n < 6 else J @ J.T))


def _quantity_scale(J: np.ndarray) -> float:
    """Hadamard-type bound of |quantity|: product of column (or row) norms, squared for
    the Gram determinants."""
    n = J.shape[1]
    if n == 6:
        return float(np.prod(np.linalg.norm(J, axis=0)))
    if n < 6:
        return float(np.prod(np.linalg.norm(J, axis=0)) ** 2)
    return float(np.prod(np.sort(np.linalg.norm(J, axis=0))[-6:]) ** 2)


def _rank_ratio(J: np.ndarray) -> float:
    """σ_min/σ_max of J with unit columns: 0 exactly where the rank drops below min(6, n)."""
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    s = np.linalg.svd(J / norms, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


class _Evaluator:
    """Numeric evaluation of expressions in q1..qn and geometry symbols."""

    def __init__(self, n: int, geo_symbols: list[sp.Symbol]):
        self.q = list(joint_symbols(n))
        self.geo = geo_symbols

        self.cache: dict = {}

    def __call__(self, expr: sp.Expr, Q: np.ndarray, values: dict) -> np.ndarray:
        f = self.cache.get(expr)
        if f is None:
            f = self.cache[expr] = sp.lambdify(self.q + self.geo, expr, "numpy")
        with np.errstate(all="ignore"):     # a non-finite value fails the checks itself
            out = f(*Q.T, *[values[g] for g in self.geo])
        return np.broadcast_to(np.asarray(out, dtype=float), (Q.shape[0],))


# --- main -----------------------------------------------------------------------------

def conditions(machine: Machine, geometry: str = "numeric", *,
               substitutions: Mapping | None = None, method: str = "auto",
               max_terms: int = 10000, check: bool = True, samples: int = 4,
               zero_points: int = 2, rtol: float = 1e-7, zero_tol: float = 1e-7,
               geom_tol: float = 1e-6, seed: int = 0) -> SingularityReport:
    """Singular conditions of ``machine``: its determinant factored and classified.

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        Table values exact, or lengths/offsets/twists as symbols (see the module
        docstring; ``substitutions`` fixes some of them).
    substitutions : mapping, optional
        Geometry symbol (or its name, e.g. ``"a4"``) -> number; ``geometry="symbolic"``
        only. Fix a twist with both ``Ks_i`` and ``Kc_i``; :func:`table_values` gives
        the machine's own values.
    method : {"auto", "wrist-decoupled", "full", "gram"}
        ``"auto"``: wrist-decoupled when n = 6 and axes 4–6 meet in one point, full
        when n = 6 otherwise, gram when n ≠ 6.
    max_terms : int, default 10000
        Stop (``complete=False``, a note says why) when a polynomial passes this size.
    check : bool, default True
        Check every simplified factor against its polynomial and the product against
        the numeric determinant at random poses (raise :class:`CheckError` on a
        mismatch). ``False`` skips these two checks only (for timing the algebra); the
        points on each condition, their rank test and the classification always run.
    samples : int, default 4
        Random poses for the product check (per random geometry instance; two
        instances with symbolic geometry).
    zero_points : int, default 2
        Points sought on each condition for its verification and classification.
    rtol : float, default 1e-7
        Product check: ``|Π − det| ≤ rtol · Π‖J_col‖`` (Hadamard's bound).
    zero_tol : float, default 1e-7
        On a condition, σ_min/σ_max of J with unit columns must be at most this.
    geom_tol : float, default 1e-6
        Relative tolerance of the geometric tests deciding the class.
    seed : int, default 0
        Seed of the random poses and geometry values (results are deterministic).

    Returns
    -------
    SingularityReport

    Raises
    ------
    MachineError
        Unknown method or geometry, bad substitutions, ``"wrist-decoupled"`` without a
        spherical wrist, ``"full"`` for n ≠ 6, ``"gram"`` for n = 6.
    CheckError
        A check failed.

    Examples
    --------
    >>> import reconkin
    >>> r = conditions(reconkin.load("cnc-fig1b"))
    >>> r.method, [str(c) for c in r.factors], r.constant
    ('wrist-decoupled', ['sin(q5) = 0'], -1)
    >>> r.factors[0].cls
    'wrist'
    """
    start = time.perf_counter()
    if method not in METHODS:
        raise MachineError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    n = machine.n
    if method == "full" and n != 6:
        raise MachineError(f"method 'full' needs a square Jacobian: {machine.name} has "
                           f"{n} joints (use 'gram')")
    if method == "gram" and n == 6:
        raise MachineError(f"method 'gram' is for n != 6: {machine.name} has 6 joints")
    quantity = "det J" if n == 6 else ("det(J^T J)" if n < 6 else "det(J J^T)")
    try:
        pc = PolyChain(machine, geometry, substitutions, max_terms=max_terms)
        wrist = method in ("auto", "wrist-decoupled") and has_spherical_wrist(pc)
    except TooLarge as exc:         # max_terms tiny: even a link or the wrist test
        if method == "auto":
            method = "gram" if n != 6 else "full"
        subs = parse_substitutions(machine, substitutions)
        return SingularityReport(machine=machine.name, n=n, method=method,
                                 quantity=quantity, geometry=geometry,
                                 substitutions={s.name: v for s, v in subs.items()},
                                 constant=sp.nan, factors=(), determinant=None,
                                 singular_everywhere=False, complete=False,
                                 notes=(f"{quantity} not computed symbolically: {exc}",),
                                 seconds=time.perf_counter() - start)
    if method == "wrist-decoupled" and not wrist:
        raise MachineError(f"method 'wrist-decoupled': {machine.name} has no spherical "
                           f"wrist (axes 4-6 do not meet in one point)")
    if method == "auto":
        method = ("gram" if n != 6 else
                  "wrist-decoupled" if wrist else "full")
    subs_out = {s.name: v for s, v in pc.subs.items()}
    base = dict(machine=machine.name, n=n, method=method, quantity=quantity,
                geometry=geometry, substitutions=subs_out)
    rng = np.random.default_rng(seed)
    geo_syms = sorted(set().union(*[e.free_symbols for e in pc.to_expr.values()]) -
                      set(joint_symbols(n)), key=lambda s: s.name)
    ev = _Evaluator(n, geo_syms)
    insts = _instances(machine, pc, 2, rng)
    factorizer = HalfAngleFactorizer(pc)
    notes: list[str] = []
    try:
        if method == "gram":
            minors = _maximal_minors(pc)
            g = factorizer.gcd(minors)
            # only the zero set of the gcd matters: its square-free part (sin q4 rather
            # than sin q4·(1 + cos q4), the half-angle factors S·C² of the gcd)
            pieces = [("gram", g.sqf_part() if g else g)]
            determinant = _gram_expression(pc, factorizer, minors, notes, ev, insts, rng,
                                           rtol, check)
        else:
            pieces = (_wrist_decoupled if method == "wrist-decoupled" else _full)(pc)
        if any(not p for _, p in pieces):
            notes += _everywhere_notes(pieces, insts, rng, zero_tol, geom_tol)
            return SingularityReport(constant=sp.Integer(0), factors=(),
                                     determinant=sp.Integer(0), singular_everywhere=True,
                                     notes=tuple(notes),
                                     seconds=time.perf_counter() - start, **base)
        constant, factors = _factor(pc, factorizer, pieces, ev, insts, rng, rtol, check,
                                    half=method == "gram")
    except TooLarge as exc:
        return SingularityReport(constant=sp.nan, factors=(), determinant=None,
                                 singular_everywhere=False, complete=False,
                                 notes=(f"{quantity} not computed symbolically: {exc}",),
                                 seconds=time.perf_counter() - start, **base)
    if method == "gram":
        constant = sp.Integer(1)
        factors = [Condition(f.expr, f.joints, f.cls, f.power, f.block) for f in factors]
        if not factors:
            notes.append(f"the maximal minors have no common factor: the rank never drops "
                         f"below {min(6, n)} on a hypersurface (only, if at all, where "
                         f"all of them vanish together)")
    else:
        determinant = _product(constant, [c.expr ** c.power for c in factors])
    if check and determinant is not None:
        _check_product(determinant, ev, insts, rng, samples, rtol)
    factors = [_classify(c, ev, insts, pc, rng, zero_points, zero_tol, geom_tol)
               for c in factors]
    kept, never, unproved = [], [], []
    for c in factors:
        if c.joints and not c.points:
            proof = _nonvanishing(c, machine)
            if isinstance(proof, NonvanishingFactor):
                never.append(proof)
                continue
            unproved.append(f"{c} ({proof})")
        kept.append(c)
    if unproved:
        notes.append("no real pose found on: " + "; ".join(unproved))
    return SingularityReport(constant=constant, factors=tuple(kept),
                             determinant=determinant, singular_everywhere=False,
                             notes=tuple(notes), seconds=time.perf_counter() - start,
                             nonvanishing=tuple(never), **base)


def _gram_expression(pc: PolyChain, factorizer, minors: list, notes: list, ev, insts,
                     rng, rtol, check) -> sp.Expr | None:
    """det(JᵀJ) (or det(JJᵀ)) = Σ minor² (Cauchy–Binet), factored like det J
    (``11025000000*sin(q2)**2``, not ``11025000000*(1 - cos(q2)**2)``) when small enough;
    expanded when its factorisation passes ``max_terms``; ``None`` and a note when the
    sum itself is too large."""
    size = sum(len(p) ** 2 for p in minors)
    if size > pc.max_terms:
        notes.append(f"Gram determinant not expanded (about {size} terms > max_terms="
                     f"{pc.max_terms}); conditions come from the maximal minors")
        return None
    total = pc.ring.zero
    for p in minors:
        total = pc.reduce(total + p * p)
    if not total:
        return sp.Integer(0)
    try:
        constant, fl = factorizer.factor(total)
    except TooLarge:
        return sp.factor_terms(pc.as_expr(total))
    parts = []
    for f, k in fl:
        raw = pc.as_expr(f)
        expr = _trig_form(raw, len(f))
        if check and expr is not raw:
            _check_equal(raw, expr, ev, insts, rng, rtol)
        parts.append(expr ** k)
    return _product(constant, parts)


def _product(constant: sp.Expr, parts) -> sp.Expr:
    """``constant · Π parts``, the constant kept outside a single sum (SymPy would
    distribute ``c·(a + b)`` into ``c·a + c·b``)."""
    prod = sp.Mul(*parts)
    if prod.is_Add and constant != 1:
        return sp.Mul(constant, prod, evaluate=False)
    return constant * prod


def _factor(pc, factorizer, pieces, ev, insts, rng, rtol, check, half=False):
    """Factor every piece, return (constant, [Condition]) with trig-form factors.
    ``half``: the pieces are already half-angle polynomials (a gcd of minors)."""
    constant = sp.Integer(1)
    out = []
    qnames = {q: i for i, q in enumerate(joint_symbols(pc.machine.n), start=1)}
    for block, poly in pieces:
        coeff, fl = (factorizer.factor_half(poly) if half and factorizer.npair
                     else factorizer.factor(poly))
        constant *= coeff
        for f, k in fl:
            raw = pc.as_expr(f)
            expr = _trig_form(raw, len(f))
            if check and expr is not raw:
                _check_equal(raw, expr, ev, insts, rng, rtol)
            if expr.is_number:                          # a constant factor (e.g. sqrt 2)
                constant *= expr ** k
                continue
            content, expr = _primitive(expr)
            constant *= content ** k
            if expr.could_extract_minus_sign():
                expr = -expr
                constant *= (-1) ** k
            joints = tuple(sorted(qnames[s] for s in expr.free_symbols if s in qnames))
            out.append(Condition(expr, joints, "geometry" if not joints else "other",
                                 int(k), block))
    return constant, out


TRIGSIMP_TERMS = 12
"""Factors of more terms are shown in their normal form, without ``sympy.trigsimp``:
on large factors it takes tens of seconds and seldom shortens them."""


def _trig_form(raw: sp.Expr, terms: int) -> sp.Expr:
    """``sympy.trigsimp(raw)`` (sums of angles: ``s2·c3 + c2·s3 → sin(q2 + q3)``) for a
    factor of at most :data:`TRIGSIMP_TERMS` terms, kept only when it is not longer
    (``sympy.count_ops``); else ``raw`` itself, the normal form (every sine of an angle,
    and every ``Ks_i``, at most linear)."""
    if terms > TRIGSIMP_TERMS:
        return raw
    simple = sp.trigsimp(raw)
    return simple if sp.count_ops(simple) <= sp.count_ops(raw) else raw


_BIG_COEFFICIENT = 10 ** 6


def _primitive(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``(content, primitive)`` with ``expr = content · primitive``.

    Exact coefficients: the content is divided out exactly
    (``sympy.Expr.as_content_primitive``: integer, coprime coefficients); when the
    largest of these integers reaches 10^6 (lengths computed in floating point give
    17 digits), a power of ten is divided out instead, so the largest coefficient lies
    in [1, 10) and they print as decimals (:func:`reconkin.transforms.format_expr`). Float
    coefficients (angles whose sine and cosine are not exact): the terms are divided
    by the largest absolute coefficient, so the largest is ±1 (a rescaling at the
    rounding level of the floats; the product check covers it).
    """
    if not expr.has(sp.Float):
        content, prim = expr.as_content_primitive()
        terms = [t.as_coeff_Mul() for t in sp.Add.make_args(prim)]
        big = max(abs(c) for c, _ in terms)
        if big.is_Integer and big >= _BIG_COEFFICIENT:
            # integers of 17 digits (lengths computed in floating point): a power of ten
            # out instead, the largest coefficient in [1, 10), still exact decimals
            scale = sp.Integer(10) ** (len(str(big)) - 1)
            content, prim = content * scale, sp.Add(*[(c / scale) * t for c, t in terms])
        return content, prim
    terms = [t.as_coeff_Mul() for t in sp.Add.make_args(expr)]
    scale = max(abs(c) for c, _ in terms)
    if scale == 0 or scale == 1:
        return sp.Integer(1), expr
    coeffs = [c / scale for c, _ in terms]
    coeffs = [sp.Integer(1 if c > 0 else -1) if float(abs(c)) == 1.0 else c for c in coeffs]
    return scale, sp.Add(*[c * t for c, (_, t) in zip(coeffs, terms)])


def _check_equal(raw, simple, ev, insts, rng, rtol):
    """A simplified factor equals its unsimplified form at random points."""
    for inst in insts:
        Q = _random_q(inst, rng, 3)
        a, b = ev(raw, Q, inst.values), ev(simple, Q, inst.values)
        scale = np.maximum(1.0, np.abs(a))
        if not np.all(np.abs(a - b) <= 1e3 * rtol * scale):
            raise CheckError(f"simplification changed a factor: {raw} -> {simple}")


def _check_product(determinant, ev, insts, rng, samples, rtol):
    for inst in insts:
        Q = _random_q(inst, rng, samples)
        got = ev(determinant, Q, inst.values)
        for q, g in zip(Q, got):
            J = inst.machine.jacobian(q)
            want, scale = _quantity(J), _quantity_scale(J)
            if not abs(g - want) <= rtol * max(scale, 1e-300):
                raise CheckError(f"{inst.machine.name}: product of factors {g:.12g} != "
                                 f"numeric {want:.12g} at q={q.tolist()}")


def _everywhere_notes(pieces, insts, rng, zero_tol, geom_tol) -> tuple[str, ...]:
    zero = [b for b, p in pieces if not p]
    notes = [f"identically zero: {', '.join(zero)} block; the structure is singular "
             f"everywhere"]
    for inst in insts:
        for q in _random_q(inst, rng, 3):
            J = inst.machine.jacobian(q)
            if _rank_ratio(J) > zero_tol:
                raise CheckError(f"{inst.machine.name}: symbolic determinant is 0 but the "
                                 f"numeric Jacobian has full rank at q={q.tolist()}")
    if insts:
        inst = insts[0]
        q = _random_q(inst, rng, 1)[0]
        cls = _class_at(inst, q, geom_tol, has_wrist=False)
        if cls != "other":
            notes.append(f"class at random poses: {cls}")
    return tuple(notes)


# --- points on a condition and classification --------------------------------------------

def _points_on(expr, ev, inst, rng, joints, count, zero_tol):
    """Up to ``count`` poses on ``expr = 0``: random poses, one joint swept and the root
    refined by bisection (or, without a sign change, by a golden-section search on
    |expr|, accepted when |expr| is tiny against its range)."""
    points = []
    for attempt in range(4 * count):
        if len(points) >= count:
            break
        q0 = _random_q(inst, rng, 1)[0]
        for j in rng.permutation(joints):
            j = int(j) - 1
            rot = inst.machine.joints[j].is_rotational
            lo, hi = (-np.pi, np.pi) if rot else (-2 * inst.length, 2 * inst.length)
            t = np.linspace(lo, hi, 181)
            Q = np.tile(q0, (t.size, 1))
            Q[:, j] = t
            v = ev(expr, Q, inst.values)
            root = _root_along(lambda x: ev(expr, _with(q0, j, x), inst.values), t, v)
            if root is not None:
                points.append(_with(q0, j, np.array([root]))[0])
                break
    return points


def _with(q0, j, x):
    Q = np.tile(q0, (np.size(x), 1))
    Q[:, j] = x
    return Q


def _root_along(f, t, v):
    idx = np.nonzero(v == 0)[0]
    if idx.size:
        return float(t[idx[0]])
    sign = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
    if sign.size:
        a, b = t[sign[0]], t[sign[0] + 1]
        fa = f(np.array([a]))[0]
        for _ in range(80):
            mid = 0.5 * (a + b)
            fm = f(np.array([mid]))[0]
            if fm == 0:
                return float(mid)
            if np.sign(fm) == np.sign(fa):
                a, fa = mid, fm
            else:
                b = mid
        return float(0.5 * (a + b))
    span = float(np.max(np.abs(v)))
    if span == 0:
        return None
    i = int(np.argmin(np.abs(v)))
    a, b = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    g = (math.sqrt(5) - 1) / 2
    for _ in range(100):
        c, d = b - g * (b - a), a + g * (b - a)
        if abs(f(np.array([c]))[0]) < abs(f(np.array([d]))[0]):
            b = d
        else:
            a = c
    x = 0.5 * (a + b)
    return float(x) if abs(f(np.array([x]))[0]) <= 1e-10 * span else None


# --- factors of constant sign ---------------------------------------------------------

_GRID_BUDGETS = (2 ** 12, 2 ** 16, 2 ** 20)   # grid points tried in turn


def _trig_bounds(expr: sp.Expr, syms: list[sp.Symbol]):
    """``(B, D)``: ``B ≥ sup |expr|`` and ``D[j] ≥ sup |∂expr/∂syms[j]|`` over all real
    values of ``syms``, for an expression built of numbers, ``+``, ``·``, positive
    integer powers and ``sin``/``cos`` of ``Σ k_j·q_j + c`` with integer ``k_j`` (then
    ``expr`` is 2π-periodic in every variable). ``None`` for anything else.

    Rules: ``|sin u| ≤ 1``, ``|∂ sin u/∂q_j| ≤ |∂u/∂q_j|``, sums add, products follow
    the product rule, ``|∂u^m| ≤ m·B_u^(m-1)·D_u``.
    """
    k = len(syms)
    if expr.is_number:
        if not expr.is_real:
            return None
        return float(abs(expr)), [0.0] * k
    if isinstance(expr, (sp.sin, sp.cos)):
        arg = expr.args[0]
        if not arg.is_polynomial(*syms):
            return None
        D = []
        for q in syms:
            d = arg.diff(q)
            if not (d.is_number and d.is_integer):
                return None
            D.append(float(abs(d)))
        return 1.0, D
    if expr.is_Add or expr.is_Mul:
        parts = [_trig_bounds(a, syms) for a in expr.args]
        if any(p is None for p in parts):
            return None
        if expr.is_Add:
            return (sum(b for b, _ in parts),
                    [sum(d[j] for _, d in parts) for j in range(k)])
        B = float(np.prod([b for b, _ in parts]))
        D = [sum(d[j] * float(np.prod([b for l, (b, _) in enumerate(parts) if l != i]))
                 for i, (_, d) in enumerate(parts)) for j in range(k)]
        return B, D
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        inner = _trig_bounds(expr.base, syms)
        if inner is None:
            return None
        b, d = inner
        m = int(expr.exp)
        return b ** m, [m * b ** (m - 1) * dj for dj in d]
    return None


def _nonvanishing(cond: Condition, machine: Machine):
    """A :class:`NonvanishingFactor` when ``cond.expr`` provably never vanishes, else a
    short reason (str) why that could not be shown.

    Proof: ``expr`` is 2π-periodic in its k rotational joints (:func:`_trig_bounds`),
    so ``[-π, π]^k`` covers every pose. On a grid of N points per joint (spacing
    ``h = 2π/(N-1)``) every pose lies within ``h/2`` of a grid point in each joint,
    hence ``|expr| ≥ min_grid |expr| − Σ_j D_j·h/2``. When that bound is positive
    (beyond a rounding margin) and the sign is the same at every grid point, ``expr``
    has the sign of the grid everywhere. Grids of 2^12, 2^16, 2^20 points are tried.
    """
    qs = joint_symbols(machine.n)
    syms = [qs[j - 1] for j in cond.joints]
    if cond.expr.free_symbols - set(syms):
        return "coefficients in geometry symbols: sign not decided"
    if any(not machine.joints[j - 1].is_rotational for j in cond.joints):
        return "a translational joint: unbounded, sign not decided"
    bounds = _trig_bounds(cond.expr, syms)
    if bounds is None:
        return "not a trigonometric polynomial of the expected form: sign not decided"
    B, D = bounds
    f = sp.lambdify(syms, cond.expr, "numpy")
    k = len(syms)
    for budget in _GRID_BUDGETS:
        N = max(3, int(round(budget ** (1.0 / k))))
        t = np.linspace(-np.pi, np.pi, N)
        grids = np.meshgrid(*([t] * k), indexing="ij", sparse=True)
        with np.errstate(all="ignore"):     # non-finite: refused just below
            v = np.broadcast_to(np.asarray(f(*grids), dtype=float), (N,) * k)
        lo, hi = float(v.min()), float(v.max())
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return "not finite on the grid"
        if lo <= 0 <= hi:
            return f"it changes sign or vanishes on a {N}^{k} grid"
        h = 2 * np.pi / (N - 1)
        bound = min(abs(lo), abs(hi)) - sum(D) * h / 2 - 1e-9 * B
        if bound > 0:
            return NonvanishingFactor(cond.expr, cond.joints, cond.power, cond.block,
                                      1 if lo > 0 else -1, bound, N ** k)
    return (f"constant sign on a {N}^{k} grid, min |f| = {min(abs(lo), abs(hi)):.3g}, "
            f"but not proved nonzero")


def _classify(cond, ev, insts, pc, rng, zero_points, zero_tol, geom_tol):
    if not cond.joints:
        return cond
    inst = insts[0]
    pts = _points_on(cond.expr, ev, inst, rng, cond.joints, zero_points, zero_tol)
    wrist = has_spherical_wrist(pc)
    q_generic = _random_q(inst, rng, 1)[0]
    generic = frozenset(_tests_at(inst, q_generic, geom_tol, wrist))
    elbow = None
    if len(cond.joints) == 1:
        elbow = (cond.joints[0], _arm_rank(inst, q_generic, geom_tol))
    classes = []
    for q in pts:
        J = inst.machine.jacobian(q)
        if _rank_ratio(J) > zero_tol:
            raise CheckError(f"{inst.machine.name}: condition {cond} holds at "
                             f"q={q.tolist()} but the Jacobian has full rank there")
        classes.append(_class_at(inst, q, geom_tol, wrist, generic, elbow))
    cls = classes[0] if classes and all(c == classes[0] for c in classes) else "other"
    return Condition(cond.expr, cond.joints, cls, cond.power, cond.block, len(pts))


def _class_at(inst: _Instance, q: np.ndarray, tol: float, has_wrist: bool,
              generic: frozenset = frozenset(), elbow=None) -> str:
    """The geometric class of a singular pose ``q`` (module docstring, "Classes"):
    the first of wrist, elbow, shoulder, translational whose test holds at ``q`` and
    not in ``generic`` (the tests that already hold at a generic pose, e.g. the
    parallel axes of a planar arm, which tell nothing). ``elbow``: ``(k, rank)`` for
    a condition in the single joint k, ``rank`` the arm's generic rank
    (:func:`_arm_rank`)."""
    for name in _tests_at(inst, q, tol, has_wrist, elbow):
        if name not in generic:
            return name
    return "other"


def _wrist_point(m: Machine, T: np.ndarray, tol: float, L: float):
    """``(W, arm)``: the point where the last three (rotational) axes meet and the
    number of joints before them; when they do not meet (numerically, at this pose),
    the origin of frame n−1 (on the last axis) and n − 1 if the last joint is
    rotational, else the origin of the last frame and n."""
    n = m.n
    if n >= 4 and m.types[-3:] == "RRR":
        z, o = T[n - 3:n, :3, 2], T[n - 3:n, :3, 3]
        P = [np.eye(3) - np.outer(zi, zi) for zi in z]     # projectors across each axis
        x = np.linalg.lstsq(sum(P), sum(Pi @ oi for Pi, oi in zip(P, o)), rcond=None)[0]
        if all(np.linalg.norm(np.cross(zi, x - oi)) <= tol * L for zi, oi in zip(z, o)):
            return x, n - 3
    if m.joints[-1].is_rotational:
        return T[n - 1, :3, 3], n - 1          # on the last axis: that joint does not move it
    return T[n, :3, 3], n


def _arm_columns(m: Machine, T: np.ndarray, tol: float, L: float):
    """``(cols, W)``: velocities of the point W of :func:`_wrist_point` produced by the
    arm's joints (R columns divided by L, so both kinds are dimensionless)."""
    W, arm = _wrist_point(m, T, tol, L)
    z, o = T[:, :3, 2], T[:, :3, 3]
    cols = [np.cross(z[i], W - o[i]) / L if m.joints[i].is_rotational else z[i]
            for i in range(arm)]
    return cols, W


def _rank(cols, tol: float) -> int:
    if not cols:
        return 0
    s = np.linalg.svd(np.array(cols).T, compute_uv=False)
    return int(np.sum(s > tol * max(s[0], 1e-300))) if s[0] > 0 else 0


def _arm_rank(inst: _Instance, q: np.ndarray, tol: float) -> int:
    """Rank of the arm's velocities of the wrist centre (:func:`_arm_columns`) at ``q``."""
    T = inst.machine.fkine_all(q)
    return _rank(_arm_columns(inst.machine, T, tol, inst.length)[0], tol)


def _tests_at(inst: _Instance, q: np.ndarray, tol: float, has_wrist: bool,
              elbow=None) -> list[str]:
    """Every geometric test that holds at ``q``, in the order of :data:`CLASSES`."""
    m = inst.machine
    T = m.fkine_all(q)
    z = T[:, :3, 2]                      # z_k, k = 0..n
    o = T[:, :3, 3]
    n, L = m.n, inst.length
    out = []
    if n >= 3 and m.types[-3:] == "RRR":
        s = np.linalg.svd(z[n - 3:n].T, compute_uv=False)
        if s[-1] <= tol * s[0]:
            out.append("wrist")
    if has_wrist:
        c = o[5]
        cols = [np.cross(z[i], c - o[i]) if m.joints[i].is_rotational else z[i]
                for i in range(3)]                  # J11: wrist-centre velocity, joints 1-3
        if m.joints[1].is_rotational and m.joints[2].is_rotational:
            u, w = cols[1], cols[2]
            nu, nw = np.linalg.norm(u), np.linalg.norm(w)
            if nu > tol * L and nw > tol * L and np.linalg.norm(np.cross(u, w)) <= tol * nu * nw:
                out.append("elbow")
        if m.joints[0].is_rotational:
            s23 = np.linalg.svd(np.array(cols[1:]).T, compute_uv=False)
            s = np.linalg.svd(np.array(cols).T, compute_uv=False)
            if np.linalg.norm(cols[0]) <= tol * L:
                out.append("shoulder")          # wrist centre on axis 1
            elif s23[-1] > tol * s23[0] and s[-1] <= tol * s[0]:
                out.append("shoulder")          # joint 1 moves c within joints 2-3's plane
    if elbow is not None and "elbow" not in out and _stretched(m, T, tol, L, *elbow):
        out.append("elbow")
    tcols = [z[i] for i in range(n) if not m.joints[i].is_rotational]
    if len(tcols) >= 2:
        s = np.linalg.svd(np.array(tcols), compute_uv=False)
        if s[-1] <= tol * s[0]:
            out.append("translational")
    return out


def _stretched(m: Machine, T: np.ndarray, tol: float, L: float, k: int,
               generic_rank: int) -> bool:
    """The elbow test of any arm, for a condition in the single joint ``k``: joint k is
    rotational, neither the first joint nor one of the wrist, it moves the wrist centre
    W (:func:`_wrist_point`; the last origin without a wrist), W is off the first axis,
    and the arm's velocities of W lose rank against a generic pose. Since the
    condition involves q_k alone, the distance from the joints before k to W changes
    with q_k only, and the lost direction is that distance: the arm is stretched or
    folded at joint k (the SCARA's ``sin q2 = 0``, a 7-joint arm's ``sin q4 = 0``)."""
    cols, W = _arm_columns(m, T, tol, L)
    if not (2 <= k <= len(cols)) or not m.joints[k - 1].is_rotational:
        return False
    if np.linalg.norm(cols[k - 1]) <= tol:
        return False
    if m.joints[0].is_rotational and np.linalg.norm(cols[0]) <= tol:
        return False                                  # W on the first axis: shoulder
    return _rank(cols, tol) < generic_rank
