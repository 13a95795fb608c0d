"""Many structures on one path: the default order (:func:`sort_key`), the Pareto front
(:func:`pareto_front`) and :func:`rank`, which evaluates structure codes under one
geometry in this process.

:func:`sort_key` and :func:`pareto_front` take :class:`~.evaluation.Evaluation`
objects or their :meth:`~.evaluation.Evaluation.summary` dicts (what a sweep stores,
:func:`reconkin.select.sweep`), so that both are ordered alike.

Examples
--------
>>> a = {"code": "A", "feasible": True, "reach_fraction": 1.0, "worst_condition": 8.0,
...      "travel": 2.0, "jumps": []}
>>> b = dict(a, code="B", worst_condition=4.0, travel=3.0)
>>> c = dict(a, code="C", worst_condition=9.0, travel=3.0)
>>> [e["code"] for e in sorted([a, b, c], key=sort_key)], pareto_front([a, b, c]).tolist()
(['B', 'A', 'C'], [True, True, False])
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Callable, Iterable, Sequence

import numpy as np

from ..errors import MachineError
from ..machine import Machine
from ..tasks import check_task
from .evaluation import Evaluation, evaluate

__all__ = ["sort_key", "pareto_front", "rank", "selected_codes", "geometry_length",
           "evaluate_code", "as_geometry"]


def _get(e, key: str):
    """``key`` of an Evaluation (attribute) or of its summary (dict item)."""
    return e[key] if isinstance(e, Mapping) else getattr(e, key)


def _worst(e) -> float:
    worst = _get(e, "worst_condition")
    return math.inf if worst is None or math.isnan(worst) else worst


def sort_key(e: "Evaluation | Mapping") -> tuple:
    """The default order of :func:`rank`: feasible first; then the larger reach
    fraction; then the smaller worst condition number; then the smaller joint travel;
    then fewer jumps; then the code (or name).

    ``e`` is an :class:`~.evaluation.Evaluation` or its summary dict."""
    return (not _get(e, "feasible"), -_get(e, "reach_fraction"), _worst(e),
            _get(e, "travel"), len(_get(e, "jumps")), _get(e, "code") or _get(e, "name"))


def pareto_front(evaluations: Sequence["Evaluation | Mapping"]) -> np.ndarray:
    """Which evaluations no other one dominates on (reach fraction: larger is better,
    worst condition: smaller, joint travel: smaller); a bool array.

    ``a`` dominates ``b`` when it is at least as good in all three and better in one.
    The evaluations are :class:`~.evaluation.Evaluation` objects or their summaries.
    """
    if not evaluations:
        return np.zeros(0, dtype=bool)
    V = np.array([[-_get(e, "reach_fraction"), _worst(e), _get(e, "travel")]
                  for e in evaluations], dtype=float)
    le = (V[:, None, :] <= V[None, :, :]).all(axis=2)       # [a, b]: a no worse than b
    lt = (V[:, None, :] < V[None, :, :]).any(axis=2)
    dominated = (le & lt).any(axis=0)
    return ~dominated


def as_geometry(geometry):
    """A :class:`~reconkin.gkm.GKMGeometry` from itself, a path or a shipped name."""
    from ..gkm import GKMGeometry, load_geometry
    if isinstance(geometry, GKMGeometry):
        return geometry
    if not isinstance(geometry, (str, os.PathLike)):
        raise MachineError(f"geometry must be a GKMGeometry or a geometry file, got "
                           f"{type(geometry).__name__}")
    return load_geometry(geometry)


def selected_codes(codes: Iterable[str] | None, types=None, family: str | None = None
                   ) -> list[str]:
    """The structure codes to evaluate: ``codes`` (default every structure of the GKM),
    kept if they match ``types`` and ``family``, in enumeration order of ``codes``."""
    from ..catalogue.structures import structures
    from ..gkm import Configuration
    if codes is None:
        return [s.code for s in structures(types=types, family=family)]
    if isinstance(codes, str):
        codes = [codes]
    out = [Configuration.from_code(c).code for c in codes]
    if types is not None or family is not None:
        keep = {s.code for s in structures(types=types, family=family)}
        out = [c for c in out if c in keep]
    return list(dict.fromkeys(out))


def geometry_length(geometry) -> float:
    """The length scale of a geometry, the same for every structure: Σ|a_i| + Σ|d_i|
    (1 when they are all 0). T-joint travel is counted in units of it, and the default
    ``jump_length`` is 0.1 × it."""
    g = geometry.geometry
    return float(sum(abs(v) for v in g.a) + sum(abs(v) for v in g.d)) or 1.0


def evaluate_code(code: str, geometry, poses, task: str, *,
                  conditions: Callable[[Machine], object] | None = None,
                  **follow_options) -> Evaluation:
    """:func:`~.evaluation.evaluate` of one structure code under ``geometry`` (a
    :class:`~reconkin.gkm.GKMGeometry`), on the common scale of
    :func:`geometry_length`: what :func:`rank` and each worker of a sweep do."""
    from ..gkm import concrete_machine
    length = geometry_length(geometry)
    follow_options.setdefault("jump_length", 0.1 * length)
    m = concrete_machine(code, geometry)
    return evaluate(m, poses, task, travel_length=length,
                    conditions=conditions(m) if conditions is not None else None,
                    **follow_options)


def rank(geometry, poses, codes: Iterable[str] | None = None, task: str = "pose", *,
         types: "str | Sequence[str] | None" = None, family: str | None = None,
         top: int | None = None, conditions: Callable[[Machine], object] | None = None,
         progress: Callable[[Evaluation, int, int], None] | None = None,
         **follow_options) -> list[Evaluation]:
    """Evaluate structures of the CNC-R GKM on a path under one geometry, best first.

    In this process, one structure after the other; :func:`reconkin.select.sweep` runs
    the same evaluations on worker processes or Dask, resumably, into a database.

    Parameters
    ----------
    geometry : GKMGeometry, or the path (or shipped name) of a geometry file
    poses : array_like, shape (N, 4, 4)
        The path (see :func:`~.evaluation.evaluate`).
    codes : iterable of str, optional
        Structure codes (``"R-90.R0.R90.R-90.R90.R0"``); default every structure of
        :func:`reconkin.gkm.configurations` (3,072: minutes to hours, depending on the
        path) that matches ``types`` and ``family``. Given codes are filtered by
        ``types`` and ``family`` too.
    task : {"pose", "position", "tool-axis"}
    types : str or sequence of str, optional
        Keep the structures whose joint types match a pattern (R, T or ``?`` per
        joint, a prefix: ``"TTT"``, ``"R?"``; see
        :func:`reconkin.catalogue.structures.match_types`).
    family : {"robot", "cnc"}, optional
        Keep one branch of Fig. 2 (CNC: joints 1–3 translational).
    top : int, optional
        Return only the first ``top`` (the Pareto front is marked over all).
    conditions : callable, optional
        ``conditions(machine)`` gives the structure's singular conditions (as
        :func:`~.evaluation.evaluate` takes them), e.g.
        ``lambda m: reconkin.singularity.singular_conditions(m, task="position")``
        (seconds per structure).
    progress : callable, optional
        ``progress(evaluation, done, total)`` after each structure.
    **follow_options
        As for :func:`~.evaluation.evaluate`. ``jump_length`` defaults to 0.1 × the
        geometry's length ``Σ|a_i| + Σ|d_i|`` (:func:`geometry_length`), the same for
        every structure; T-joint travel is counted in units of that length.

    Returns
    -------
    list of Evaluation
        Sorted by :func:`sort_key` (feasible first, then larger reach, smaller worst
        condition, smaller travel); :attr:`Evaluation.pareto` marks the Pareto front
        on (reach fraction, worst condition, joint travel).

    Examples
    --------
    >>> import numpy as np
    >>> from reconkin.frames import pose_from_xyzrpy
    >>> y = np.linspace(-1400, 1400, 29)         # 100 mm steps, out of the arm's reach
    >>> line = pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)
    >>> best = rank("pa10-modules", line, ["R-90.R0.R90.R-90.R90.R0",
    ...             "T90.T90.T0.R-90.R90.R0"], task="position")
    >>> [(e.code, e.feasible) for e in best]
    [('T90.T90.T0.R-90.R90.R0', True), ('R-90.R0.R90.R-90.R90.R0', False)]
    """
    task = check_task(task)
    geometry = as_geometry(geometry)
    if top is not None and (isinstance(top, bool) or not isinstance(top, int) or top < 1):
        raise MachineError(f"top must be a positive integer, got {top!r}")
    todo = selected_codes(codes, types, family)
    out = []
    for k, code in enumerate(todo, start=1):
        e = evaluate_code(code, geometry, poses, task, conditions=conditions,
                          **follow_options)
        out.append(e)
        if progress is not None:
            progress(e, k, len(todo))
    for e, on in zip(out, pareto_front(out)):
        e.pareto = bool(on)
    out.sort(key=sort_key)
    return out[:top] if top is not None else out
