"""Symbolic singular conditions of a machine: det J factored, each factor classified.

The paper (Filiposka, Djuric, ElMaraghy 2014) ends: "The next step is to find singular
conditions for this complex model". :func:`singular_conditions` takes that step for
any machine; this module holds only the order of its steps, each step lives in its
own module.

Method
------
1. The Jacobian (paper eq. 14–17, rows ``(v, ω)``) is built as polynomials in the sines
   and cosines of the angles (:mod:`reconkin.singularity.polys`), in frame-1
   coordinates (the frame change of eq. 21). A rotation ``diag(R, R)`` of all columns
   and a change of the reference point, ``v_c = v_p + ω × (c − p)`` (a unimodular
   block-triangular factor), both keep det J.
2. Its determinant (:mod:`~reconkin.singularity.determinants`): ``"wrist-decoupled"``
   (n = 6, joints 4–6 rotational, axes 4–6 meeting in one point, checked as an exact
   polynomial identity): ``det J = det J11 · det J22`` at the wrist centre, J11 the
   linear velocity of the centre produced by joints 1–3 and J22 the wrist axes
   ``[z3 z4 z5]``. ``"full"``: the 6×6 determinant (n = 6, otherwise). ``"gram"``
   (n ≠ 6): ``det(JᵀJ)`` for n < 6, ``det(JJᵀ)`` for n > 6, equal (Cauchy–Binet) to
   the sum of the squared maximal minors of J; it vanishes exactly where the rank
   drops below ``min(6, n)``, i.e. where every maximal minor does. The conditions
   reported are the factors of the square-free part of the greatest common divisor of
   the maximal minors (the hypersurfaces on which the rank drops); the Gram
   determinant itself is computed and factored like det J when it is small enough
   (``determinant``, e.g. ``11025000000*sin(q2)**2`` for a SCARA), else ``None`` with
   a note.
3. Determinants of polynomial matrices are expanded without division and reduced with
   ``sin² + cos² = 1`` after every product; the result is factored over the rationals,
   each factor put back in trigonometric form, simplified when short and shown
   primitive (:mod:`~reconkin.singularity.factoring`).
4. Checks (:mod:`~reconkin.singularity.checks`; the first two can be skipped with
   ``check=False``, for timing only): every simplified factor equals its polynomial at
   random points; the product of the factors equals the numeric ``det J`` (or Gram
   determinant) of the core Jacobian :meth:`reconkin.Machine.jacobian` at random
   poses; points on each condition are found numerically
   (:mod:`~reconkin.singularity.roots`) and the Jacobian is verified rank-deficient
   there. A failure raises :class:`~reconkin.singularity.report.CheckError`.
5. Each condition is classified (wrist, elbow, shoulder, translational, geometry,
   other: :mod:`~reconkin.singularity.classification`) at the points found on it; a
   factor on which no point is found and that is proved never to vanish
   (:mod:`~reconkin.singularity.signs`) is reported as nonvanishing, not as a
   condition.

Tasks
-----
``task="position"`` or ``"tool-axis"`` analyses the task's rows of the tool point's
Jacobian (:mod:`reconkin.tasks`; the 3 rows of v, or v and the tool axis' rate along
the tool's x and y axes), built exactly with the ``[tool]`` placement
(:meth:`~reconkin.singularity.polys.PolyChain.tool_frame`); ``"full"`` when it is
square, ``"gram"`` otherwise; the checks use ``m.jacobian(q, task=...)``. A condition
where the tool axis can no longer be turned in two directions is classed
``"tool-axis"``.

Numbers are exact internally; they print (:func:`reconkin.transforms.format_expr`) as
the decimals they came from: a length 431.8, held as ``2159/5``, shows as ``431.8``.

Symbolic geometry
-----------------
``geometry="symbolic"`` makes every θ, d, a and the twist's sine and cosine of the
table a symbol (``theta{i}``, ``d{i}``, ``a{i}``, ``Ks{i}``, ``Kc{i}``, as in
:func:`reconkin.transforms.geometry_symbols`); ``substitutions`` fixes any of them to
numbers, so a partially symbolic structure is one call::

    subs = {**table_values(m, ("theta", "Ks", "Kc")), "a4": 0, "a5": 0, "d5": 0}
    singular_conditions(m, geometry="symbolic", substitutions=subs)

keeps the twists and offsets of ``m``, fixes a spherical wrist and leaves the other
lengths symbolic (:func:`~reconkin.singularity.values.table_values`). Conditions then
read in those symbols; the checks use random values for the symbols left. A symbolic
twist (``Ks_i``, ``Kc_i`` not substituted) is reduced with ``Ks_i² + Kc_i² = 1`` in
the ring (``Ks_i`` at most linear) and kept out of the half-angle factorisation
(:class:`~reconkin.singularity.half_angles.HalfAngleFactorizer`): the PA10 with only
``a4 = a5 = d5 = 0`` fixed took about 40 s, now about 4 s.
"""

from __future__ import annotations

import time
from typing import Mapping

import numpy as np
import sympy as sp

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import check_geometry, check_singularity_method
from ..tasks import check_task, task_rows
from ..transforms import joint_symbols
from .checks import _check_product
from .classification import _classify, _everywhere_notes
from .determinants import _full, _maximal_minors, _wrist_decoupled, has_spherical_wrist
from .factoring import _factor, _gram_expression, _product
from .half_angles import HalfAngleFactorizer
from .polys import PolyChain, TooLarge, parse_substitutions
from .report import Condition, NonvanishingFactor, SingularityReport
from .signs import _nonvanishing
from .values import _Evaluator, _instances

__all__ = ["singular_conditions"]


def singular_conditions(machine: Machine, geometry: str = "numeric", *,
                        substitutions: Mapping | None = None, method: str = "auto",
                        task: str = "pose",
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
        only. Fix a twist with both ``Ks_i`` and ``Kc_i``;
        :func:`~reconkin.singularity.values.table_values` gives the machine's own
        values.
    method : {"auto", "wrist-decoupled", "full", "gram"}
        ``"auto"``: for the pose, wrist-decoupled when n = 6 and axes 4–6 meet in one
        point, full when n = 6 otherwise, gram when n ≠ 6; for the other tasks full
        when the task Jacobian is square (n = rows), else gram.
    task : {"pose", "position", "tool-axis"}
        The rows analysed (:mod:`reconkin.tasks`), at the tool point (the ``[tool]``
        placement's origin): ``"pose"`` the 6 rows ``(v, ω)``; ``"position"`` the 3
        rows of v; ``"tool-axis"`` the 5 rows of v and the rate of the tool axis along
        the tool's x and y axes (the spin about the tool axis is free). The
        ``[base]`` placement changes no condition (it rotates every row).
    max_terms : int, default 10000
        Stop (``complete=False``, a note says why) when a polynomial passes this size.
    check : bool, default True
        Check every simplified factor against its polynomial and the product against
        the numeric determinant at random poses (raise
        :class:`~reconkin.singularity.report.CheckError` on a mismatch). ``False`` skips these two checks only (for timing the algebra); the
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
        Unknown task, method or geometry, bad substitutions, ``"wrist-decoupled"``
        without a spherical wrist or for a task other than ``"pose"``, ``"full"`` for
        a task Jacobian that is not square, ``"gram"`` for one that is.
    ~reconkin.singularity.report.CheckError
        A check failed.

    Examples
    --------
    >>> import reconkin
    >>> r = singular_conditions(reconkin.load("cnc-fig1b"))
    >>> r.method, [str(c) for c in r.factors], r.constant
    ('wrist-decoupled', ['sin(q5) = 0'], -1)
    >>> r.factors[0].cls
    'wrist'
    >>> hh = reconkin.load("five-axis-head-head")
    >>> [(str(c), c.cls) for c in singular_conditions(hh, task="tool-axis").factors]
    [('sin(q5) = 0', 'tool-axis')]
    """
    start = time.perf_counter()
    check_geometry(geometry)
    task = check_task(task)
    rows = task_rows(task)
    quantity = _quantity_name(machine, method, task)
    try:
        pc = PolyChain(machine, geometry, substitutions, max_terms=max_terms)
        wrist = (task == "pose" and method in ("auto", "wrist-decoupled")
                 and has_spherical_wrist(pc))
    except TooLarge as exc:         # max_terms tiny: even a link or the wrist test
        method = method if method != "auto" else "gram" if machine.n != rows else "full"
        base = _base(machine, method, quantity, geometry,
                     parse_substitutions(machine, substitutions), task)
        return _incomplete(base, exc, start)
    method = _resolve_method(machine, method, wrist, task)
    base = _base(machine, method, quantity, geometry, pc.subs, task)
    return _analyse(machine, pc, method, base, start, np.random.default_rng(seed),
                    check=check, samples=samples, zero_points=zero_points, rtol=rtol,
                    zero_tol=zero_tol, geom_tol=geom_tol)


def _analyse(machine: Machine, pc: PolyChain, method: str, base: dict, start: float,
             rng, *, check: bool, samples: int, zero_points: int, rtol: float,
             zero_tol: float, geom_tol: float) -> SingularityReport:
    """Steps 2–5 of the module docstring for a resolved ``method``: the determinant,
    its factors, the checks, the classes and the nonvanishing factors."""
    ev = _Evaluator(machine.n, _geometry_symbols(pc))
    insts = _instances(machine, pc, 2, rng)
    task = base["task"]
    factorizer = HalfAngleFactorizer(pc)
    notes: list[str] = []
    try:
        pieces, determinant = _pieces(pc, method, factorizer, notes, ev, insts, rng,
                                      rtol, check, task)
        if any(not p for _, p in pieces):
            notes += _everywhere_notes(pieces, insts, rng, zero_tol, geom_tol, task)
            return SingularityReport(constant=sp.Integer(0), factors=(),
                                     determinant=sp.Integer(0), singular_everywhere=True,
                                     notes=tuple(notes),
                                     seconds=time.perf_counter() - start, **base)
        constant, factors = _factor(pc, factorizer, pieces, ev, insts, rng, rtol, check,
                                    half=method == "gram")
    except TooLarge as exc:
        return _incomplete(base, exc, start)
    if method == "gram":
        constant, factors = _gram_factors(factors, machine.n, notes, base["rows"])
    else:
        determinant = _product(constant, [c.expr ** c.power for c in factors])
    if check and determinant is not None:
        _check_product(determinant, ev, insts, rng, samples, rtol, task)
    factors = [_classify(c, ev, insts, pc, rng, zero_points, zero_tol, geom_tol, task)
               for c in factors]
    kept, never = _split_nonvanishing(factors, machine, notes)
    return SingularityReport(constant=constant, factors=tuple(kept),
                             determinant=determinant, singular_everywhere=False,
                             notes=tuple(notes), seconds=time.perf_counter() - start,
                             nonvanishing=tuple(never), **base)


def _quantity_name(machine: Machine, method: str, task: str = "pose") -> str:
    """The quantity factored for ``machine`` and ``task``, after refusing a method that
    does not fit."""
    n, rows = machine.n, task_rows(task)
    check_singularity_method(method)
    what = "Jacobian" if task == "pose" else f"{task} Jacobian ({rows} rows)"
    if method == "full" and n != rows:
        raise MachineError(f"method 'full' needs a square {what}: {machine.name} has "
                           f"{n} joints (use 'gram')")
    if method == "gram" and n == rows:
        raise MachineError(f"method 'gram' is for n != {rows} ({what}): {machine.name} "
                           f"has {n} joints")
    if method == "wrist-decoupled" and task != "pose":
        raise MachineError(f"method 'wrist-decoupled' is for the pose task, not {task!r}")
    return "det J" if n == rows else ("det(J^T J)" if n < rows else "det(J J^T)")


def _resolve_method(machine: Machine, method: str, wrist: bool, task: str = "pose"
                    ) -> str:
    """The method used: ``"auto"`` resolved, ``"wrist-decoupled"`` refused without a
    spherical wrist."""
    if method == "wrist-decoupled" and not wrist:
        raise MachineError(f"method 'wrist-decoupled': {machine.name} has no spherical "
                           f"wrist (axes 4-6 do not meet in one point)")
    if method == "auto":
        rows = task_rows(task)
        return "gram" if machine.n != rows else "wrist-decoupled" if wrist else "full"
    return method


def _base(machine: Machine, method: str, quantity: str, geometry: str,
          subs: Mapping, task: str = "pose") -> dict:
    """The report fields every outcome shares."""
    return dict(machine=machine.name, n=machine.n, method=method, quantity=quantity,
                geometry=geometry, substitutions={s.name: v for s, v in subs.items()},
                task=task, rows=task_rows(task))


def _incomplete(base: dict, exc: TooLarge, start: float) -> SingularityReport:
    """The report when a polynomial grew past ``max_terms``."""
    return SingularityReport(constant=sp.nan, factors=(), determinant=None,
                             singular_everywhere=False, complete=False,
                             notes=(f"{base['quantity']} not computed symbolically: {exc}",),
                             seconds=time.perf_counter() - start, **base)


def _geometry_symbols(pc: PolyChain) -> list[sp.Symbol]:
    """The geometry symbols left in the chain, by name."""
    return sorted(set().union(*[e.free_symbols for e in pc.to_expr.values()]) -
                  set(joint_symbols(pc.machine.n)), key=lambda s: s.name)


def _pieces(pc: PolyChain, method: str, factorizer, notes: list, ev, insts, rng, rtol,
            check, task="pose"):
    """``(pieces, determinant)``: the ``(block, polynomial)`` pieces to factor, and for
    ``"gram"`` the Gram determinant (``None`` otherwise, the product of the factors)."""
    if method == "wrist-decoupled":
        return _wrist_decoupled(pc), None
    if method != "gram":
        return _full(pc, task), None
    minors = _maximal_minors(pc, task)
    g = factorizer.gcd(minors)
    # only the zero set of the gcd matters: its square-free part (sin q4 rather
    # than sin q4·(1 + cos q4), the half-angle factors S·C² of the gcd)
    pieces = [("gram", g.sqf_part() if g else g)]
    return pieces, _gram_expression(pc, factorizer, minors, notes, ev, insts, rng, rtol,
                                    check)


def _gram_factors(factors: list, n: int, notes: list, rows: int = 6
                  ) -> tuple[sp.Expr, list]:
    """``(1, factors)`` of the gcd of the maximal minors (its constant tells nothing);
    a note when there are none."""
    factors = [Condition(f.expr, f.joints, f.cls, f.power, f.block) for f in factors]
    if not factors:
        notes.append(f"the maximal minors have no common factor: the rank never drops "
                     f"below {min(rows, n)} on a hypersurface (only, if at all, where "
                     f"all of them vanish together)")
    return sp.Integer(1), factors


def _split_nonvanishing(factors: list, machine: Machine, notes: list):
    """``(conditions, nonvanishing)``: a factor without a real point found goes to the
    second list when proved never to vanish; a note lists those not proved."""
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
    return kept, never
