"""The sweep: many structures on one path, on worker processes or Dask, resumable.

:func:`sweep` evaluates every structure the filters keep (as :func:`~.ranking.rank`
does, structure by structure) on the catalogue's machinery
(:func:`reconkin.catalogue.sweep.run_sweep`): a local pool of worker processes, each
structure under a time limit, or a Dask cluster; the records are committed to a
results database (:mod:`.store`) as they arrive. Interrupt it at any point (Ctrl-C,
``kill -9``) and run it again with the same database: it evaluates only what is
missing (and, with ``retry``, the structures stored as ``timeout`` or ``error``), and
every structure is stored once. A structure whose worker died or timed out is tried
once more at the end of the run; one that failed because of the environment is never
stored (see :mod:`reconkin.catalogue.sweep`). Without a database, the results go to a
temporary file that is deleted at the end.

Examples
--------
>>> import numpy as np
>>> from reconkin.frames import pose_from_xyzrpy
>>> y = np.linspace(-1400, 1400, 29)         # 100 mm steps, out of the arm's reach
>>> line = pose_from_xyzrpy(0 * y - 400, y, 0 * y + 300)
>>> r = sweep("pa10-modules", line, "position", ["R-90.R0.R90.R-90.R90.R0",
...           "T90.T90.T0.R-90.R90.R0"], workers=1, progress=False)
>>> r.evaluated, r.feasible, [(e["code"], e["feasible"]) for e in r.ranking]
(2, 1, [('T90.T90.T0.R-90.R90.R0', True), ('R-90.R0.R90.R-90.R90.R0', False)])
>>> r.q["T90.T90.T0.R-90.R90.R0"].shape
(29, 6)
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import tempfile
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

import numpy as np

from ..support import memory
from ..catalogue.sweep import (DEFAULT_CONNECT_TIMEOUT, DEFAULT_TIME_LIMIT,
                               PROGRESS_LINE_SECONDS, BuildInterrupted, BuildSummary,
                               check_db_writable, check_options, run_sweep)
from ..catalogue.worker import DEFAULT_GRACE
from ..catalogue.pool import default_workers
from ..errors import MachineError
from ..tasks import check_task
from .criteria import RANK_RTOL, check_rank_by, check_rtol
from .ranking import as_geometry, order, selected_codes
from ..catalogue.integrity import check_file
from .store import RESULTS, Results

__all__ = ["sweep", "SweepResult", "SweepInterrupted", "identity_of"]

#: Ctrl-C during a :func:`sweep`: ``message`` says how many structures are stored.
SweepInterrupted = BuildInterrupted

_ORDER_SEED = 20140101


@dataclass
class SweepResult:
    """What a :func:`sweep` found.

    Attributes
    ----------
    ranking : list of dict
        The :meth:`~.evaluation.Evaluation.summary` of every structure evaluated
        (status ``ok``), sorted by :func:`~.ranking.sort_key` on the sweep's
        ``rank_by``, each with ``pareto`` (the Pareto front over them all), ``rank``
        and ``tie`` (:func:`~.ranking.order`).
    failed : list of dict
        Structures that timed out or failed: ``code``, ``status``, ``message``.
    q : dict of str to ndarray
        Joint values along the path, shape (N, 6), of each feasible structure.
    selected : int
        Structures the filters kept.
    summary : BuildSummary
        What this run did (``present``: found in the database, ``added``: evaluated
        now, ``executor``, ``elapsed``).
    db : str or None
        The results database (None: a temporary one, deleted).
    """

    ranking: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    q: dict = field(default_factory=dict)
    selected: int = 0
    summary: BuildSummary | None = None
    db: str | None = None

    @property
    def evaluated(self) -> int:
        """Structures with figures (status ``ok``)."""
        return len(self.ranking)

    @property
    def feasible(self) -> int:
        """Feasible structures."""
        return sum(1 for e in self.ranking if e["feasible"])

    def top(self, k: int) -> list[dict]:
        """The first ``k`` feasible structures of the ranking."""
        return [e for e in self.ranking if e["feasible"]][:k]


def identity_of(geometry, poses: np.ndarray, task: str, options: dict) -> dict[str, str]:
    """What a results database is made for (its ``meta``): the task, SHA-256 of the
    geometry's canonical TOML text and of the poses' float64 bytes, the number of
    poses, the options as canonical JSON, and the geometry's name."""
    from ..gkm import dumps_geometry
    text = dumps_geometry(geometry)
    return {"task": task,
            "geometry_sha256": hashlib.sha256(text.encode()).hexdigest(),
            "poses_sha256": hashlib.sha256(np.ascontiguousarray(poses, "<f8").tobytes())
            .hexdigest(),
            "poses": str(len(poses)), "options": json.dumps(options, sort_keys=True),
            "geometry": geometry.name}


def _options(follow_options: dict) -> dict:
    """The follow options as JSON-ready values (``q0`` as a list), checked for JSON."""
    out = {}
    for key, value in follow_options.items():
        if key == "progress":
            raise MachineError("sweep: 'progress' is True, False or None here, not an "
                               "option of follow")
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            raise MachineError(f"sweep: option {key}={value!r} is not a plain number or "
                               f"list") from None
        out[key] = value
    return out


#: Peak bytes per pose of a sweep: in this process (the poses as the jobs carry them)
#: and in each local worker (measured for a 6-joint structure: about 1.5 kB each, at
#: 500 to 8000 poses), with a margin.
POSE_BYTES = 2048
#: Bytes per pose and structure of the result: the joint values (``q``, 48 B: every
#: structure counted as feasible), with the records that carry them, and the events of
#: each summary, also as the JSON of ``reconkin select --json`` (measured: about
#: 1.4 kB on a 200-pose path where half the structures change branch at most poses).
RESULT_BYTES = 1536


def _require(N: int, structures: int, workers: int | None) -> None:
    """Refuse (:func:`reconkin.support.memory.require`) a sweep of ``structures`` on ``N`` poses
    that cannot fit: the poses here and in each local worker (``workers``, None: one
    per core; 0 on Dask), and the joint values of every structure along the path."""
    local = default_workers() if workers is None else workers
    memory.require(N * (POSE_BYTES * (1 + local) + RESULT_BYTES * structures),
                   f"select of {structures:,} structures on {N:,} poses",
                   "select fewer structures (--types, --family) or give a shorter path")


def sweep(geometry, poses, task: str = "pose", codes: Iterable[str] | None = None, *,
          types: "str | Sequence[str] | None" = None, family: str | None = None,
          workers: int | None = None, dask: str | None = None,
          db: str | os.PathLike | None = None, time_limit: float = DEFAULT_TIME_LIMIT,
          retry: Iterable[str] = (),
          connect_timeout: float = DEFAULT_CONNECT_TIMEOUT, progress: bool | None = None,
          grace: float = DEFAULT_GRACE, batch_seconds: float = 1.0,
          progress_every: float = PROGRESS_LINE_SECONDS,
          before_commit: Callable[[int], None] | None = None,
          rank_by: "str | Sequence[str] | None" = None, rank_rtol: float = RANK_RTOL,
          **follow_options) -> SweepResult:
    """Evaluate structures of the CNC-R GKM on a path, on worker processes or Dask.

    The same evaluations as :func:`~.ranking.rank` (each structure:
    :func:`reconkin.gkm.concrete_machine`, then :func:`~.evaluation.evaluate` on the
    common scale of :func:`~.ranking.geometry_length`), resumable from ``db``.

    Parameters
    ----------
    geometry : GKMGeometry, or the path (or shipped name) of a geometry file
    poses : array_like, shape (N, 4, 4)
        The path (see :func:`~.evaluation.evaluate`).
    task : {"pose", "position", "tool-axis"}
    codes : iterable of str, optional
        Structure codes; default every structure that matches ``types`` and
        ``family`` (see :func:`~.ranking.rank`).
    types, family
        Filters, as for :func:`~.ranking.rank`.
    workers : int, optional
        Local worker processes (default: all cores), or the size of ``dask="local"``.
    dask : str, optional
        Run on Dask: a scheduler address, or ``"local"`` for a LocalCluster.
    db : path-like, optional
        The results database (:mod:`.store`): made if missing; a rerun with the same
        file evaluates only the structures it lacks. A file made for another task,
        geometry, path or options is refused. Default: a temporary file, deleted.
    time_limit : float
        Seconds per structure; one that takes longer, and again with
        :data:`~reconkin.catalogue.sweep.TIMEOUT_RETRY_FACTOR` times as long at the end
        of the run, is stored as ``timeout``.
    retry : iterable of {"timeout", "error"}
        Evaluate again the structures ``db`` holds with these statuses (their rows
        are replaced).
    connect_timeout : float
        Seconds to wait for a Dask scheduler.
    progress : bool, optional
        Progress on stderr: a bar on a terminal, else a line every ``progress_every``
        seconds (None or True); False: none.
    grace, batch_seconds
        As for :func:`reconkin.catalogue.build`.
    progress_every : float
        Seconds between progress lines when stderr is not a terminal.
    before_commit : callable, optional
        ``before_commit(rows)`` before each commit of ``rows`` records (for tests
        that interrupt a sweep at a known point).
    rank_by : str or sequence of str, optional
        The criteria of the ranking, as for :func:`~.ranking.rank`. Only the order
        depends on them: the database serves any ``rank_by``.
    rank_rtol : float, default :data:`~.criteria.RANK_RTOL` (1e-6)
        The tolerance of ties, as for :func:`~.ranking.rank`.
    **follow_options
        As for :func:`~.evaluation.evaluate` (plain numbers; ``q0`` a list). They
        are part of what the database is made for.

    Returns
    -------
    SweepResult
        Every selected structure the database holds, ranked; ``summary.unfinished``
        counts those stored as ``timeout`` or ``error``, ``summary.not_stored`` names
        those this run could not evaluate because of the environment.

    Raises
    ------
    MachineError
        Bad geometry, poses or options; a refused database.
    SweepInterrupted
        Ctrl-C: what was evaluated until then is stored (rerun with ``db`` to resume).
    """
    from ..gkm import dumps_geometry
    from ..ik import check_targets
    start = time.perf_counter()
    task = check_task(task)
    order_by = (rank_by, check_rtol(rank_rtol))
    check_rank_by(rank_by)
    retry = tuple(retry)
    check_options(time_limit, workers, None, retry, connect_timeout)
    geometry = as_geometry(geometry)
    todo = selected_codes(codes, types, family)
    _require(memory.rows(poses, 3), len(todo), 0 if dask else workers)
    Ts, _ = check_targets(poses, "poses")
    options = _options(follow_options)
    ident = identity_of(geometry, Ts, task, options)
    base = {"job": "evaluate", "time_limit": float(time_limit),
            "geometry": dumps_geometry(geometry), "task": task, "poses": Ts.tolist(),
            "geometry_sha256": ident["geometry_sha256"],
            "poses_sha256": ident["poses_sha256"],
            "options": _worker_options(options, todo, geometry)}
    run = dict(workers=workers, dask=dask, grace=grace, connect_timeout=connect_timeout,
               progress=progress, batch_seconds=batch_seconds,
               progress_every=progress_every)
    if db is None:
        with tempfile.TemporaryDirectory(prefix="reconkin-select-") as tmp:
            result = _run(os.path.join(tmp, "results.sqlite"), base, todo, ident, retry,
                          before_commit, run, order_by)
        result.db = None
    else:
        check_file(db, create=True, kind=RESULTS)     # refuse a foreign file first
        check_db_writable(db)
        result = _run(db, base, todo, ident, retry, before_commit, run, order_by)
    result.summary.elapsed = time.perf_counter() - start
    return result


def _worker_options(options: dict, todo: list[str], geometry) -> dict:
    """The follow options the workers get: ``options``, with ``backend="reference"``
    when the default backend's compiled solver cannot be had (said once, here, where
    the user sees it; the workers then do not each try to build it again). Every
    structure has six joints, so one machine tells; the answers are the same up to
    rounding, and the results' identity is that of ``options``."""
    if not todo or options.get("backend", "auto") != "auto":
        return options
    from ..gkm import concrete_machine
    from ..ik import solver_backend
    if solver_backend(concrete_machine(todo[0], geometry)) != "reference":
        return options
    return dict(options, backend="reference")


def _run(db, base: dict, todo: list[str], ident: dict, retry: tuple, before_commit,
         run: dict, order_by: tuple) -> SweepResult:
    """Plan, run and collect one sweep into the results file ``db``."""
    summary = BuildSummary(selected=len(todo), present=0)
    out = SweepResult(selected=len(todo), summary=summary, db=os.fspath(db))

    def plan(res: Results) -> tuple[list[dict], set[str]]:
        present = res.codes()
        again = res.codes(retry) if retry else set()
        missing = [c for c in todo if c not in present or c in again]
        random.Random(_ORDER_SEED).shuffle(missing)     # a representative ETA early
        summary.present = len(todo) - len(missing)
        return [dict(base, code=c) for c in missing], again & set(missing)

    def insert(res: Results, records: list[dict], replace: bool) -> int:
        if before_commit is not None:
            before_commit(len(records))
        return res.insert(records, replace=replace)

    def finish(res: Results) -> None:
        _collect(res.rows(todo), out, order_by)
        for f in out.failed:
            summary.unfinished[f["status"]] = summary.unfinished.get(f["status"], 0) + 1

    run_sweep(db, lambda: Results.open(db, ident), plan, insert, summary, label="select",
              finish=finish, **run)
    return out


def _collect(rows: list[dict], out: SweepResult, order_by: tuple) -> None:
    """Rank the stored rows into ``out`` by ``order_by``: ``(rank_by, rtol)``."""
    ranking = []
    for r in rows:
        if r["status"] != "ok":
            out.failed.append({"code": r["code"], "status": r["status"],
                               "message": r["message"]})
            continue
        ranking.append(r["summary"])
        if r["q"] is not None:
            out.q[r["code"]] = r["q"]
    rank_by, rtol = order_by
    out.ranking = order(ranking, rank_by, rtol=rtol)
