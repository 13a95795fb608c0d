"""Factoring the polynomials of :mod:`reconkin.singularity.polys` over the rationals,
through the half angles of their angle pairs.

:class:`HalfAngleFactorizer` writes a polynomial in the pairs ``(s, c) = (sin φ,
cos φ)`` of a :class:`~reconkin.singularity.polys.PolyChain` as a polynomial in the
sines and cosines of the half angles, factors it over the rationals, and turns each
factor back into a polynomial in ``(s, c)``.
"""

from __future__ import annotations

import sympy as sp
from sympy import QQ
from sympy.polys.rings import PolyElement, PolyRing

from .polys import PolyChain, TooLarge

__all__ = ["HalfAngleFactorizer"]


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
