"""The catalogue file: one SQLite database, a row per structure keyed by its code.

The schema is public (docs/catalogue.md) so that any SQLite client can ask questions::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- format, schema, model, template
    structures(code TEXT PRIMARY KEY, model, n, types, twists, family, status,
               generic_rank, ops_vector, ops_newton_euler, singularity,
               singular_everywhere, singularity_complete, message, wall_time,
               time_limit, worker, finished_at)
    singular_classes(code, class)                   -- one row per class of a structure

A file is recognised as a catalogue by its SQLite header (``PRAGMA application_id`` is
:data:`APPLICATION_ID`, ``PRAGMA user_version`` is :data:`SCHEMA_VERSION`) and its
``meta`` table. Any other existing file is refused and never written: a file that is not
SQLite, a SQLite database of another application, an unreadable file. Only an empty
(0-byte) file or an empty SQLite database becomes a new catalogue.

Every write is one transaction (``BEGIN IMMEDIATE`` … ``COMMIT``), so a killed process
leaves either the whole row or none of it; inserting a code that is present already is
a no-op (idempotent).

Examples
--------
>>> import tempfile, os
>>> path = os.path.join(tempfile.mkdtemp(), "c.sqlite")
>>> with Catalogue.open(path, create=True, model="chain") as cat:
...     cat.insert([{"code": "R0", "model": "chain", "n": 1, "types": "R", "twists": [0],
...                  "family": None, "status": "timeout", "message": "too slow",
...                  "wall_time": 1.0}], time_limit=1.0)
...     sorted(cat.codes())
1
['R0']
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import sqlite3
from pathlib import Path
from typing import Any, Iterable

from ..errors import MachineError
from .structures import DEFAULT_TEMPLATE, FAMILIES, GeometryTemplate

__all__ = ["Catalogue", "APPLICATION_ID", "SCHEMA_VERSION", "SCHEMA", "STATUSES",
           "check_file"]

#: ``PRAGMA application_id`` of a catalogue: the ASCII bytes "RKCT".
APPLICATION_ID = int.from_bytes(b"RKCT", "big")
#: ``PRAGMA user_version`` of this schema.
SCHEMA_VERSION = 1
#: Status of a row: analysed, exceeded its time limit, or failed with a message.
STATUSES = ("ok", "timeout", "error")
FORMAT = "reconkin-catalogue"
_SQLITE_MAGIC = b"SQLite format 3\x00"

SCHEMA = f"""
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE structures (
    code             TEXT PRIMARY KEY,      -- e.g. 'R-90.R0.R90.R-90.R90.R0'
    model            TEXT NOT NULL,         -- 'cnc-r' or 'chain'
    n                INTEGER NOT NULL,      -- number of joints
    types            TEXT NOT NULL,         -- e.g. 'RRRRRR'
    twists           TEXT NOT NULL,         -- JSON array of twists in degrees
    family           TEXT,                  -- 'robot', 'cnc' (CNC-R GKM) or NULL
    status           TEXT NOT NULL CHECK (status IN ('ok', 'timeout', 'error')),
    generic_rank     INTEGER,               -- rank of the (6, n) Jacobian at a generic point
    ops_vector       INTEGER,               -- operations, vector method (base frame), after CSE
    ops_newton_euler INTEGER,               -- operations, Newton-Euler (end-effector frame)
    singularity      TEXT,                  -- JSON report of the singular conditions, or NULL
    singular_everywhere INTEGER,            -- 1: det J identically 0 (rank < 6 everywhere)
    singularity_complete INTEGER,           -- 1: all conditions found, 0: too large (see report)
    message          TEXT,                  -- why a row is 'timeout' or 'error'
    wall_time        REAL NOT NULL,         -- seconds spent on this structure
    time_limit       REAL NOT NULL,         -- the per-structure limit it ran under, seconds
    worker           TEXT,                  -- host:pid of the process that analysed it
    finished_at      TEXT NOT NULL,         -- UTC, ISO 8601
    CHECK (status != 'ok' OR (generic_rank IS NOT NULL AND ops_vector IS NOT NULL
                              AND ops_newton_euler IS NOT NULL AND singularity IS NOT NULL
                              AND singular_everywhere IS NOT NULL
                              AND singularity_complete IS NOT NULL))
);
CREATE TABLE singular_classes (
    code  TEXT NOT NULL REFERENCES structures(code) ON DELETE CASCADE,
    class TEXT NOT NULL,
    PRIMARY KEY (code, class)
);
CREATE INDEX structures_types ON structures(types);
CREATE INDEX structures_status ON structures(status);
CREATE INDEX singular_classes_class ON singular_classes(class);
PRAGMA application_id = {APPLICATION_ID};
PRAGMA user_version = {SCHEMA_VERSION};
"""

_COLUMNS = ("code", "model", "n", "types", "twists", "family", "status", "generic_rank",
            "ops_vector", "ops_newton_euler", "singularity", "singular_everywhere",
            "singularity_complete", "message", "wall_time", "time_limit", "worker",
            "finished_at")


def check_file(path: str | os.PathLike, create: bool) -> bool:
    """Check that ``path`` is a catalogue, or (with ``create``) may become one.

    Returns
    -------
    bool
        True if the file exists and is a catalogue already; False if it is to be
        created (missing, 0 bytes, or an empty SQLite database).

    Raises
    ------
    MachineError
        The file cannot be read, is not SQLite, or is another application's database;
        or it is missing and ``create`` is False.
    """
    p = Path(path)
    if p.is_dir():
        raise MachineError(f"{p}: is a directory, not a catalogue file")
    if not p.exists():
        if not create:
            raise MachineError(f"{p}: no such catalogue (build it with 'reconkin catalogue "
                               f"build --db {p}')")
        if not p.parent.is_dir():
            raise MachineError(f"{p}: directory {p.parent} does not exist")
        return False
    try:
        with open(p, "rb") as f:
            header = f.read(100)
    except OSError as exc:
        raise MachineError(f"{p}: cannot read it ({exc.strerror}); refusing to use it") from None
    if not header:
        if not create:
            raise MachineError(f"{p}: empty file, not a catalogue")
        return False
    if len(header) < 100 or not header.startswith(_SQLITE_MAGIC):
        raise MachineError(f"{p}: not a SQLite database, so not a reconkin catalogue; "
                           f"refusing to use it (it is left untouched)")
    app_id = int.from_bytes(header[68:72], "big")
    user_version = int.from_bytes(header[60:64], "big")
    if app_id == APPLICATION_ID:
        if user_version != SCHEMA_VERSION:
            raise MachineError(f"{p}: catalogue schema version {user_version}, this reconkin "
                               f"reads version {SCHEMA_VERSION}")
        return True
    if app_id == 0 and _is_empty_sqlite(p):
        if not create:
            raise MachineError(f"{p}: empty SQLite database, not a catalogue")
        return False
    raise MachineError(f"{p}: a SQLite database of another application (application_id "
                       f"{app_id:#x}), not a reconkin catalogue; refusing to use it "
                       f"(it is left untouched)")


def _is_empty_sqlite(p: Path) -> bool:
    try:
        con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True)
        try:
            (n,) = con.execute("SELECT count(*) FROM sqlite_master").fetchone()
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise MachineError(f"{p}: unreadable SQLite database ({exc}); refusing to use it") \
            from None
    return n == 0


def _statements(script: str) -> list[str]:
    """The complete SQL statements of ``script``, in order."""
    out, current = [], ""
    for line in script.splitlines(keepends=True):
        current += line
        if sqlite3.complete_statement(current):
            out.append(current.strip())
            current = ""
    if current.strip():
        raise ValueError(f"incomplete SQL statement: {current.strip()[:60]}")
    return out


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


class Catalogue:
    """An open catalogue file. Use :meth:`open`; a context manager that closes it.

    Attributes
    ----------
    path : Path
    meta : dict of str
        The ``meta`` table: ``format``, ``schema_version``, ``model``, ``template``
        (JSON of the :class:`GeometryTemplate`), ``created_at``, ``reconkin_version``.
    """

    def __init__(self, path: Path, con: sqlite3.Connection, readonly: bool) -> None:
        self.path = path
        self._con = con
        self.readonly = readonly
        self.meta = dict(con.execute("SELECT key, value FROM meta"))
        if self.meta.get("format") != FORMAT:
            con.close()
            raise MachineError(f"{path}: its meta table does not name the format {FORMAT!r}; "
                               f"refusing to use it")

    # --- opening -------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, create: bool = False, model: str = "cnc-r",
             template: GeometryTemplate = DEFAULT_TEMPLATE, readonly: bool = False
             ) -> "Catalogue":
        """Open (or with ``create`` make) a catalogue file.

        Parameters
        ----------
        path : path-like
        create : bool
            Make a new catalogue if ``path`` is missing or empty (see :func:`check_file`).
        model : {"cnc-r", "chain"}
            What a new catalogue holds; an existing one must hold the same (when
            ``create``).
        template : GeometryTemplate
            The geometry template of a new catalogue; an existing one must have been
            built with the same (when ``create``): rows of two templates never mix.
        readonly : bool
            Open for reading only (queries).

        Raises
        ------
        MachineError
            Foreign, unreadable or mismatched files (never modified).
        """
        p = Path(path)
        exists = check_file(p, create=create and not readonly)
        try:
            if readonly:
                con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True,
                                      isolation_level=None)
            else:
                con = sqlite3.connect(p, timeout=30, isolation_level=None)
                con.execute("PRAGMA foreign_keys = ON")
                if not exists:
                    cls._create(con, model, template)
        except sqlite3.Error as exc:
            raise MachineError(f"{p}: cannot open the catalogue ({exc})") from None
        cat = cls(p, con, readonly)
        if create and not readonly:
            cat._check_same(model, template)
        return cat

    @staticmethod
    def _create(con: sqlite3.Connection, model: str, template: GeometryTemplate) -> None:
        from .. import __version__
        con.execute("BEGIN IMMEDIATE")
        try:
            # another process may have created it between check_file and here
            if con.execute("SELECT count(*) FROM sqlite_master").fetchone()[0] == 0:
                for statement in _statements(SCHEMA):
                    con.execute(statement)
                con.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("format", FORMAT), ("schema_version", str(SCHEMA_VERSION)),
                    ("model", model), ("template", template.to_json()),
                    ("created_at", _now()), ("reconkin_version", __version__)])
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise

    def _check_same(self, model: str, template: GeometryTemplate) -> None:
        if self.meta.get("model") != model:
            raise MachineError(f"{self.path}: holds model {self.meta.get('model')!r}, "
                               f"not {model!r}")
        stored = GeometryTemplate.from_json(self.meta["template"])
        if stored != template:
            raise MachineError(f"{self.path}: was built with geometry template "
                               f"{stored.name!r} {stored.to_json()}, not {template.name!r} "
                               f"{template.to_json()}; use another --db")

    @property
    def template(self) -> GeometryTemplate:
        """The geometry template the rows were computed with."""
        return GeometryTemplate.from_json(self.meta["template"])

    def close(self) -> None:
        """Close the connection."""
        self._con.close()

    def __enter__(self) -> "Catalogue":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing -------------------------------------------------------------------
    def insert(self, records: Iterable[dict[str, Any]], time_limit: float,
               replace: bool = False) -> int:
        """Write analysis records in one transaction; return how many rows were added.

        Parameters
        ----------
        records : iterable of dict
            As returned by :func:`reconkin.catalogue.analyse` (plus ``worker``), or a
            ``timeout``/``error`` record with ``message``.
        time_limit : float
            The per-structure limit the records ran under (seconds), stored per row.
        replace : bool
            Replace a row already present (a retried structure); otherwise a present
            code is left as it is (idempotent).
        """
        if self.readonly:
            raise MachineError(f"{self.path}: opened read-only")
        rows, classes = [], []
        finished = _now()
        for r in records:
            if r["status"] not in STATUSES:
                raise MachineError(f"{r['code']}: unknown status {r['status']!r}")
            if r.get("family") is not None and r["family"] not in FAMILIES:
                raise MachineError(f"{r['code']}: unknown family {r['family']!r}")
            sing = r.get("singularity")
            rows.append((r["code"], r["model"], r["n"], r["types"], json.dumps(r["twists"]),
                         r.get("family"), r["status"], r.get("generic_rank"),
                         r.get("ops_vector"), r.get("ops_newton_euler"),
                         None if sing is None else json.dumps(sing, sort_keys=True),
                         None if sing is None else int(bool(sing["singular_everywhere"])),
                         None if sing is None else int(bool(sing["complete"])),
                         r.get("message"), float(r["wall_time"]), float(time_limit),
                         r.get("worker"), finished))
            classes.extend((r["code"], c) for c in r.get("classes") or ())
        con = self._con
        con.execute("BEGIN IMMEDIATE")
        try:
            if replace:
                con.executemany("DELETE FROM structures WHERE code = ?",
                                [(row[0],) for row in rows])
            added_before = con.total_changes
            con.executemany(f"INSERT OR IGNORE INTO structures ({', '.join(_COLUMNS)}) "
                            f"VALUES ({', '.join('?' * len(_COLUMNS))})", rows)
            added = con.total_changes - added_before
            con.executemany("INSERT OR IGNORE INTO singular_classes VALUES (?, ?)", classes)
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        return added

    # --- reading -------------------------------------------------------------------
    def codes(self, statuses: Iterable[str] | None = None) -> set[str]:
        """Codes present, optionally only those with one of ``statuses``."""
        if statuses is None:
            return {c for (c,) in self._con.execute("SELECT code FROM structures")}
        statuses = list(statuses)
        q = ("SELECT code FROM structures WHERE status IN "
             f"({', '.join('?' * len(statuses))})")
        return {c for (c,) in self._con.execute(q, statuses)}

    def counts(self) -> dict[str, int]:
        """Rows by status, e.g. ``{"ok": 3070, "timeout": 2}``."""
        return dict(self._con.execute(
            "SELECT status, count(*) FROM structures GROUP BY status ORDER BY status"))

    def get(self, code: str) -> dict[str, Any] | None:
        """The row of ``code`` as a dict (JSON columns decoded), or None."""
        rows = self._select("WHERE s.code = ?", [code])
        return rows[0] if rows else None

    def query(self, types: Iterable[str] | None = None, family: str | None = None,
              singularity_class: Iterable[str] | None = None,
              without_class: Iterable[str] | None = None, full_rank: bool = False,
              max_ops: int | None = None,
              ops_method: str = "vector", status: Iterable[str] | None = None,
              limit: int | None = None) -> list[dict[str, Any]]:
        """Rows matching every given filter, ordered by code.

        Parameters
        ----------
        types : iterable of str, optional
            Joint-type patterns (R, T or ``?`` per joint, a prefix of the joints:
            :func:`~reconkin.catalogue.structures.match_types`); a row matches any.
        family : {"robot", "cnc"}, optional
        singularity_class : iterable of str, optional
            Keep structures that have every one of these singularity classes.
        without_class : iterable of str, optional
            Keep structures whose singular conditions are complete (status ``ok``,
            ``singularity_complete``) and have none of these classes.
        full_rank : bool
            Keep only structures whose generic rank is ``min(6, n)`` (not singular
            everywhere).
        max_ops : int, optional
            Keep structures whose Jacobian by ``ops_method`` has at most this many
            operations.
        ops_method : {"vector", "newton-euler"}
        status : iterable of str, optional
            Keep these statuses (default: all).
        limit : int, optional
            At most this many rows.
        """
        where, args = [], []
        pats = list(types or [])
        for p in pats:
            if not p or any(c not in "RT?" for c in p):
                raise MachineError(f"--types {p!r}: expected letters R, T or ? (either)")
        if pats:
            where.append("(" + " OR ".join("s.types GLOB ?" for _ in pats) + ")")
            args += [p + "*" for p in pats]
        if family is not None:
            if family not in FAMILIES:
                raise MachineError(f"unknown family {family!r}: expected 'robot' or 'cnc'")
            where.append("s.family = ?")
            args.append(family)
        for cls in singularity_class or ():
            where.append("EXISTS (SELECT 1 FROM singular_classes c WHERE c.code = s.code "
                         "AND c.class = ?)")
            args.append(cls)
        for cls in without_class or ():
            where.append("s.status = 'ok' AND s.singularity_complete = 1 AND NOT EXISTS "
                         "(SELECT 1 FROM singular_classes c WHERE c.code = s.code "
                         "AND c.class = ?)")
            args.append(cls)
        if full_rank:
            where.append("s.generic_rank = min(6, s.n)")
        if max_ops is not None:
            column = {"vector": "ops_vector", "newton-euler": "ops_newton_euler"}.get(ops_method)
            if column is None:
                raise MachineError(f"unknown method {ops_method!r}: expected 'vector' or "
                                   f"'newton-euler'")
            where.append(f"s.{column} <= ?")
            args.append(int(max_ops))
        statuses = list(status or [])
        for st in statuses:
            if st not in STATUSES:
                raise MachineError(f"unknown status {st!r}: expected one of "
                                   f"{', '.join(STATUSES)}")
        if statuses:
            where.append(f"s.status IN ({', '.join('?' * len(statuses))})")
            args += statuses
        clause = ("WHERE " + " AND ".join(where)) if where else ""
        if limit is not None:
            clause += f" ORDER BY s.code LIMIT {int(limit)}"
        return self._select(clause, args)

    def _select(self, clause: str, args: list) -> list[dict[str, Any]]:
        cols = ", ".join(f"s.{c}" for c in _COLUMNS)
        sql = (f"SELECT {cols}, (SELECT json_group_array(class) FROM "
               f"(SELECT class FROM singular_classes c WHERE c.code = s.code ORDER BY class))"
               f" FROM structures s {clause}")
        if "ORDER BY" not in clause:
            sql += " ORDER BY s.code"
        out = []
        for row in self._con.execute(sql, args):
            d = dict(zip(_COLUMNS, row))
            d["twists"] = json.loads(d["twists"])
            d["singularity"] = None if d["singularity"] is None else json.loads(d["singularity"])
            d["classes"] = json.loads(row[-1])
            out.append(d)
        return out
