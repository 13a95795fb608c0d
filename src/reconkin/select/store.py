"""The results database of a sweep: one SQLite file, a row per structure evaluated.

A file records what it was made for, in its ``meta`` table: the task, a SHA-256 of
the geometry's content (its canonical TOML text), a SHA-256 of the poses (their
float64 bytes) and the options that change results (the options of
:func:`reconkin.path.follow`). A file made for another task, geometry, path or
options is refused, never overwritten or mixed. The schema is public::

    meta(key TEXT PRIMARY KEY, value TEXT)  -- format, schema_version, task,
                                            -- geometry_sha256, poses_sha256, options, ...
    evaluations(code TEXT PRIMARY KEY, types, family, status, feasible, reach_fraction,
                worst_condition, median_condition, min_sigma_min, travel, jumps,
                range_use, size, min_manipulability,
                summary, q, message, wall_time, worker, finished_at)

``summary`` is the JSON of :meth:`reconkin.select.Evaluation.summary`; ``q`` the
joint values along the path of a feasible structure (float64, little-endian, shape
(N, 6)), NULL otherwise. This is schema version 2; a file of version 1 (without
``range_use``, ``size`` and ``min_manipulability``) is refused in one line: make a
new one. The file is checked like a catalogue
(:mod:`reconkin.catalogue.integrity`: header, ``PRAGMA quick_check``, tables, no
triggers), each write is one transaction, and inserting a code present already is a
no-op (unless its row is to be replaced: a retried ``timeout`` or ``error``), so a
killed sweep leaves whole rows and a rerun adds only what is missing.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "r.sqlite")
>>> ident = {"task": "pose", "geometry_sha256": "ab", "poses_sha256": "cd", "poses": "2",
...          "options": "{}", "geometry": "g"}
>>> with Results.open(path, ident) as res:
...     res.insert([{"code": "R-90.R0.R90.R-90.R90.R0", "status": "error", "message": "no",
...                  "wall_time": 0.1}])
...     sorted(res.codes())
1
['R-90.R0.R90.R-90.R90.R0']
>>> Results.open(path, dict(ident, task="position"))  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
reconkin.errors.MachineError: ...r.sqlite: holds results for the task 'pose', not 'position'; use another --db (it is left untouched)
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..catalogue.integrity import (DatabaseKind, OpenDatabase, check_file, connect,
                                   create_schema, rollback, sqlite_message,
                                   verify_common)
from ..catalogue.rows import short
from ..catalogue.schema import STATUSES, timestamp
from ..errors import MachineError

__all__ = ["Results", "RESULTS", "SCHEMA", "COLUMNS", "IDENTITY"]

#: Columns of ``evaluations``, in the order rows are written and read.
COLUMNS = ("code", "types", "family", "status", "feasible", "reach_fraction",
           "worst_condition", "median_condition", "min_sigma_min", "travel", "jumps",
           "range_use", "size", "min_manipulability",
           "summary", "q", "message", "wall_time", "worker", "finished_at")

#: ``meta`` keys that say what a file was made for; a file must match all of them.
IDENTITY = ("task", "geometry_sha256", "poses_sha256", "poses", "options")

#: What a results file is (:class:`~reconkin.catalogue.integrity.DatabaseKind`).
RESULTS = DatabaseKind("results database", int.from_bytes(b"RKSL", "big"), 2,
                       "reconkin-select-results",
                       {"meta": ("key", "value"), "evaluations": COLUMNS},
                       "reconkin select --db {path} ...")

#: The SQL that makes a new results file.
SCHEMA = f"""
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE evaluations (
    code             TEXT PRIMARY KEY,      -- e.g. 'R-90.R0.R90.R-90.R90.R0'
    types            TEXT NOT NULL,         -- e.g. 'RRRRRR'
    family           TEXT,                  -- 'robot' or 'cnc'
    status           TEXT NOT NULL CHECK (status IN ('ok', 'timeout', 'error')),
    feasible         INTEGER,               -- 1: every pose reached within limits, no jump
    reach_fraction   REAL,                  -- share of the poses reached
    worst_condition  REAL,                  -- largest condition number (Inf: none reached)
    median_condition REAL,
    min_sigma_min    REAL,                  -- NULL when no pose is reached
    travel           REAL,                  -- joint travel (rad + T travel / length)
    jumps            INTEGER,               -- number of jumps between branches
    range_use        REAL,                  -- largest share of a joint range used
    size             REAL,                  -- module lengths + strokes of the T joints
    min_manipulability REAL,                -- smallest manipulability along the path
    summary          TEXT,                  -- JSON of Evaluation.summary(), NULL unless ok
    q                BLOB,                  -- feasible: joint values, float64 LE (N, 6)
    message          TEXT,                  -- why a row is 'timeout' or 'error'
    wall_time        REAL NOT NULL,         -- seconds spent on this structure
    worker           TEXT,                  -- host:pid of the process that evaluated it
    finished_at      TEXT NOT NULL,         -- UTC, ISO 8601
    CHECK (status != 'ok' OR summary IS NOT NULL)
);
PRAGMA application_id = {RESULTS.application_id};
PRAGMA user_version = {RESULTS.schema_version};
"""

_SUMMARY_NUMBERS = ("reach_fraction", "worst_condition", "median_condition",
                    "min_sigma_min", "travel", "range_use", "size", "min_manipulability")


class Results(OpenDatabase):
    """An open results file. Use :meth:`open`; a context manager that closes it.

    Attributes
    ----------
    path : Path
    meta : dict of str
        The ``meta`` table: ``format``, ``schema_version``, the :data:`IDENTITY` keys,
        ``geometry`` (its name), ``created_at``, ``reconkin_version``.
    """

    kind = RESULTS

    def __init__(self, path: Path, con: sqlite3.Connection, meta: dict) -> None:
        self.path = path
        self._con = con
        self.meta = meta

    @classmethod
    def open(cls, path: str | os.PathLike, identity: dict[str, str]) -> "Results":
        """Open (or make) the results file ``path`` for ``identity``.

        Parameters
        ----------
        path : path-like
            Made if missing or empty.
        identity : dict of str
            The :data:`IDENTITY` keys (and ``geometry``, the geometry's name); an
            existing file must have been made for the same.

        Raises
        ------
        MachineError
            A foreign, damaged or unreadable file, or one made for another task,
            geometry, path or options (never modified).
        """
        p = Path(path)
        exists = check_file(p, create=True, kind=RESULTS)
        con = connect(p, exists, readonly=False, kind=RESULTS)
        try:
            if not exists:
                _create(con, identity)
            meta = verify_common(p, con, False, RESULTS)
            _check_identity(p, meta, identity)
        except (sqlite3.Error, UnicodeDecodeError) as exc:
            con.close()
            raise MachineError(sqlite_message(p, exc, kind=RESULTS)) from None
        except BaseException:
            con.close()
            raise
        return cls(p, con, meta)

    def __len__(self) -> int:
        (n,) = self._run("SELECT count(*) FROM evaluations")[0]
        return n

    def codes(self, statuses: Iterable[str] | None = None) -> set[str]:
        """Codes present, optionally only those with one of ``statuses``."""
        if statuses is None:
            return {c for (c,) in self._run("SELECT code FROM evaluations")}
        wanted = list(statuses)
        return {c for (c,) in self._run(
            f"SELECT code FROM evaluations WHERE status IN ({', '.join('?' * len(wanted))})",
            wanted)}

    def insert(self, records: Iterable[dict[str, Any]], replace: bool = False) -> int:
        """Write worker records in one transaction; return how many rows were added
        (a code present already is left as it is, unless ``replace``: a retried
        structure).

        Raises
        ------
        MachineError
            The file cannot be written; nothing of this call is written then.
        """
        finished = timestamp()
        rows = [_encode(r, finished) for r in records]
        con = self._con
        try:
            con.execute("BEGIN IMMEDIATE")
            try:
                if replace:
                    con.executemany("DELETE FROM evaluations WHERE code = ?",
                                    [(row[0],) for row in rows])
                before = con.total_changes
                con.executemany(f"INSERT OR IGNORE INTO evaluations ({', '.join(COLUMNS)}) "
                                f"VALUES ({', '.join('?' * len(COLUMNS))})", rows)
                added = con.total_changes - before
                con.execute("COMMIT")
            except BaseException:
                rollback(con)
                raise
        except sqlite3.Error as exc:
            raise MachineError(sqlite_message(self.path, exc, kind=RESULTS)) from None
        return added

    def rows(self, codes: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """The rows (of ``codes``), ordered by code: ``code``, ``types``, ``family``,
        ``status``, ``message``, ``wall_time``, ``summary`` (a dict, or None unless
        ``ok``) and ``q`` (an (N, 6) array for a feasible structure, else None).

        Raises
        ------
        MachineError
            A row whose values do not have the schema's types (a damaged or edited
            file), naming the row.
        """
        wanted = None if codes is None else set(codes)
        out = []
        for row in self._run("SELECT code, types, family, status, summary, q, message, "
                             "wall_time FROM evaluations ORDER BY code"):
            if wanted is None or row[0] in wanted:
                out.append(self._decode(row))
        return out

    def _decode(self, row: tuple) -> dict[str, Any]:
        code, types, family, status, summary, q, message, wall = row
        where = f"{self.path}: row {short(code)}"
        if not isinstance(code, str) or not isinstance(types, str) or status not in STATUSES:
            raise MachineError(f"{where}: not a row of this schema; refusing to use it")
        out = {"code": code, "types": types, "family": family, "status": status,
               "message": message, "wall_time": wall, "summary": None, "q": None}
        if status != "ok":
            return out
        out["summary"] = _decode_summary(summary, where)
        if out["summary"]["feasible"]:
            n_poses = int(self.meta["poses"])
            if not isinstance(q, bytes) or len(q) != n_poses * 6 * 8:
                raise MachineError(f"{where}: column q is not {n_poses} x 6 float64 "
                                   f"joint values; refusing to use it")
            out["q"] = np.frombuffer(q, dtype="<f8").reshape(n_poses, 6).copy()
        return out


def _create(con: sqlite3.Connection, identity: dict[str, str]) -> None:
    create_schema(con, SCHEMA, [("format", RESULTS.format),
                                ("schema_version", str(RESULTS.schema_version)),
                                *sorted(identity.items())])


_WHAT = {"task": "the task", "geometry_sha256": "another geometry",
         "poses_sha256": "another path", "poses": "a path of another length",
         "options": "other options"}


def _check_identity(p: Path, meta: dict, identity: dict) -> None:
    for key in IDENTITY:
        have, want = meta.get(key), identity[key]
        if have == want:
            continue
        if key == "task":
            why = f"holds results for the task {short(have)}, not {want!r}"
        elif key in ("geometry_sha256", "poses_sha256"):
            stored = f" ({short(meta.get('geometry'))})" if key == "geometry_sha256" else ""
            why = (f"holds results for {_WHAT[key]}{stored} (sha256 {short(have)[1:13]}..., "
                   f"this one {want[:12]}...)")
        else:
            why = f"holds results made with {_WHAT[key]}: {short(have)}, not {want}"
        raise MachineError(f"{p}: {why}; use another --db (it is left untouched)")


def _encode(r: dict, finished: str) -> tuple:
    """The row of a worker record (see :func:`reconkin.select.worker.evaluate_task`)."""
    s = r.get("summary")
    q = r.get("q")
    blob = None
    if s is not None and s["feasible"] and q is not None:
        blob = np.ascontiguousarray(q, dtype="<f8").tobytes()
    from ..catalogue.structures import family_of, parse_code
    struct = parse_code(r["code"])
    fig = (lambda k: s[k]) if s is not None else (lambda k: None)
    return (r["code"], struct.types, family_of(struct), r["status"],
            None if s is None else int(bool(s["feasible"])), fig("reach_fraction"),
            fig("worst_condition"), fig("median_condition"), fig("min_sigma_min"),
            fig("travel"), None if s is None else len(s["jumps"]), fig("range_use"),
            fig("size"), fig("min_manipulability"), None if s is None else json.dumps(s), blob, r.get("message"),
            float(r.get("wall_time", 0.0)), r.get("worker"), finished)


def _decode_summary(text: Any, where: str) -> dict:
    """The summary JSON of a row, its figures checked (a stranger's file)."""
    try:
        s = json.loads(text) if isinstance(text, str) else None
    except ValueError:
        s = None
    ok = (isinstance(s, dict) and isinstance(s.get("feasible"), bool)
          and all(isinstance(s.get(k), (int, float)) and not isinstance(s.get(k), bool)
                  for k in _SUMMARY_NUMBERS)
          and isinstance(s.get("jumps"), list) and isinstance(s.get("code"), str))
    if not ok or not 0 <= s["reach_fraction"] <= 1 or math.isnan(s["travel"]):
        raise MachineError(f"{where}: column summary is not the JSON of an evaluation; "
                           f"refusing to use it")
    return s
