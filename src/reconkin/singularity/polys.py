"""The Jacobian of a machine as polynomials in the sines and cosines of its angles.

Every angle ``φ`` of the chain (the joint angle ``q_i + θ_i`` of a rotational joint, a
twist α_i, the fixed angle θ_i of a translational joint whose sine and cosine are not
rational) is replaced by a pair of ring generators ``(s, c)`` standing for
``(sin φ, cos φ)``; lengths are rational numbers or generators (``a_i``, ``d_i``),
the joint variable of a translational joint is a generator ``q_i``. The link
transform of the paper's equation 1 is then a matrix of polynomials, and so are the
frames, the Jacobian (eq. 14–17) and its determinant.

The only identity used is ``s² + c² = 1`` for every pair: :meth:`PolyChain.reduce`
rewrites ``s²`` as ``1 − c²`` until every generator ``s`` appears at most linearly. The
set ``{s² + c² − 1}`` is a Gröbner basis of its ideal (its leading monomials ``s²`` are
coprime), so this normal form is unique: two polynomials are equal as functions of
the angles exactly when their normal forms are equal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import sympy as sp
from sympy import QQ
from sympy.polys.rings import PolyElement, PolyRing

from ..algebra import Algebra
from ..errors import MachineError
from ..options import check_geometry
from ..kinematics import (chain, cross, inverse, link_transform, position_of,
                          vector_columns)
from ..model import MachineModel as Machine
from ..transforms import (exact_angle, exact_length, exact_row, geometry_symbols,
                          joint_symbols)

__all__ = ["PolyChain", "TooLarge", "parse_substitutions", "GEOMETRY_KINDS"]

GEOMETRY_KINDS = ("theta", "d", "a", "Ks", "Kc")


class TooLarge(Exception):
    """An intermediate polynomial passed ``max_terms`` terms."""


def parse_substitutions(machine: Machine, substitutions: Mapping | None
                        ) -> dict[sp.Symbol, sp.Expr]:
    """Check ``substitutions`` (geometry symbol or its name -> number), exact values.

    Keys are the geometry symbols of :func:`reconkin.transforms.geometry_symbols`
    (``a4``, ``d5``, ``Ks2``, ``theta3`` …) or their names; values are numbers (floats
    become the rational of their shortest decimal, as table lengths do; a ``theta``
    value is in radians). A twist is fixed by giving both ``Ks_i`` and ``Kc_i`` with
    ``Ks_i² + Kc_i² = 1``.
    """
    known = {}
    for i in range(1, machine.n + 1):
        for sym in geometry_symbols(i).values():
            known[sym.name] = sym
    out: dict[sp.Symbol, sp.Expr] = {}
    for key, value in (substitutions or {}).items():
        name = key.name if isinstance(key, sp.Symbol) else str(key)
        if name not in known:
            raise MachineError(f"substitutions: unknown geometry symbol {name!r} for "
                               f"{machine.name} (expected theta/d/a/Ks/Kc 1..{machine.n})")
        if isinstance(value, bool) or not isinstance(value, (int, float, sp.Rational)):
            if isinstance(value, sp.Expr) and value.is_number:
                value = sp.nsimplify(value) if value.is_Float else value
            else:
                raise MachineError(f"substitutions: {name} must be a number, got {value!r}")
        if isinstance(value, float):
            if not math.isfinite(value):
                raise MachineError(f"substitutions: {name} must be finite, got {value!r}")
            value = exact_length(value)
        value = sp.sympify(value)
        try:
            finite = value.is_real is not False and math.isfinite(float(value))
        except (OverflowError, TypeError):
            finite = False
        if not finite:
            raise MachineError(f"substitutions: {name} must be a finite real number, got "
                               f"{value}")
        out[known[name]] = value
    for i in range(1, machine.n + 1):
        g = geometry_symbols(i)
        ks, kc = g["Ks"] in out, g["Kc"] in out
        if ks != kc:
            raise MachineError(f"substitutions: give both Ks{i} and Kc{i}, or neither")
        if ks and sp.simplify(out[g["Ks"]] ** 2 + out[g["Kc"]] ** 2 - 1) != 0:
            raise MachineError(f"substitutions: Ks{i}**2 + Kc{i}**2 must be 1, got "
                               f"{out[g['Ks']]}, {out[g['Kc']]}")
    return out


@dataclass
class _Angle:
    """A pair of generators (s, c) and what they stand for."""

    s: sp.Symbol
    c: sp.Symbol
    sin: sp.Expr
    cos: sp.Expr
    twist: bool = False       # a symbolic twist (Ks_i, Kc_i): no half angles


@dataclass
class PolyChain:
    """A machine's frames as polynomials over QQ (see the module docstring).

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        ``"numeric"``: table values, exact. ``"symbolic"``: every θ, d, a, Ks, Kc
        a symbol (names of :func:`reconkin.transforms.geometry_symbols`), except
        those fixed by ``substitutions``.
    substitutions : mapping, optional
        Geometry symbol (or name) -> number, only with ``geometry="symbolic"``.
    max_terms : int
        Raise :class:`TooLarge` when a polynomial passes this many terms.
    """

    machine: Machine
    geometry: str = "numeric"
    substitutions: Mapping | None = None
    max_terms: int = 10000
    ring: PolyRing = field(init=False)
    angles: list[_Angle] = field(init=False)

    def __post_init__(self) -> None:
        check_geometry(self.geometry)
        for i, joint in enumerate(self.machine.joints, start=1):
            if joint.kind.weights not in ((1, 0), (0, 1)):
                raise MachineError(f"joint {i}: type {joint.type!r} ({joint.kind.name}) "
                                   f"has no polynomial model (R and T joints have)")
        if self.substitutions and self.geometry != "symbolic":
            raise MachineError("substitutions apply to geometry='symbolic' only")
        self.subs = parse_substitutions(self.machine, self.substitutions)
        self._build()

    # --- construction -------------------------------------------------------------
    def _value(self, i: int, kind: str):
        """Row i's ``kind`` value: a symbol (symbolic, not substituted) or exact number."""
        joint = self.machine.joints[i - 1]
        if self.geometry == "symbolic":
            sym = geometry_symbols(i)[kind]
            return self.subs.get(sym, sym)
        return exact_row(joint)[kind]

    def _build(self) -> None:
        m = self.machine
        qs = joint_symbols(m.n)
        gens: list[sp.Symbol] = []
        self.angles = []
        self.to_expr: dict[sp.Symbol, sp.Expr] = {}   # generator -> what it stands for
        rows = []
        for i, joint in enumerate(m.joints, start=1):
            theta = self._value(i, "theta")
            if joint.is_rotational:
                phi = qs[i - 1] + theta
                a = self._angle(f"_s{i}", f"_c{i}", sp.sin(phi), sp.cos(phi), gens)
                C, S = a.c, a.s
                d = self._scalar(self._value(i, "d"), gens)
            else:
                S, C = self._sincos(f"_st{i}", f"_ct{i}", sp.sin(theta), sp.cos(theta), gens)
                gens.append(qs[i - 1])
                self.to_expr[qs[i - 1]] = qs[i - 1]
                d = [qs[i - 1], self._scalar(self._value(i, "d"), gens)]
            ks, kc = self._value(i, "Ks"), self._value(i, "Kc")
            if isinstance(ks, sp.Symbol) and isinstance(kc, sp.Symbol):
                a_ = self._angle(ks.name, kc.name, ks, kc, gens, symbols=(ks, kc))
                Ks, Kc = a_.s, a_.c
            elif ks.is_Rational and kc.is_Rational:
                Ks, Kc = ks, kc
            else:
                Ks, Kc = self._sincos(f"_sa{i}", f"_ca{i}", ks, kc, gens)
            rows.append((C, S, d, self._scalar(self._value(i, "a"), gens), Ks, Kc))
        tool = self._tool_values(gens)
        self.ring = PolyRing(gens, QQ) if gens else PolyRing([sp.Symbol("_unused")], QQ)
        self.gens = tuple(gens)
        self.pairs = [(gens.index(a.s), gens.index(a.c)) for a in self.angles]
        self.twist_pairs = [(gens.index(a.s), gens.index(a.c)) for a in self.angles
                            if a.twist]
        self.algebra = Algebra("ring", self.ring.zero, self.ring.one, reduce=self.reduce)
        self.link_values = [tuple(self._ring(v) for v in row) for row in rows]
        self._build_tool(*tool)

    def _tool_values(self, gens):
        """``(xyz, [(sin, cos) of roll, pitch, yaw])`` of the ``[tool]`` placement:
        exact lengths; each sine/cosine a rational or a generator (:meth:`_sincos`)."""
        tool = self.machine.tool
        if tool is None:
            return [0, 0, 0], [(0, 1)] * 3
        xyz = [exact_length(v) for v in tool.xyz]
        sc = []
        for k, (name, value) in enumerate(zip(("roll", "pitch", "yaw"), tool.rpy)):
            phi = exact_angle(float(value), self.machine.angle_unit)
            sc.append(self._sincos(f"_stool{k}", f"_ctool{k}", sp.sin(phi), sp.cos(phi),
                                   gens))
        return xyz, sc

    def _build_tool(self, xyz, sc) -> None:
        """:attr:`tool_t` (3 ring elements) and :attr:`tool_R` (3 rows of 3):
        ``R_t = Rz(yaw) · Ry(pitch) · Rx(roll)``, the convention of
        :func:`reconkin.frames.rpy_to_rotation`."""
        (sr, cr), (sp_, cp), (sy, cy) = [(self._ring(s), self._ring(c)) for s, c in sc]
        R = [[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
             [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
             [-sp_, cp * sr, cp * cr]]
        self.tool_R = [[self.reduce(x) for x in row] for row in R]
        self.tool_t = [self._ring(v) for v in xyz]

    def _scalar(self, value, gens):
        """A length: exact number, or a generator when it is a symbol."""
        if isinstance(value, sp.Symbol):
            if value not in gens:
                gens.append(value)
                self.to_expr[value] = value
            return value
        return value

    def _angle(self, sname, cname, sin, cos, gens, symbols=None) -> _Angle:
        s, c = symbols if symbols else (sp.Symbol(sname, real=True), sp.Symbol(cname, real=True))
        gens.extend((s, c))
        self.to_expr[s], self.to_expr[c] = sin, cos
        a = _Angle(s, c, sin, cos, twist=symbols is not None)
        self.angles.append(a)
        return a

    def _sincos(self, sname, cname, sin, cos, gens):
        """(sin, cos) of a fixed angle: rationals when both are, else a pair of generators
        that stands for them (an irrational value such as sin 45° is put back in the
        final expressions, not approximated)."""
        if sin.is_Rational and cos.is_Rational:
            return sin, cos
        a = self._angle(sname, cname, sin, cos, gens)
        return a.s, a.c

    def _ring(self, value):
        if isinstance(value, list):
            return sum((self._ring(v) for v in value), self.ring.zero)
        if isinstance(value, sp.Symbol):
            return self.ring(value)
        return self.ring.ground_new(QQ.convert(value)) if value else self.ring.zero

    # --- algebra ------------------------------------------------------------------
    def reduce(self, p: PolyElement) -> PolyElement:
        """Normal form of ``p`` modulo every ``s² + c² − 1``: each ``s`` at most linear."""
        if not self.pairs or not p:
            return p
        terms = dict(p)
        for si, ci in self.pairs:
            if not any(mon[si] >= 2 for mon in terms):
                continue
            out: dict = {}
            for mon, coef in terms.items():
                e = mon[si]
                if e < 2:
                    out[mon] = out.get(mon, 0) + coef
                    continue
                k, base = e // 2, list(mon)
                base[si] = e % 2
                for j in range(k + 1):   # (1 - c²)^k
                    mj = list(base)
                    mj[ci] += 2 * j
                    mj = tuple(mj)
                    out[mj] = out.get(mj, 0) + coef * math.comb(k, j) * (-1) ** j
            terms = {mon: cf for mon, cf in out.items() if cf}
        r = self.ring.from_dict(terms) if terms else self.ring.zero
        if len(r) > self.max_terms:
            raise TooLarge(f"a polynomial reached {len(r)} terms (max_terms={self.max_terms})")
        return r

    def cross(self, u, v):
        """``u × v`` of two 3-vectors of ring elements, reduced."""
        return [self.reduce(x) for x in cross(u, v)]

    @staticmethod
    def _pair(frame):
        """A 12-tuple frame as ``(R as 3 rows, p as a list)``."""
        return [list(frame[0:3]), list(frame[4:7]), list(frame[8:11])], list(position_of(frame))

    def frames_from(self, k: int):
        """Frames ``^kT_j`` for j = k..n as (R, p), in frame k's coordinates (the chain
        of eq. 1, :func:`reconkin.kinematics.chain`)."""
        return [self._pair(T) for T in chain(self.link_values[k:], self.algebra)]

    def frames_in_1(self):
        """Frames ``^1T_j`` for j = 0..n (index j), in frame 1's coordinates.

        Frame 1's coordinates remove joint 1's variable from every column of the
        Jacobian (its axis z_0 is fixed in frame 1), which keeps the polynomials small;
        a rotation of all columns keeps det J and det(JᵀJ).
        """
        start = inverse(link_transform(self.link_values[0], self.algebra), self.algebra)
        return [self._pair(start)] + self.frames_from(1)

    def tool_frame(self, frames):
        """``(R, p)`` of the tool frame from ``frames[n] = (R_n, p_n)`` (any common
        coordinates): ``R = R_n · R_t``, ``p = p_n + R_n · t`` (the tool point)."""
        Rn, pn = frames[self.machine.n]
        R = [[self.reduce(sum((Rn[r][k] * self.tool_R[k][c] for k in range(3)),
                              self.ring.zero)) for c in range(3)] for r in range(3)]
        p = [self.reduce(pn[r] + sum((Rn[r][k] * self.tool_t[k] for k in range(3)),
                                     self.ring.zero)) for r in range(3)]
        return R, p

    def jacobian_columns(self, frames, point, joints):
        """Columns (linear 3, angular 3) at ``point`` for the 1-based ``joints``,
        with ``frames[j] = (R, p)`` of frame j (paper eq. 14–15,
        :func:`reconkin.kinematics.vector_columns`)."""
        selected = [tuple(R[0]) + (p[0],) + tuple(R[1]) + (p[1],) + tuple(R[2]) + (p[2],)
                    for R, p in (frames[i - 1] for i in joints)]
        weights = [self.machine.joints[i - 1].kind.weights for i in joints]
        cols = vector_columns(selected, weights, self.algebra, point=tuple(point))
        return [(list(c[:3]), list(c[3:])) for c in cols]

    def det(self, M) -> PolyElement:
        """Determinant of a square matrix of ring elements (list of rows), reduced.

        Division-free expansion over row subsets (Laplace along one column at a time,
        each minor of the leading columns computed once: ``k·C(n, k)`` products).
        """
        n = len(M)
        prev = {0: self.ring.one}
        for k in range(n):
            cur: dict[int, PolyElement] = {}
            for mask, minor in prev.items():
                for r in range(n):
                    if mask >> r & 1 or not M[r][k]:
                        continue
                    new = mask | (1 << r)
                    pos = bin(new & ((1 << r) - 1)).count("1")
                    term = M[r][k] * minor
                    if len(term) > self.max_terms:
                        raise TooLarge(f"a product reached {len(term)} terms "
                                       f"(max_terms={self.max_terms})")
                    cur[new] = cur.get(new, self.ring.zero) + (term if (pos + k) % 2 == 0
                                                               else -term)
            prev = {mask: self.reduce(v) for mask, v in cur.items() if v}
            prev = {mask: v for mask, v in prev.items() if v}
            if not prev:
                return self.ring.zero
        return prev.get((1 << n) - 1, self.ring.zero)

    def as_expr(self, p: PolyElement) -> sp.Expr:
        """``p`` with every generator replaced by what it stands for (sin, cos, length)."""
        expr = p.as_expr()
        return expr.xreplace({g: self.to_expr[g] for g in expr.free_symbols
                              if g in self.to_expr})
