"""Many structures on one path: the order (:func:`sort_key`, on the criteria of
:mod:`.criteria`), the Pareto front (:func:`pareto_front`), ranks and ties
(:func:`order`), and :func:`rank`, which evaluates structure codes under one
geometry in this process.

:func:`sort_key`, :func:`pareto_front` and :func:`order` take
:class:`~.evaluation.Evaluation` objects or their
:meth:`~.evaluation.Evaluation.summary` dicts (what a sweep stores,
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

import os
from collections import Counter
from collections.abc import Mapping
from typing import Callable, Iterable, Sequence

import numpy as np

from ..errors import MachineError
from ..machine import Machine
from ..tasks import check_task
from .criteria import (CRITERIA, DEFAULT_PARETO, RANK_RTOL, check_rank_by, check_rtol,
                       close, figure)
from .evaluation import Evaluation, evaluate

__all__ = ["sort_key", "compare", "order", "pareto_front", "rank", "selected_codes", "geometry_length",
           "evaluate_code", "as_geometry"]


def _costs(e, names: tuple[str, ...]) -> tuple:
    """Infeasibility (0 or 1), then the cost of each criterion (smaller is better)."""
    return (float(not figure(e, "feasible")), *(CRITERIA[n].cost(e) for n in names))


def _compare_costs(a: tuple, b: tuple, rtol: float) -> int:
    for x, y in zip(a, b):
        if not close(x, y, rtol):
            return -1 if x < y else 1
    return 0


class _Key:
    """The sort key of :func:`sort_key`: compares two evaluations by their costs, as
    :func:`compare` does, then by code (or name)."""

    __slots__ = ("costs", "label", "rtol")

    def __init__(self, e, names: tuple[str, ...], rtol: float) -> None:
        self.costs, self.label, self.rtol = _costs(e, names), _label(e), rtol

    def __lt__(self, other: "_Key") -> bool:
        c = _compare_costs(self.costs, other.costs, self.rtol)
        return c < 0 if c else self.label < other.label


def _label(e) -> str:
    return figure(e, "code") or figure(e, "name")


def compare(a, b, rank_by: "str | Sequence[str] | None" = None, *,
            rtol: float = RANK_RTOL) -> int:
    """-1 when ``a`` comes before ``b``, 1 after, 0 when they tie: the feasible first,
    then criterion by criterion of ``rank_by`` (:func:`~.criteria.check_rank_by`;
    default :data:`~.criteria.DEFAULT_RANK_BY`), the first that differs by more than
    ``rtol`` of the larger magnitude (:func:`~.criteria.close`) deciding."""
    names = check_rank_by(rank_by)
    return _compare_costs(_costs(a, names), _costs(b, names), rtol)


def sort_key(e: "Evaluation | Mapping", rank_by: "str | Sequence[str] | None" = None,
             *, rtol: float = RANK_RTOL) -> _Key:
    """The sort key of the ranking: feasible first; then the criteria of ``rank_by``
    in turn (:mod:`.criteria`; default: the larger reach fraction, the smaller worst
    condition number, the smaller joint travel, fewer jumps), values within ``rtol``
    of each other counting as equal; then the code (or name), so that ties are broken
    the same way every time.

    ``e`` is an :class:`~.evaluation.Evaluation` or its summary dict."""
    return _Key(e, check_rank_by(rank_by), rtol)


#: A missing figure's cost in :func:`pareto_front` (finite, so that the tolerance
#: arithmetic holds; far beyond any figure).
_WORST = 1e300
#: Rows per block of :func:`pareto_front` (a block holds a few _BLOCK × N × criteria
#: arrays: a few MB for N = 3,072).
_BLOCK = 64


def pareto_front(evaluations: Sequence["Evaluation | Mapping"],
                 criteria: "str | Sequence[str] | None" = None, *,
                 rtol: float = RANK_RTOL) -> np.ndarray:
    """Which evaluations no other one dominates on ``criteria`` (names of
    :data:`~.criteria.CRITERIA`; default reach fraction, worst condition and joint
    travel); a bool array.

    ``a`` dominates ``b`` when it is at least as good on every criterion and better on
    one, values within ``rtol`` of each other counting as equal (so structures that
    tie are on the front together, or off it together). The evaluations are
    :class:`~.evaluation.Evaluation` objects or their summaries.
    """
    names = check_rank_by(criteria, "criteria", DEFAULT_PARETO)
    rtol = check_rtol(rtol, "rtol")
    if not evaluations:
        return np.zeros(0, dtype=bool)
    C = np.array([[CRITERIA[n].cost(e) for n in names] for e in evaluations], dtype=float)
    C[np.isinf(C)] = _WORST                         # the worst cost: equal to itself
    A = rtol * np.abs(C)
    # Candidates: in lexicographic order, each row not dominated by a candidate so far
    # (a row so dominated is off the front). Then each candidate against every row.
    cands: list[int] = []
    off = np.zeros(len(C), dtype=bool)
    for b in np.lexsort(C.T[::-1]):
        if cands and _dominated(C, A, np.array([b]), np.array(cands))[0]:
            off[b] = True
        else:
            cands.append(int(b))
    idx = np.array(cands)
    for start in range(0, len(idx), _BLOCK):
        rows = idx[start:start + _BLOCK]
        off[rows] = _dominated(C, A, rows, np.arange(len(C)))
    return ~off


def _dominated(C: np.ndarray, A: np.ndarray, rows: np.ndarray, by: np.ndarray
               ) -> np.ndarray:
    """Per row b of ``rows``: some row a of ``by`` dominates it (costs ``C``, tolerances
    ``A`` = rtol·|C|): a is no worse on every criterion and better on one, beyond the
    tolerance."""
    B, Cb = C[rows, None, :], C[None, by, :]
    tol = np.maximum(A[rows, None, :], A[None, by, :])
    better = Cb < B - tol
    return ((Cb <= B + tol).all(axis=2) & better.any(axis=2)).any(axis=1)


def _put(e, key: str, value) -> None:
    if isinstance(e, Mapping):
        e[key] = value
    else:
        setattr(e, key, value)


def order(evaluations: Iterable["Evaluation | Mapping"],
          rank_by: "str | Sequence[str] | None" = None, *,
          rtol: float = RANK_RTOL) -> list:
    """The evaluations (or summaries) sorted by :func:`sort_key`, each marked: ``pareto``
    (on the Pareto front over the ``rank_by`` criteria, or reach fraction, worst
    condition and travel when ``rank_by`` is None), ``rank`` (1 for the first; the
    same number for structures that tie: equal feasibility and every criterion
    within ``rtol``) and ``tie`` (True when another structure has the same rank).

    Examples
    --------
    >>> a = {"code": "A", "feasible": True, "reach_fraction": 1.0, "worst_condition": 8.0,
    ...      "travel": 2.0, "jumps": []}
    >>> b, c = dict(a, code="B"), dict(a, code="C", travel=1.0)
    >>> [(e["code"], e["rank"], e["tie"], e["pareto"]) for e in order([b, a, c])]
    [('C', 1, False, True), ('A', 2, True, False), ('B', 2, True, False)]
    """
    names = check_rank_by(rank_by)
    rtol = check_rtol(rtol, "rtol")
    out = sorted(evaluations, key=_label)           # the same result for any input order
    for e, on in zip(out, pareto_front(out, None if rank_by is None else names,
                                       rtol=rtol)):
        _put(e, "pareto", bool(on))
    keyed = sorted(((_Key(e, names, rtol), e) for e in out), key=lambda pair: pair[0])
    out = [e for _, e in keyed]
    ranks: list[int] = []
    for k, (key, _) in enumerate(keyed):
        tied = k > 0 and _compare_costs(keyed[k - 1][0].costs, key.costs, rtol) == 0
        ranks.append(ranks[-1] if tied else k + 1)
    count = Counter(ranks)
    for k, e in zip(ranks, out):
        _put(e, "rank", k)
        _put(e, "tie", count[k] > 1)
    return out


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
         rank_by: "str | Sequence[str] | None" = None, rank_rtol: float = RANK_RTOL,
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
    rank_by : str or sequence of str, optional
        The criteria of the order after feasibility, names of
        :data:`~.criteria.CRITERIA` (``"reach,size,manipulability"`` or a list);
        default :data:`~.criteria.DEFAULT_RANK_BY` (reach, condition, travel, jumps).
        The Pareto front is taken over them (default: reach, condition, travel).
    rank_rtol : float, default :data:`~.criteria.RANK_RTOL` (1e-6)
        Values of a criterion within this share of the larger one are equal: the
        structures tie on it (:func:`order`).
    **follow_options
        As for :func:`~.evaluation.evaluate`. ``jump_length`` defaults to 0.1 × the
        geometry's length ``Σ|a_i| + Σ|d_i|`` (:func:`geometry_length`), the same for
        every structure; T-joint travel is counted in units of that length.

    Returns
    -------
    list of Evaluation
        Sorted by :func:`sort_key` (feasible first, then by ``rank_by``), each marked
        by :func:`order`: :attr:`Evaluation.pareto` (the Pareto front),
        :attr:`Evaluation.rank` and :attr:`Evaluation.tie`.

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
    check_rank_by(rank_by)
    check_rtol(rank_rtol)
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
    out = order(out, rank_by, rtol=rank_rtol)
    return out[:top] if top is not None else out
