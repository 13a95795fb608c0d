"""What a worker process of a sweep does with one structure (the ``"evaluate"`` job of
:data:`reconkin.catalogue.jobs.JOBS`).

A task is a JSON-ready dict: ``job`` (``"evaluate"``), ``code``, ``time_limit``,
``geometry`` (the TOML text of the geometry) and ``geometry_sha256``, ``task``,
``poses`` (nested lists, (N, 4, 4)) and ``poses_sha256``, and ``options`` (of
:func:`reconkin.path.follow`). The worker makes the concrete machine
(:func:`reconkin.gkm.concrete_machine`) and evaluates it
(:func:`~.ranking.evaluate_code`): no SymPy, nothing generated or compiled per
structure. The distances to the structure's singular conditions come from the
conditions stored in the catalogue that ships with reconkin, read by the safe parser
of :mod:`reconkin.singularity.stored`. The parsed geometry and poses are kept per
worker, keyed by their hashes.

Examples
--------
>>> import numpy as np
>>> from reconkin import gkm
>>> g = gkm.load_geometry("pa10-modules")
>>> m = gkm.concrete_machine("R-90.R0.R90.R-90.R90.R0", g)
>>> Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.4, 0.6, 1.2, 0.3, 0.9, 0.2], 5)
>>> rec = evaluate_task({"job": "evaluate", "code": m.name.split()[1], "time_limit": 60,
...     "geometry": gkm.dumps_geometry(g), "geometry_sha256": "g", "task": "pose",
...     "poses": m.fkine_batch(Q).tolist(), "poses_sha256": "p",
...     "options": {"q0": Q[0].tolist()}})
>>> rec["status"], rec["summary"]["feasible"], len(rec["q"])
('ok', True, 5)
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["evaluate_task", "failure_record"]

_cache: dict[tuple[str, str], Any] = {}


def _cached(kind: str, key: str, make):
    """One parsed geometry and one path per worker, by hash."""
    if (kind, key) not in _cache:
        for old in [k for k in _cache if k[0] == kind]:
            del _cache[old]
        _cache[(kind, key)] = make()
    return _cache[(kind, key)]


def _stored_row(code: str) -> dict | None:
    """The structure's row of the catalogue that ships with reconkin (its stored
    singular conditions), opened once per worker; None if it has no such row."""
    cat = _cache.get(("catalogue", ""))
    if cat is None:
        from ..catalogue.store import Catalogue, shipped_path
        cat = _cache[("catalogue", "")] = Catalogue.open(shipped_path())
    return cat.get(code)


def evaluate_task(task: dict) -> dict[str, Any]:
    """The record of one structure: ``code``, ``status`` ``"ok"``, ``summary``
    (:meth:`~.evaluation.Evaluation.summary`), ``q`` (joint values per pose, only
    for a feasible structure, else None)."""
    from ..gkm import loads_geometry
    from .ranking import evaluate_code
    start = time.perf_counter()
    geometry = _cached("geometry", task["geometry_sha256"],
                       lambda: loads_geometry(task["geometry"], "<geometry>"))
    poses = _cached("poses", task["poses_sha256"],
                    lambda: np.array(task["poses"], dtype=float))
    options = dict(task["options"])
    if options.get("q0") is not None:
        options["q0"] = np.array(options["q0"], dtype=float)
    row = _stored_row(task["code"])
    e = evaluate_code(task["code"], geometry, poses, task["task"],
                      conditions=(lambda _m: row) if row is not None else None, **options)
    return {"code": task["code"], "status": "ok", "summary": e.summary(),
            "q": e.q.tolist() if e.feasible else None, "message": None,
            "wall_time": time.perf_counter() - start}


def failure_record(task: dict, status: str, message: str, wall_time: float
                   ) -> dict[str, Any]:
    """A ``timeout`` or ``error`` record of a structure (no figures)."""
    return {"code": task["code"], "status": status, "summary": None, "q": None,
            "message": message, "wall_time": wall_time}
