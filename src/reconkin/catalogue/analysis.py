"""Analysis of one structure with symbolic geometry: the record a catalogue row holds.

For a structure and a :class:`~reconkin.catalogue.structures.GeometryTemplate`,
:func:`analyse` builds both of the paper's Jacobians symbolically from the link
transforms (eq. 1) — the vector method in the base frame (eq. 14–17) and the
Newton–Euler propagation in the end-effector frame (eq. 8–11) — and records

- ``ops_vector``, ``ops_newton_euler``: operation counts of each Jacobian after
  common-subexpression elimination (SymPy ``cse``, then
  :meth:`reconkin.symbolic.simplify.CSEForm.count_ops`: every temporary and every entry; no
  other simplification);
- ``ops_frames``, ``cheapest_frame``: the vector-method Jacobian counted the same way
  in every DH frame k = 0..n (:func:`frame_ops`, Khalil and Renaud's intermediate
  frame, computed in frame k directly), and the frame of fewest operations;
- ``generic_rank``: the rank of the ``(6, n)`` Jacobian at random geometry and joint
  values (the generic rank with probability 1), from the core's numeric Jacobian;
- ``singularity``: the report of :func:`reconkin.singularity.singular_conditions` for the
  structure with the template's symbols left symbolic (its ``to_json()``: the
  determinant's factors, each a condition with its class and joints), and
  ``classes``, the set of those classes;
- ``wall_time`` in seconds.

Both symbolic Jacobians (in their counted CSE form) are checked equal to the core's
numeric Jacobian of the same concrete machine at random points before anything is
recorded, and the generic rank is checked against the singularity report (full rank
``min(6, n)`` exactly when det J, or the Gram determinant, is not identically zero); a
mismatch raises.

Examples
--------
>>> from reconkin.catalogue import analyse, parse_code
>>> r = analyse(parse_code("R-90.R0.R90.R-90.R90.R0"))
>>> r["status"], r["generic_rank"], r["ops_vector"] > 0, r["classes"]
('ok', 6, True, ['elbow', 'geometry', 'shoulder', 'wrist'])
"""

from __future__ import annotations

import contextlib
import math
import time
import zlib
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np

from ..errors import MachineError
from ..joint_types import joint_type
if TYPE_CHECKING:  # pragma: no cover
    import sympy

    from ..symbolic.simplify import CSEForm
    from ..singularity import SingularityReport
from .structures import (DEFAULT_TEMPLATE, GeometryTemplate, Structure, family_of,
                         structure_machine, template_links)

__all__ = ["analyse", "jacobians", "cse_ops", "frame_ops", "generic_rank", "random_values",
           "model_of", "singular_conditions", "template_substitutions", "sympy_random_state",
           "RECORD_FIELDS"]

#: Keys of the record :func:`analyse` returns (the catalogue's columns, see store.py).
RECORD_FIELDS = ("code", "model", "n", "types", "twists", "family", "status",
                 "generic_rank", "ops_vector", "ops_newton_euler", "ops_frames",
                 "cheapest_frame", "singularity", "classes", "message", "wall_time")


def model_of(structure: Structure) -> str:
    """``"cnc-r"`` for a CNC-R GKM configuration, ``"chain"`` for a general chain."""
    from .. import gkm
    return "cnc-r" if isinstance(structure, gkm.Configuration) else "chain"


def jacobians(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE
              ) -> tuple["sympy.Matrix", "sympy.Matrix"]:
    """Both symbolic Jacobians of a structure under ``template``, unsimplified.

    Returns
    -------
    (sympy.Matrix, sympy.Matrix)
        The vector-method Jacobian in the base frame (eq. 14–17) and the
        Newton–Euler Jacobian in the end-effector frame (eq. 8–11), each of shape
        ``(6, n)``, rows ``(v, ω)`` of the last frame's origin, in q1..qn and the
        template's symbols.
    """
    from ..jacobian.newton_euler import symbolic_newton_euler_jacobian
    from ..jacobian.vector import symbolic_vector_jacobian
    from ..transforms import symbolic_chain
    links = template_links(structure, template)
    machine = structure_machine(structure)          # joint types for the core's methods
    frames = symbolic_chain(machine, links=links)
    return (symbolic_vector_jacobian(machine, frames=frames),
            symbolic_newton_euler_jacobian(machine, links=links))


def cse_ops(J: "sympy.Matrix") -> tuple[int, "CSEForm"]:
    """Operation count of a SymPy matrix after common-subexpression elimination.

    Returns
    -------
    (int, reconkin.symbolic.simplify.CSEForm)
        The count (:meth:`CSEForm.count_ops <reconkin.symbolic.simplify.CSEForm.count_ops>`: every
        temporary and every entry) and the counted form itself, so it can be checked.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> cse_ops(sp.Matrix([[sp.sin(x) + 1, sp.sin(x) * 2]]))[0]
    3
    """
    import sympy as sp
    from ..symbolic.simplify import CSEForm
    temps, (reduced,) = sp.cse(J, order="none")    # same count as "canonical", faster
    form = CSEForm(tuple(temps), tuple(reduced), (J.rows, J.cols))
    return form.count_ops(), form


def frame_ops(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE,
              base: int | None = None) -> list[int]:
    """Operations of the vector-method Jacobian expressed in each DH frame k = 0..n.

    Khalil and Renaud's intermediate frame: the frames of the chain seen from frame k
    (:func:`reconkin.kinematics.chain_from`), then the columns of eq. 14–17, each
    Jacobian counted as :func:`cse_ops` counts the base-frame one.

    Parameters
    ----------
    structure : Structure
    template : GeometryTemplate
    base : int, optional
        The base frame's count when the caller has it already (``ops_vector``, from
        :func:`jacobians` and :func:`cse_ops`): frame 0 is then not derived again.

    Returns
    -------
    list of int, length n + 1
        The count in frame k at index k (frame 0 is the base frame's, ``ops_vector``).

    Examples
    --------
    >>> from reconkin.catalogue import parse_code
    >>> ops = frame_ops(parse_code("R-90.R0.R90.R-90.R90.R0"))
    >>> len(ops), ops.index(min(ops)) not in (0, 6)
    (7, True)
    """
    import sympy as sp
    from ..algebra import sympy_algebra
    from ..kinematics import jacobian_columns
    from ..transforms import joint_weights
    links = template_links(structure, template)
    weights = joint_weights(structure_machine(structure))
    out = [] if base is None else [base]
    for k in range(len(out), len(links) + 1):
        cols, _ = jacobian_columns(links, weights, sympy_algebra(), "vector", frame=k)
        out.append(cse_ops(sp.Matrix(cols).T)[0])
    return out


def random_values(structure: Structure, template: GeometryTemplate, rng: np.random.Generator
                  ) -> tuple[dict[str, float], np.ndarray]:
    """Random DH values for the template's symbols and random joint values.

    Lengths and T-joint variables in ±[0.5, 2] (unit-free), angles uniform in (−π, π].

    Returns
    -------
    (dict, ndarray of shape (n,))
        Values by symbol name, and q.
    """
    from .structures import template_symbols
    import sympy as sp
    values = {}
    for row in template_symbols(structure, template):
        for key, sym in row.items():
            if isinstance(sym, sp.Symbol):
                values[sym.name] = (float(rng.uniform(-math.pi, math.pi)) if key == "theta"
                                    else float(rng.choice((-1, 1)) * rng.uniform(0.5, 2)))
    q = np.array([rng.uniform(*joint_type(k).sampling_range(1.0)) if joint_type(k).is_rotational
                  else rng.choice((-1, 1)) * rng.uniform(0.5, 2) for k in structure.types])
    return values, q


def generic_rank(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE, *,
                 samples: int = 3, rtol: float = 1e-9, seed: int | None = None) -> int:
    """The generic rank of a structure's ``(6, n)`` Jacobian.

    The largest numeric rank at ``samples`` random points (random geometry of the
    template and random q); a random point attains the generic rank with probability 1.

    Parameters
    ----------
    structure, template
    samples : int
        Number of random points (default 3).
    rtol : float
        A singular value counts if it exceeds ``rtol`` times the largest (default 1e-9).
    seed : int, optional
        Seed of the random points; default derived from the code (reproducible).

    Examples
    --------
    >>> from reconkin.catalogue import TEMPLATES, parse_code
    >>> generic_rank(parse_code("T90.T90.T0.R-90.R90.R0"))
    6
    >>> generic_rank(parse_code("T0.T0", model="chain"), TEMPLATES["general"])
    1
    """
    rng = np.random.default_rng(zlib.crc32(structure.code.encode()) if seed is None else seed)
    best = 0
    for _ in range(samples):
        values, q = random_values(structure, template, rng)
        J = structure_machine(structure, values).jacobian(q)
        s = np.linalg.svd(J, compute_uv=False)
        best = max(best, int(np.sum(s > rtol * max(s[0], 1e-300))))
    return best


def _check_against_core(structure: Structure, template: GeometryTemplate, forms,
                        rng: np.random.Generator, rtol: float, points: int = 2) -> None:
    """Raise unless each counted CSE form equals the core's numeric Jacobian at random points.

    ``forms`` are the vector-method (base frame) and Newton–Euler (end-effector frame)
    :class:`~reconkin.symbolic.simplify.CSEForm`; the reference is
    :meth:`reconkin.Machine.jacobian` of the concrete machine at each point.
    """
    import sympy as sp
    from ..transforms import joint_symbols
    qs = joint_symbols(len(structure.types))
    for _ in range(points):
        values, q = random_values(structure, template, rng)
        machine = structure_machine(structure, values)
        env = {sp.Symbol(k, real=True): np.array([v]) for k, v in values.items()}
        env.update({sym: np.array([float(v)]) for sym, v in zip(qs, q)})
        for form, (method, frame) in zip(forms, (("vector", "base"),
                                                 ("newton-euler", "end-effector"))):
            got = np.array(form.evaluate(env))[:, 0].reshape(form.shape)
            ref = machine.jacobian(q, method=method, frame=frame)
            scale = max(1.0, float(np.abs(ref).max()))
            if not np.allclose(got, ref, rtol=0, atol=rtol * scale):
                raise MachineError(f"{structure.code}: symbolic {method} Jacobian differs "
                                   f"from the numeric one by {np.abs(got - ref).max():.3g}")


def template_substitutions(structure: Structure, template: GeometryTemplate
                           = DEFAULT_TEMPLATE) -> dict[str, Any]:
    """The values :func:`reconkin.singularity.singular_conditions` fixes for a structure.

    Its twists (``Ks{i}``, ``Kc{i}``, exact, paper eq. 4–5), and every DH value the
    template does not keep as a symbol (:func:`~.structures.template_symbols`): 0.

    Examples
    --------
    >>> from reconkin.catalogue import parse_code
    >>> subs = template_substitutions(parse_code("T90.T90.T0.R-90.R90.R0"))
    >>> subs["Ks1"], subs["Kc3"], subs["d1"], subs["a4"], "theta1" in subs, "d4" in subs
    (1, 1, 0, 0, False, False)
    """
    import sympy as sp
    from .. import gkm
    from .structures import template_symbols
    subs: dict[str, Any] = {}
    for i, (twist, row) in enumerate(zip(structure.twists,
                                         template_symbols(structure, template)), start=1):
        subs[f"Ks{i}"], subs[f"Kc{i}"] = gkm.control_values(twist)
        for key, value in row.items():
            if not isinstance(value, sp.Symbol):
                subs[f"{key}{i}"] = 0
    return subs


def singular_conditions(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE,
                        **kwargs: Any) -> "SingularityReport":
    """The singularity report of a structure under ``template``.

    :func:`reconkin.singularity.singular_conditions` with ``geometry="symbolic"`` and
    :func:`template_substitutions`; ``kwargs`` go to it (e.g. ``max_terms``).

    Returns
    -------
    reconkin.singularity.SingularityReport
    """
    from ..singularity import singular_conditions as machine_conditions
    return machine_conditions(structure_machine(structure), geometry="symbolic",
                              substitutions=template_substitutions(structure, template), **kwargs)


def analyse(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE, *,
            rank_samples: int = 3, rank_rtol: float = 1e-9, check_rtol: float = 1e-9,
            max_terms: int = 10000) -> dict[str, Any]:
    """Analyse one structure with symbolic geometry; the record of its catalogue row.

    Parameters
    ----------
    structure : gkm.Configuration or Chain
    template : GeometryTemplate
        Which DH values are symbols (default: all of Table 1 but a4 = a5 = d5 = 0).
    rank_samples, rank_rtol
        See :func:`generic_rank`.
    check_rtol : float
        Tolerance of the check of the symbolic Jacobians against the numeric ones,
        relative to the largest entry (default 1e-9).
    max_terms : int
        Passed to :func:`reconkin.singularity.singular_conditions` (default 10000): past this
        polynomial size the report is stored with ``complete`` false.

    Returns
    -------
    dict
        Keys :data:`RECORD_FIELDS`; ``status`` is ``"ok"``.

    Raises
    ------
    MachineError
        A cross-check failed (a bug; the sweep stores the structure as ``error``).
    """
    with sympy_random_state(zlib.crc32(structure.code.encode())):
        return _analyse(structure, template, rank_samples, rank_rtol, check_rtol, max_terms)


@contextlib.contextmanager
def sympy_random_state(seed: int) -> Iterator[None]:
    """Run with SymPy's random generator seeded by ``seed``; restore its state after.

    SymPy's multivariate factorisation (Wang's EEZ algorithm, used by the singular
    conditions) draws its evaluation points from the process-wide generator
    ``sympy.core.random.rng``, seeded from the operating system at import. How long a
    factorisation takes depends on those draws — for some structures by a factor of
    a hundred or more — so without a seed a structure's time depended on everything
    the process had factorised before it: a structure that takes a second alone
    could pass the time limit in a long-lived worker. Seeded per structure, its
    analysis draws the same numbers, and takes the same time, in any process.

    Examples
    --------
    >>> import sympy.core.random as sr
    >>> with sympy_random_state(7):
    ...     a = sr.randint(0, 10**9)
    >>> with sympy_random_state(7):
    ...     b = sr.randint(0, 10**9)
    >>> a == b
    True
    """
    from sympy.core import random as sympy_random
    rngs = [sympy_random.rng, sympy_random._assumptions_rng]
    states = [r.getstate() for r in rngs]
    try:
        for r in rngs:
            r.seed(seed)
        yield
    finally:
        for r, state in zip(rngs, states):
            r.setstate(state)


def _analyse(structure: Structure, template: GeometryTemplate, rank_samples: int,
             rank_rtol: float, check_rtol: float, max_terms: int) -> dict[str, Any]:
    start = time.perf_counter()
    rng = np.random.default_rng(zlib.crc32(structure.code.encode()))
    Jv, Jn = jacobians(structure, template)
    ops_v, form_v = cse_ops(Jv)
    ops_n, form_n = cse_ops(Jn)
    ops_frames = frame_ops(structure, template, base=ops_v)
    _check_against_core(structure, template, (form_v, form_n), rng, check_rtol)
    rank = generic_rank(structure, template, samples=rank_samples, rtol=rank_rtol,
                        seed=int(rng.integers(2**32)))
    report = singular_conditions(structure, template, max_terms=max_terms)
    full = rank == min(6, len(structure.types))
    if report.complete and report.singular_everywhere == full:
        raise MachineError(f"{structure.code}: generic rank {rank} but the singularity "
                           f"report says singular everywhere: {report.singular_everywhere}")
    return {"code": structure.code, "model": model_of(structure), "n": len(structure.types),
            "types": structure.types, "twists": list(structure.twists),
            "family": family_of(structure), "status": "ok", "generic_rank": rank,
            "ops_vector": ops_v, "ops_newton_euler": ops_n, "ops_frames": ops_frames,
            "cheapest_frame": ops_frames.index(min(ops_frames)),
            "singularity": report.to_json(),
            "classes": sorted({c.cls for c in report.factors}), "message": None,
            "wall_time": time.perf_counter() - start}
