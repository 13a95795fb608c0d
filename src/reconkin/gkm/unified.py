"""The unified CNC-R GKM Jacobian: the paper's eq. 18 and 19 over the whole family.

The joint types ``R_i, T_i`` (eq. 3) and twist controls ``K_s, K_c`` (eq. 4, 5) are
symbols; :func:`derive` calls the generic equations of :mod:`reconkin.kinematics` with
them, :func:`gkm_identities` are the family's exact identities (the reduce hook), and
:func:`unified_form` is the simplified, checked result.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from ..kinematics import METHOD_FRAME
from ..model import MachineModel as Machine
from ..options import check_frame, check_method
from .configurations import (N_JOINTS, TWIST_CHOICES, Configuration, Geometry,
                             control_values, specialise)

__all__ = [
    "GKMSymbols", "gkm_symbols", "raw_link_parameters", "derive", "gkm_identities",
    "sampler", "substitution", "unified_form", "unified_jacobian", "unified_rotation",
    "specialised_jacobian", "METHOD_FRAME",
]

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
    from ..symbolic.engines import get_engine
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
    eng : reconkin.symbolic.engines.Engine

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
    from ..algebra import symbolic_algebra
    from ..symbolic.engines import get_engine
    from ..kinematics import chain, jacobian_columns, rotation_of
    check_method(method)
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
    :func:`reconkin.symbolic.simplify.check_equal`; each point draws its own configuration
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


@lru_cache(maxsize=16)
def unified_form(method: str = "vector", engine: str = "sympy", check: bool = True,
                 rtol: float = 1e-9, frame: str | None = None):
    """The unified Jacobian simplified (:func:`reconkin.symbolic.simplify.simplify_unified`).

    Cached per arguments (the result is immutable); :func:`derive` and
    :func:`reconkin.symbolic.simplify.simplify_unified` do the work uncached.

    Parameters
    ----------
    method : {"vector", "newton-euler"}
    engine : {"sympy", "symengine"}
    check : bool, default True
        Compare with the raw derivation at random points of the family.
    rtol : float
    frame : {"base", "end-effector"}, optional
        Default: the method's own (:data:`METHOD_FRAME`). The other frame is reached
        by eq. 21 inside the straight-line program: ``⁰R_6`` of the same
        derivation is simplified with the Jacobian, and the products are formed in
        the temporaries (nothing is expanded).

    Returns
    -------
    reconkin.symbolic.simplify.CSEForm
        Shape ``(6, 6)``, rows ``(v, ω)`` of the origin of frame 6, checked against
        the raw derivation (rotated by the raw ``⁰R_6`` in the other frame) unless
        ``check`` is False.

    Examples
    --------
    >>> f = unified_form("vector")
    >>> f.shape, f.nonzero()
    ((6, 6), 33)
    """
    from ..symbolic.engines import get_engine
    from ..symbolic.simplify import simplify_unified
    check_method(method)
    frame = check_frame(METHOD_FRAME[method] if frame is None else frame)
    raw, rot = derive(method, engine)
    eng = get_engine(engine)
    other = frame != METHOD_FRAME[method]
    return simplify_unified(raw, gkm_identities(gkm_symbols(engine), eng), eng, sampler(engine),
                            check=check, rtol=rtol, rotation=rot if other else None,
                            transpose=frame == "end-effector")


def unified_rotation(simplified: bool = True) -> "Any":
    """``^0R_6`` of the family as a SymPy 3×3 Matrix (for eq. 21)."""
    import sympy as sp
    from ..symbolic.engines import get_engine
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
        eq. 21, ``J_base = diag(⁰R_6, ⁰R_6) · J_ee`` (simplified: by
        :func:`unified_form`, inside its straight-line program).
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
    from ..jacobian.frames import symbolic_base_to_ee, symbolic_ee_to_base
    check_method(method)
    frame = check_frame(METHOD_FRAME[method] if frame is None else frame)
    if simplified:
        return unified_form(method, frame=frame).matrix()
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
    from ..transforms import exact_angle, exact_length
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
    :func:`reconkin.symbolic.simplify.simplify_machine_jacobian`.

    Examples
    --------
    >>> import reconkin
    >>> from reconkin.gkm import configuration_of, geometry_of
    >>> pa10 = reconkin.load("pa10-6c")
    >>> J = specialised_jacobian(configuration_of(pa10), geometry_of(pa10))
    >>> J[:3, 5].T
    Matrix([[0, 0, 0]])
    """
    from ..symbolic.simplify import check_equal, simplify_machine_jacobian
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
    from ..symbolic.pointwise import machine_sampler
    return machine_sampler(machine)
