"""Values for the symbols of a structure: exact table values, random instances and poses.

- :func:`table_values`: the machine's own DH table as exact substitutions for the
  geometry symbols (θ, d, a and the twist's sine and cosine ``Ks``/``Kc``, paper
  eq. 4–5), to fix part of a symbolic structure;
- ``_instances``: numeric machines standing for a (possibly symbolic) structure, the
  symbols left given random values, on which the symbolic results are checked;
- ``_random_q``: random poses of an instance (angles in ``[-π, π]``, translations
  within ± twice its characteristic length), drawn by the package's one pose sampler,
  :func:`reconkin.poses.sample_poses`; ``_sampler``: the same poses with the
  instance's geometry values, for :func:`reconkin.symbolic.simplify.check_equal`;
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
from ..options import check_option, short_repr
from ..poses import sample_poses
from ..model import Joint, MachineModel as Machine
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
    if isinstance(kinds, str):
        raise MachineError(f"table_values: kinds must be a sequence of column names, "
                           f"got the string {short_repr(kinds)}")
    kinds = tuple(kinds)
    for k in kinds:
        try:
            check_option("kind", k, GEOMETRY_KINDS)
        except MachineError as exc:
            raise MachineError(f"table_values: {exc}") from None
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
                                alpha=alpha, angle_unit="rad", name=j.name))
        # the placements are in the machine's angle unit: carried over only when the
        # instance reads angles in that unit too (radians), else their rpy would change
        frames = ({"base": machine.base, "tool": machine.tool}
                  if machine.angle_unit == "rad" or not machine.has_frames
                  else {"base": _in_radians(machine.base, machine.angle_unit),
                        "tool": _in_radians(machine.tool, machine.angle_unit)})
        inst = type(machine)(machine.name, tuple(joints), machine.source,
                             machine.length_unit, "rad", **frames)
        out.append(_Instance(inst, values, _scale(inst)))
    return out


def _in_radians(placement, unit: str):
    """``placement`` with its rpy read in ``unit`` and written in radians (None stays)."""
    if placement is None:
        return None
    return type(placement)(xyz=placement.xyz, rpy=placement.rpy_rad(unit))


def _scale(m: Machine) -> float:
    """A characteristic length of ``m``: Σ|a_i| + Σ|d_i| of its rotational joints, or 1."""
    total = sum(abs(j.a) for j in m.joints) + sum(abs(j.d) for j in m.joints
                                                  if j.is_rotational)
    return total if total > 0 else 1.0


def _random_q(inst: _Instance, rng, k: int) -> np.ndarray:
    """``k`` random poses of ``inst``, shape ``(k, n)``, from ``rng``
    (:func:`reconkin.poses.sample_poses`, T joints within ± 2 · ``inst.length``)."""
    return sample_poses(inst.machine, k, rng=rng, reach=2.0 * inst.length)


def _sampler(inst: _Instance):
    """A sampler ``(n, rng) -> {symbol: ndarray (n,)}`` of
    :func:`reconkin.symbolic.simplify.check_equal`: ``q1..qn`` at :func:`_random_q` poses, the
    geometry symbols at the instance's values."""
    qs = joint_symbols(inst.machine.n)

    def sample(n: int, rng) -> dict:
        Q = _random_q(inst, rng, n)
        out = {q: Q[:, k] for k, q in enumerate(qs)}
        out.update({g: np.full(n, float(v)) for g, v in inst.values.items()})
        return out
    return sample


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
