"""Values for the symbols of a structure: exact table values, random instances and poses.

- :func:`table_values`: the machine's own DH table as exact substitutions for the
  geometry symbols (θ, d, a and the twist's sine and cosine ``Ks``/``Kc``, paper
  eq. 4–5), to fix part of a symbolic structure;
- ``_instances``: numeric machines standing for a (possibly symbolic) structure, the
  symbols left given random values, on which the symbolic results are checked;
- ``_random_q``: random poses of an instance (angles in ``[-π, π]``, translations
  scaled by its characteristic length);
- ``_Evaluator``: numeric evaluation of an expression in q1..qn and the geometry
  symbols, at many poses at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np
import sympy as sp

from ..errors import MachineError
from ..model import Joint, Machine
from ..transforms import exact_row, geometry_symbols, joint_symbols
from .polys import GEOMETRY_KINDS, PolyChain

__all__ = ["table_values"]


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
        values = exact_row(j)
        for k in kinds:
            out[f"{k}{i}"] = values[k]
    return out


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
