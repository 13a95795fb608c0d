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
from ..kinematics import chain, cross, inverse, link_transform, position_of, vector_columns
from ..model import MachineModel as Machine
from ..transforms import (exact_angle, exact_length, exact_row, geometry_symbols,
                          joint_symbols)

__all__ = ["PolyChain", "HalfAngleFactorizer", "TooLarge", "parse_substitutions", "GEOMETRY_KINDS"]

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


# --- factorisation through half angles ------------------------------------------------

def _parity(mono_degrees: dict[int, int]) -> tuple[int, ...]:
    return tuple(sorted(i for i, d in mono_degrees.items() if d % 2))


class HalfAngleFactorizer:
    """Factor trigonometric polynomials of a :class:`PolyChain` into irreducibles.

    The quotient ring ``Q[s, c]/(s² + c² − 1)`` is not a unique-factorisation domain
    (``s·s = (1 − c)(1 + c)``), so factoring the normal form directly can miss factors.
    With half angles ``S = sin(φ/2)``, ``C = cos(φ/2)``: ``s = 2SC``, ``c = C² − S²``,
    ``1 = S² + C²``, a trigonometric polynomial of degree k in φ is one homogeneous
    polynomial of degree 2k in ``(S, C)`` (the two spaces have the same dimension,
    2k + 1), and polynomials over Q do factor uniquely. Factors of odd degree in some
    pair (half-angle factors such as ``S`` and ``C`` of ``sin φ = 2SC``) are multiplied
    back in pairs of the same parity (preferring the smallest product), then every
    factor is turned back into a polynomial in ``(s, c)``.
    """

    def __init__(self, pc: PolyChain):
        self.pc = pc
        old = pc.gens
        # symbolic twists (Ks_i, Kc_i) stay as they are: free generators here, reduced
        # with Ks² + Kc² = 1 by PolyChain.reduce (half angles of them only cost time)
        self.pairs = [p for p in pc.pairs if p not in pc.twist_pairs]
        pair_of = {}
        for k, (si, ci) in enumerate(self.pairs):
            pair_of[si], pair_of[ci] = (k, "s"), (k, "c")
        gens, self.index = [], {}
        for k in range(len(self.pairs)):
            gens += [sp.Symbol(f"_S{k}"), sp.Symbol(f"_C{k}")]
        self.other = [i for i in range(len(old)) if i not in pair_of]
        gens += [old[i] for i in self.other]
        self.H = PolyRing(gens, QQ) if gens else pc.ring
        self.pair_of = pair_of
        npair = len(self.pairs)
        self.npair = npair
        H = self.H
        self.S = [H.gens[2 * k] for k in range(npair)]
        self.C = [H.gens[2 * k + 1] for k in range(npair)]
        R = pc.ring
        half = R.domain.convert(sp.Rational(1, 2))
        # S², C², SC in the (s, c) ring
        self.back = [((R.one - R.gens[ci]) * half, (R.one + R.gens[ci]) * half,
                      R.gens[si] * half) for si, ci in self.pairs]

    def to_half(self, p: PolyElement) -> PolyElement:
        """The homogeneous half-angle form of normal form ``p`` (degree 2·k_i in pair i)."""
        H = self.H
        k = [0] * self.npair
        for mon in p.monoms():
            for j, (si, ci) in enumerate(self.pairs):
                k[j] = max(k[j], mon[si] + mon[ci])
        s_img = [2 * self.S[j] * self.C[j] for j in range(self.npair)]
        c_img = [self.C[j] ** 2 - self.S[j] ** 2 for j in range(self.npair)]
        one = [self.S[j] ** 2 + self.C[j] ** 2 for j in range(self.npair)]
        out = H.zero
        for mon, coef in p.items():
            term = H.ground_new(coef)
            for j, (si, ci) in enumerate(self.pairs):
                es, ec = mon[si], mon[ci]
                term *= s_img[j] ** es * c_img[j] ** ec * one[j] ** (k[j] - es - ec)
            for pos, i in enumerate(self.other):
                if mon[i]:
                    term *= H.gens[2 * self.npair + pos] ** mon[i]
            out += term
        return out

    def from_half(self, h: PolyElement) -> PolyElement:
        """A half-angle polynomial of even degree in every pair, back in ``(s, c)``."""
        pc, R = self.pc, self.pc.ring
        out = R.zero
        for mon, coef in h.items():
            term = R.ground_new(coef)
            for j in range(self.npair):
                a, b = mon[2 * j], mon[2 * j + 1]
                S2, C2, SC = self.back[j]
                if a % 2:
                    term *= SC * S2 ** ((a - 1) // 2) * C2 ** ((b - 1) // 2)
                else:
                    term *= S2 ** (a // 2) * C2 ** (b // 2)
            for pos, i in enumerate(self.other):
                e = mon[2 * self.npair + pos]
                if e:
                    term *= R.gens[i] ** e
            out += term
        return pc.reduce(out)

    def degrees(self, h: PolyElement) -> dict[int, int]:
        """Degree of homogeneous ``h`` in each pair."""
        out = {}
        if not h:
            return out
        mon = next(iter(h.monoms()))
        for j in range(self.npair):
            out[j] = mon[2 * j] + mon[2 * j + 1]
        return out

    def factor(self, p: PolyElement):
        """``(constant, [(f, k)])`` with ``p = constant · Π f^k`` as functions, each f an
        irreducible trigonometric polynomial in normal form (s, c)."""
        if not self.npair:
            coeff, fl = p.factor_list()
            return self.pc.ring.domain.to_sympy(coeff), [(f, int(k)) for f, k in fl]
        return self.factor_half(self.to_half(p))

    def gcd(self, polys: list[PolyElement]) -> PolyElement:
        """Greatest common divisor of normal forms, in the half-angle ring (a UFD)."""
        g = None
        for p in polys:
            if not p:
                continue
            h = self.to_half(p) if self.npair else p
            g = h if g is None else g.gcd(h)
            if g.is_ground:
                break
        return g if g is not None else self.H.zero

    def factor_half(self, h: PolyElement):
        """Factor a half-angle polynomial; see :meth:`factor`. A group of half-angle
        factors that stays odd in some pair (possible for a gcd) is squared: same zeros."""
        pc = self.pc
        if len(h) > pc.max_terms:
            raise TooLarge(f"the half-angle form has {len(h)} terms "
                           f"(max_terms={pc.max_terms})")
        coeff, fl = h.factor_list()
        constant = self.H.domain.to_sympy(coeff)
        even, odd = [], []
        for f, k in fl:
            deg = self.degrees(f)
            if sum(deg.values()) == 2 and any(
                    f == self.S[j] ** 2 + self.C[j] ** 2 for j in deg if deg[j] == 2):
                continue                              # sin² + cos² of a half angle: 1
            if not _parity(deg):
                even.append((f, int(k)))
            else:
                odd.extend([f] * int(k))
        for group in self._pair(odd):
            g = self.H.one
            for f in group:
                g *= f
            even.append((g * g if _parity(self.degrees(g)) else g, 1))
        out: dict = {}
        for f, k in even:
            back = self.from_half(f)
            if back.is_ground:
                constant *= pc.ring.domain.to_sympy(back.LC) ** k
                continue
            c2, fl2 = back.factor_list()     # back in (s, c) a factor may split further
            constant *= pc.ring.domain.to_sympy(c2) ** k
            for g, kk in fl2:
                out[g] = out.get(g, 0) + kk * k
        return constant, list(out.items())

    def _pair(self, odd: list[PolyElement]) -> list[list[PolyElement]]:
        """Group odd-parity factors into products of even degree in every pair."""
        groups = []
        pool = list(odd)
        while pool:
            f = pool.pop(0)
            par = _parity(self.degrees(f))
            same = [g for g in pool if _parity(self.degrees(g)) == par]
            if same:
                g = min(same, key=lambda g: len(self.from_half(f * g)))
                pool.remove(g)
                groups.append([f, g])
            else:
                groups.append([f])
        # merge leftovers (no partner of the same parity) into one even product
        single = [g for g in groups if len(g) == 1]
        groups = [g for g in groups if len(g) == 2]
        if single:
            groups.append([f for g in single for f in g])
        return groups
