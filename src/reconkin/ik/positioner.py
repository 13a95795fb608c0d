"""Joints 1–3 of the closed form: the elimination that places a point.

With ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`` (eq. 1) the point is ``p = A₁ A₂ A₃ c``.
Write ``w(q₃)`` for the point in frame 1 before joint 2 (``Tx(a₂)Rx(α₂) Rz(θ₃) (c₃ +
d₃ z)``, affine in cos θ₃, sin θ₃ or in d₃), ``g = Rz(θ₂)(w + d₂ z)`` and ``v =
Tx(a₁)Rx(α₁) g``. Joint 1 leaves two quantities unchanged: ``p_z`` and ``|p|²`` (R:
``p = Rz(θ₁)(v + d₁ z)``) or ``p_x, p_y`` in its frame (T). Joint 2, R: ``g_x² + g_y²
= w_x² + w_y²``; T: ``g_x, g_y`` known and ``g_z`` linear in d₂. Those give two
equations that are linear in (g_x, g_y) or in g_z; eliminating them leaves one
equation ``f(q₃) = 0``, a trigonometric polynomial of degree ≤ 2 (joint 3 R) or a
polynomial of degree ≤ 4 (joint 3 T) — Pieper's quartic when both are R. Its real
roots give joint 3 (:func:`~reconkin.ik.subproblems.trig_roots`,
:func:`~reconkin.ik.subproblems.poly_roots`), each root one or two values of joint 2
(a square root when the elimination is degenerate, e.g. a₁ = 0: the shoulder's two
sides), then joint 1 by ``atan2`` (R) or directly (T).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .subproblems import poly_degree, poly_roots, trig_degree, trig_roots

__all__ = ["Positioner", "positioner", "ZERO", "SQRT_TOL"]

#: A table length is 0 when |x| ≤ this × L; a twist's sine or cosine when ≤ this.
ZERO = 1e-12
#: The square root of x is real when x ≥ −this × the scale of the terms.
SQRT_TOL = 1e-9


@dataclass(frozen=True)
class Positioner:
    """Joints 1–3 placing the point ``c`` of frame 3 (module docstring).

    ``rows`` are the three DH rows, ``c3`` is ``Tx(a₃)Rx(α₃) c`` (the point before
    joint 3's screw), ``case`` the types of joints 1–2 (``"RR"``, ``"RT"``, ``"TR"``,
    ``"TT"``) and ``sub`` which elimination applies (``"full"``, or the degenerate
    one: ``"a0"`` a₁ = 0, ``"s0"`` sin α₁ = 0, ``"c0"`` cos α₁ = 0); ``span`` is
    the range over which the samples of joint 3 are spread when it is a free T
    joint; ``degree`` is the degree of ``f`` in q₃ (a trigonometric polynomial when
    joint 3 is R), found once from the machine (0: joint 3 is free).
    """

    rows: tuple
    c3: tuple
    case: str
    sub: str
    L: float
    span: tuple = (-1.0, 1.0)
    degree: int = 2

    # --- the point w(q3) -----------------------------------------------------
    def _w(self, q3: np.ndarray):
        r2, r3 = self.rows[1], self.rows[2]
        th = r3.theta + q3 if r3.rot else r3.theta
        d = r3.d if r3.rot else r3.d + q3
        c, s = np.cos(th), np.sin(th)
        cx, cy, cz = self.c3
        hx, hy, hz = np.broadcast_arrays(c * cx - s * cy, s * cx + c * cy, cz + d + 0 * q3)
        return r2.a + hx, r2.ca * hy - r2.sa * hz, r2.sa * hy + r2.ca * hz

    def _pose(self, p: np.ndarray) -> dict:
        r1 = self.rows[0]
        if self.case[0] == "R":
            pz = p[:, 2:3]
            K = (p * p).sum(1, keepdims=True) - 2 * r1.d * pz + r1.d ** 2 - r1.a ** 2
            return {"p": p, "pz": pz, "K": K}
        c, s = math.cos(r1.theta), math.sin(r1.theta)
        x, y = c * p[:, 0:1] + s * p[:, 1:2], -s * p[:, 0:1] + c * p[:, 1:2]
        return {"px": x, "py": y, "pz": p[:, 2:3]}

    def _g_xy(self, wx, wy):
        r2 = self.rows[1]
        c, s = math.cos(r2.theta), math.sin(r2.theta)
        return c * wx - s * wy, s * wx + c * wy

    # --- f(q3) and what follows from a root -----------------------------------
    def _terms(self, q3, P):
        """The quantities of the two equations at ``q3`` (module docstring)."""
        r1, r2 = self.rows[0], self.rows[1]
        wx, wy, wz = self._w(q3)
        t = {"wx": wx, "wy": wy, "wz": wz}
        if self.case[1] == "R":
            t["gz"] = gz = wz + r2.d
            t["rho"] = rho = wx * wx + wy * wy
        else:
            t["gx"], t["gy"] = gx, gy = self._g_xy(wx, wy)
        if self.case == "RR":
            t["beta"] = P["pz"] - r1.d - r1.ca * gz
            t["gamma"] = P["K"] - rho - gz * gz
        elif self.case == "RT":
            t["beta"] = P["pz"] - r1.d - r1.sa * gy
            t["gamma"] = P["K"] - 2 * r1.a * gx - gx * gx - gy * gy
        elif self.case == "TR":
            t["gamma"] = P["px"] - r1.a + 0 * wx
            t["beta"] = P["py"] + r1.sa * gz
        return t

    def residual(self, q3: np.ndarray, P: dict) -> np.ndarray:
        """``f(q3)`` for the targets of ``P`` (N, 1) at ``q3`` (N, M)."""
        r1 = self.rows[0]
        t = self._terms(q3, P)
        case, sub = self.case, self.sub
        if case == "TT":
            return r1.a + t["gx"] - P["px"]
        if sub != "full":
            return t["gamma"] if sub == "a0" else t["beta"]
        if case == "RR":
            return ((t["gamma"] / (2 * r1.a)) ** 2 + (t["beta"] / r1.sa) ** 2 - t["rho"])
        if case == "RT":
            return (t["beta"] / r1.ca) ** 2 - t["gamma"]
        return t["gamma"] ** 2 + (t["beta"] / r1.ca) ** 2 - t["rho"]

    def _g(self, q3, P):
        """``(gx, gy, gz)`` and joint 2 of each root: arrays (N, R, 2), two branches."""
        r1, r2 = self.rows[0], self.rows[1]
        t = self._terms(q3, P)
        case, sub = self.case, self.sub
        two = np.array([1.0, -1.0])

        def root(x2, scale):
            ok = x2 >= -SQRT_TOL * scale
            return np.sqrt(np.maximum(x2, 0.0))[..., None] * two, np.stack([ok, ok], -1)

        def pair(x):
            return np.broadcast_to(x[..., None], x.shape + (2,))

        ok = np.ones(q3.shape + (2,), dtype=bool)
        ok[..., 1] = False                                  # one branch unless a root
        if case[1] == "R":
            rho, gz = t["rho"], t["gz"]
            if case == "RR" and sub == "a0":
                gy = pair(t["beta"] / r1.sa)
                gx, ok = root(rho - gy[..., 0] ** 2, rho + self.L ** 2)
            elif case == "RR" and sub == "s0":
                gx = pair(t["gamma"] / (2 * r1.a))
                gy, ok = root(rho - gx[..., 0] ** 2, rho + self.L ** 2)
            elif case == "TR" and sub == "c0":
                gx = pair(t["gamma"])
                gy, ok = root(rho - t["gamma"] ** 2, rho + self.L ** 2)
            else:                                           # full: one branch
                gx = pair(t["gamma"] / (2 * r1.a) if case == "RR" else t["gamma"])
                gy = pair(t["beta"] / (r1.sa if case == "RR" else r1.ca))
            gz = pair(gz)
            th2 = (np.arctan2(gy, gx) - pair(np.arctan2(t["wy"], t["wx"])))
            q2 = th2 - r2.theta
        else:
            gx, gy = pair(t["gx"]), pair(t["gy"])
            if case == "RT" and sub == "c0":
                gz, ok = root(t["gamma"], np.abs(P["K"]) + self.L ** 2)
            elif case == "RT":
                gz = pair(t["beta"] / r1.ca)
            else:                                           # TT
                gz = pair((r1.ca * t["gy"] - P["py"]) / r1.sa)
            q2 = gz - pair(t["wz"]) - r2.d
        return gx, gy, gz, q2, ok

    def solve(self, p: np.ndarray, sample: "np.ndarray | None" = None
              ) -> tuple[np.ndarray, np.ndarray, bool]:
        """Joints 1–3 of each target point ``p`` (N, 3): ``(Q, ok, free)``, Q (N, S,
        3); ``free``: joint 3 does not move the point (f constant), its value is then
        ``sample`` (N,) (default 0) and the candidates are to be verified."""
        N = len(p)
        P = self._pose(p)

        def f(x):
            return self.residual(x, P)
        if self.rows[2].rot:
            q3, ok3, free = trig_roots(f, N, self.degree, sample, exact=True)
        else:
            lo, hi = self.span
            q3, ok3, free = poly_roots(f, N, self.degree, self.L,
                                       np.full(N, (lo + hi) / 2) if sample is None
                                       else sample, spread=hi - lo, exact=True)
        r1 = self.rows[0]
        gx, gy, gz, q2, ok = self._g(q3, P)
        vx, vy, vz = r1.a + gx, r1.ca * gy - r1.sa * gz, r1.sa * gy + r1.ca * gz
        if self.case[0] == "R":
            px, py = p[:, 0][:, None, None], p[:, 1][:, None, None]
            q1 = np.arctan2(py, px) - np.arctan2(vy, vx) - r1.theta
        else:
            q1 = P["pz"][..., None] - vz - r1.d
        q1 = np.broadcast_to(q1, q2.shape)
        q3 = np.broadcast_to(q3[..., None], q2.shape)
        Q = np.stack([q1, q2, q3], axis=-1).reshape(N, -1, 3)
        return Q, (ok & ok3[..., None]).reshape(N, -1), free



def positioner(rows, point, L, span=(-1.0, 1.0)) -> "Positioner | str":
    """The :class:`Positioner` of joints 1–3 (``rows``) placing ``point`` of frame 3,
    with the degree of its equation found from random targets at distance L, or why
    there is none (joints 1 and 2 cannot place a point in 3-D)."""
    r1, r3 = rows[0], rows[2]
    c3 = (r3.a + point[0], r3.ca * point[1] - r3.sa * point[2],
          r3.sa * point[1] + r3.ca * point[2])
    case = ("R" if r1.rot else "T") + ("R" if rows[1].rot else "T")
    zero_a = abs(r1.a) <= ZERO * L
    zero_s, zero_c = abs(r1.sa) <= ZERO, abs(r1.ca) <= ZERO
    if case == "RR":
        if zero_a and zero_s:
            return "joints 1 and 2 are R joints on one line (a1 = 0, sin alpha1 = 0)"
        sub = "a0" if zero_a else ("s0" if zero_s else "full")
    elif case == "TT":
        if zero_s:
            return "joints 1 and 2 translate along parallel lines (sin alpha1 = 0)"
        sub = "full"
    else:
        sub = "c0" if zero_c else "full"
    pos = Positioner(tuple(rows[:3]), tuple(float(x) for x in c3), case, sub, L,
                     tuple(float(x) for x in span))
    P = pos._pose(np.random.default_rng(0).normal(size=(8, 3)) * L)

    def f(x):
        return pos.residual(x, P)
    degree = trig_degree(f, 8, 2) if r3.rot else poly_degree(f, 8, 4, L)
    return dataclasses.replace(pos, degree=degree)
