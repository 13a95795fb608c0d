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
import math
import os
import re
import sqlite3
import stat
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
_JOURNAL_MAGIC = bytes.fromhex("d9d505f920a163d7")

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

    Looks at the file's header only (and at a ``-journal`` file beside it); nothing is
    written. A path that is not a regular file (a FIFO, a device, a socket) is refused
    before it is opened.

    Returns
    -------
    bool
        True if the file exists and is a catalogue already; False if it is to be
        created (missing, 0 bytes, or an empty SQLite database).

    Raises
    ------
    MachineError
        The file cannot be read, is not a regular file, is not SQLite, is another
        application's database, uses write-ahead logging, or has a file beside it named
        like its journal that is not a SQLite journal; or it is missing and ``create``
        is False.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise MachineError(f"{p}: a symbolic link to a missing file; refusing to use "
                               f"it") from None
        if not create:
            raise MachineError(f"{p}: no such catalogue (build it with 'reconkin catalogue "
                               f"build --db {p}')") from None
        if not p.parent.is_dir():
            raise MachineError(f"{p}: directory {p.parent} does not exist") from None
        return False
    except NotADirectoryError:
        raise MachineError(f"{p}: {p.parent} is not a folder") from None
    except OSError as exc:
        raise MachineError(f"{p}: cannot read it ({exc.strerror or exc}); refusing to use "
                           f"it") from None
    if stat.S_ISDIR(st.st_mode):
        raise MachineError(f"{p}: is a directory, not a catalogue file")
    if not stat.S_ISREG(st.st_mode):
        raise MachineError(f"{p}: not a regular file ({_kind(st.st_mode)}), not a "
                           f"catalogue; refusing to use it")
    header = _read_head(p, 100, "cannot read it")
    if not header:
        if not create:
            raise MachineError(f"{p}: empty file, not a catalogue")
        _check_journal(p)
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
        if header[18] == 2 or header[19] == 2:
            raise MachineError(f"{p}: the catalogue uses write-ahead logging (WAL); this "
                               f"reconkin reads catalogues in rollback-journal mode (run "
                               f"\"sqlite3 {p} 'PRAGMA journal_mode=DELETE'\" to convert it)")
        _check_journal(p)
        return True
    if app_id == 0 and _is_empty_sqlite(p):
        if not create:
            raise MachineError(f"{p}: empty SQLite database, not a catalogue")
        _check_journal(p)
        return False
    raise MachineError(f"{p}: a SQLite database of another application (application_id "
                       f"{app_id:#x}), not a reconkin catalogue; refusing to use it "
                       f"(it is left untouched)")


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISLNK, "a link")):
        if test(mode):
            return name
    return "not a regular file"


def _read_head(p: Path, size: int, what: str) -> bytes:
    """The first ``size`` bytes of a regular file, never blocking on a FIFO."""
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):     # replaced since it was checked
                raise MachineError(f"{p}: not a regular file; refusing to use it")
            return os.read(fd, size)
        finally:
            os.close(fd)
    except OSError as exc:
        raise MachineError(f"{p}: {what} ({exc.strerror or exc}); refusing to use "
                           f"it") from None


def _check_journal(p: Path) -> None:
    """Refuse a ``-journal`` file beside ``p`` that SQLite would otherwise delete.

    A journal SQLite wrote starts with its magic number (a transaction in progress, or
    one interrupted: SQLite rolls it back) or, once finished, with zeros; anything else
    is not a SQLite journal and would be discarded silently by the next writer.
    """
    j = Path(f"{p}-journal")
    try:
        st = os.lstat(j)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise MachineError(f"{j}: cannot read the catalogue's journal ({exc.strerror or exc});"
                           f" refusing to use {p}") from None
    if not stat.S_ISREG(st.st_mode):
        raise MachineError(f"{j}: beside the catalogue and named like its journal, but not "
                           f"a regular file ({_kind(st.st_mode)}); refusing to use {p}")
    head = _read_head(j, len(_JOURNAL_MAGIC), "cannot read the catalogue's journal")
    if head and head != _JOURNAL_MAGIC and head.strip(b"\x00"):
        raise MachineError(f"{j}: beside the catalogue and named like its journal, but not a "
                           f"SQLite journal; refusing to use {p} (move {j.name} away if it "
                           f"is not needed; nothing was changed)")


def _is_empty_sqlite(p: Path) -> bool:
    try:
        con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True)
        try:
            (n,) = con.execute("SELECT count(*) FROM sqlite_master").fetchone()
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise MachineError(_sqlite_message(p, exc, "unreadable SQLite database")) from None
    return n == 0


def _sqlite_message(p: Path, exc: Exception, what: str = "cannot use the catalogue"
                    ) -> str:
    """One line for an SQLite error (or undecodable text) in the catalogue ``p``."""
    if isinstance(exc, UnicodeDecodeError):
        return (f"{p}: damaged catalogue: text that is not UTF-8 ({exc.reason} at byte "
                f"{exc.start}); refusing to use it")
    name = getattr(exc, "sqlite_errorname", "") or ""
    text = " ".join(str(exc).split())[:200]
    if name == "SQLITE_READONLY_ROLLBACK":
        return (f"{p}: an interrupted write left {p.name}-journal to be rolled back, which "
                f"a read-only command does not do; 'reconkin catalogue build --db {p}' "
                f"(or any SQLite client) recovers the file")
    if name.startswith("SQLITE_CORRUPT") or name == "SQLITE_NOTADB" or any(
            w in text for w in ("malformed", "not a database", "unsupported file format",
                                "Could not decode")):
        return f"{p}: damaged SQLite database ({text}); refusing to use it"
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "locked" in text:
        return f"{p}: locked by another process ({text}); try again when it is done"
    if name.startswith("SQLITE_READONLY") or "readonly" in text:
        return f"{p}: cannot write the catalogue ({text})"
    if name == "SQLITE_FULL":
        return f"{p}: cannot write the catalogue: the disk is full ({text})"
    return f"{p}: {what} ({text})"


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


#: Columns of each table that a catalogue must have (a file may have more).
_TABLES = {"meta": ("key", "value"), "structures": _COLUMNS,
           "singular_classes": ("code", "class")}
_CODE = re.compile(r"^[RT][+-]?\d{1,4}(\.[RT][+-]?\d{1,4}){0,11}$")
#: Largest value SQLite stores as an INTEGER.
_INT64_MAX = 2**63 - 1


class Catalogue:
    """An open catalogue file. Use :meth:`open`; a context manager that closes it.

    Every SQLite error on the file becomes one :class:`~reconkin.errors.MachineError`
    line naming it, and a row whose values do not have the schema's types (a damaged
    or hand-edited file) is refused when it is read, naming the row and the column.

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
        try:
            self._verify()
        except (sqlite3.Error, UnicodeDecodeError) as exc:
            con.close()
            raise MachineError(_sqlite_message(path, exc)) from None
        except BaseException:
            con.close()
            raise

    def _verify(self) -> None:
        """Refuse a damaged file or one without the catalogue's tables, before any use."""
        path, con = self.path, self._con
        (problem,) = con.execute("PRAGMA quick_check(1)").fetchone()
        if problem != "ok":
            raise MachineError(f"{path}: damaged SQLite database (quick_check: "
                               f"{_short(problem)}); refusing to use it")
        kinds = dict(con.execute("SELECT name, type FROM sqlite_master "
                                 "WHERE type IN ('table', 'view')"))
        for table, columns in _TABLES.items():
            if kinds.get(table) != "table":
                raise MachineError(f"{path}: has no table {table!r}, so it is not a "
                                   f"complete catalogue; refusing to use it")
            have = {r[1] for r in con.execute(f"PRAGMA table_info({table})")}
            missing = [c for c in columns if c not in have]
            if missing:
                raise MachineError(f"{path}: table {table!r} has no column "
                                   f"{', '.join(missing)}; refusing to use it")
        meta = {}
        for key, value in con.execute("SELECT key, value FROM meta"):
            if not isinstance(key, str) or not isinstance(value, str):
                raise MachineError(f"{path}: meta key {_short(key)} has a value that is not "
                                   f"text; refusing to use it")
            meta[key] = value
        if meta.get("format") != FORMAT:
            raise MachineError(f"{path}: its meta table does not name the format {FORMAT!r}; "
                               f"refusing to use it")
        if meta.get("model") not in ("cnc-r", "chain"):
            raise MachineError(f"{path}: meta model {_short(meta.get('model'))} is not "
                               f"'cnc-r' or 'chain'; refusing to use it")
        try:
            GeometryTemplate.from_json(meta.get("template", ""))
        except MachineError as exc:
            raise MachineError(f"{path}: meta: {exc}") from None
        self.meta = meta
        if not self.readonly:
            (triggers,) = con.execute("SELECT count(*) FROM sqlite_master "
                                      "WHERE type = 'trigger'").fetchone()
            if triggers:
                raise MachineError(f"{path}: has triggers, which a catalogue never has; "
                                   f"refusing to write it")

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
            Foreign, unreadable, damaged (``PRAGMA quick_check``), incomplete or
            mismatched files (never modified).
        """
        p = Path(path)
        exists = check_file(p, create=create and not readonly)
        try:
            if readonly:
                con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True,
                                      isolation_level=None)
            else:
                con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=rw" if exists else p,
                                      uri=exists, timeout=30, isolation_level=None)
        except sqlite3.Error as exc:
            raise MachineError(_sqlite_message(p, exc, "cannot open the catalogue")) from None
        try:
            con.execute("PRAGMA trusted_schema = OFF")
            if not readonly:
                con.execute("PRAGMA foreign_keys = ON")
                if not exists:
                    cls._create(con, model, template)
        except sqlite3.Error as exc:
            con.close()
            raise MachineError(_sqlite_message(p, exc, "cannot open the catalogue")) from None
        except BaseException:
            con.close()
            raise
        cat = cls(p, con, readonly)
        if create and not readonly:
            try:
                cat._check_same(model, template)
            except BaseException:
                cat.close()
                raise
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
            _rollback(con)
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

    def _run(self, sql: str, args: Iterable = ()) -> list[tuple]:
        """All rows of one read; an SQLite error is one line naming the file."""
        try:
            return self._con.execute(sql, tuple(args)).fetchall()
        except (sqlite3.Error, UnicodeDecodeError) as exc:
            raise MachineError(_sqlite_message(self.path, exc, "cannot read the catalogue")) \
                from None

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

        Raises
        ------
        MachineError
            The file cannot be written (read-only, locked, disk full, damaged); nothing
            of this call is written then.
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
        try:
            con.execute("BEGIN IMMEDIATE")
            try:
                if replace:
                    con.executemany("DELETE FROM structures WHERE code = ?",
                                    [(row[0],) for row in rows])
                added_before = con.total_changes
                con.executemany(f"INSERT OR IGNORE INTO structures ({', '.join(_COLUMNS)}) "
                                f"VALUES ({', '.join('?' * len(_COLUMNS))})", rows)
                added = con.total_changes - added_before
                con.executemany("INSERT OR IGNORE INTO singular_classes VALUES (?, ?)",
                                classes)
                con.execute("COMMIT")
            except BaseException:
                # an interrupt may come after COMMIT finished: roll back only what is open
                _rollback(con)
                raise
        except sqlite3.Error as exc:
            raise MachineError(_sqlite_message(self.path, exc, "cannot write the catalogue")) \
                from None
        return added

    # --- reading -------------------------------------------------------------------
    def codes(self, statuses: Iterable[str] | None = None) -> set[str]:
        """Codes present, optionally only those with one of ``statuses``."""
        if statuses is None:
            rows = self._run("SELECT code FROM structures")
        else:
            statuses = list(statuses)
            rows = self._run("SELECT code FROM structures WHERE status IN "
                             f"({', '.join('?' * len(statuses))})", statuses)
        return {c for (c,) in rows}

    def counts(self, codes: Iterable[str] | None = None) -> dict[str, int]:
        """Rows by status, e.g. ``{"ok": 3070, "timeout": 2}``; with ``codes``, of those."""
        if codes is None:
            return dict(self._run("SELECT status, count(*) FROM structures GROUP BY status "
                                  "ORDER BY status"))
        wanted = set(codes)
        out: dict[str, int] = {}
        for code, status in self._run("SELECT code, status FROM structures"):
            if code in wanted:
                out[status] = out.get(status, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: str(kv[0])))

    def __len__(self) -> int:
        (n,) = self._run("SELECT count(*) FROM structures")[0]
        return n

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
            operations (any integer; beyond SQLite's 64-bit range it bounds nothing).
        ops_method : {"vector", "newton-euler"}
        status : iterable of str, optional
            Keep these statuses (default: all).
        limit : int, optional
            At most this many rows (0 or more).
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
            args.append(max(-_INT64_MAX - 1, min(_INT64_MAX, int(max_ops))))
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
            if int(limit) < 0:
                raise MachineError(f"--limit must be 0 or more, got {limit}")
            clause += f" ORDER BY s.code LIMIT {min(int(limit), _INT64_MAX)}"
        return self._select(clause, args)

    def _select(self, clause: str, args: list) -> list[dict[str, Any]]:
        cols = ", ".join(f"s.{c}" for c in _COLUMNS)
        sql = (f"SELECT {cols}, (SELECT json_group_array(class) FROM "
               f"(SELECT class FROM singular_classes c WHERE c.code = s.code ORDER BY class))"
               f" FROM structures s {clause}")
        if "ORDER BY" not in clause:
            sql += " ORDER BY s.code"
        return [_decode_row(self.path, row) for row in self._run(sql, args)]


def _rollback(con: sqlite3.Connection) -> None:
    """Roll back the open transaction, if one is open (never raises for that)."""
    if con.in_transaction:
        try:
            con.execute("ROLLBACK")
        except sqlite3.Error:      # SQLite rolled back by itself (e.g. an I/O error)
            pass


def _short(value: Any, limit: int = 60) -> str:
    """``repr`` of a value from the file, one line and at most ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class _BadRow(Exception):
    """A value of a row does not have the schema's type (message: column and why)."""


def _json(text: Any, column: str) -> Any:
    if not isinstance(text, str):
        raise _BadRow(f"{column}: expected JSON text, got {_short(text)}")
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise _BadRow(f"{column}: not valid JSON ({_short(str(exc), 80)})") from None


def _integer(value: Any, column: str, nullable: bool = True) -> int | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise _BadRow(f"{column}: expected an integer, got {_short(value)}")
    return value


def _number(value: Any, column: str) -> float | None:
    """A real from the file; NULL and non-finite values (SQLite stores ±inf) are None."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _BadRow(f"{column}: expected a number, got {_short(value)}")
    value = float(value)
    return value if math.isfinite(value) else None


def _text(value: Any, column: str, nullable: bool = True) -> str | None:
    if value is None and nullable:
        return None
    if not isinstance(value, str):
        raise _BadRow(f"{column}: expected text, got {_short(value)}")
    return value


def _check_singularity(sing: Any) -> None:
    """The keys of the singularity report that reconkin reads, with their types."""
    if not isinstance(sing, dict):
        raise _BadRow(f"singularity: expected a JSON object, got {_short(sing)}")
    for key, kinds in (("quantity", str), ("method", str), ("complete", (bool, int)),
                       ("singular_everywhere", (bool, int)), ("factors", list),
                       ("notes", list)):
        if key in sing and not isinstance(sing[key], kinds):
            raise _BadRow(f"singularity: {key!r} has the wrong type ({_short(sing[key])})")
    for key in ("complete", "singular_everywhere"):
        if key not in sing:
            raise _BadRow(f"singularity: no {key!r}")
    if sing.get("determinant") is not None and not isinstance(sing["determinant"], str):
        raise _BadRow(f"singularity: 'determinant' is not text ({_short(sing['determinant'])})")
    sing.setdefault("determinant", None)
    sing.setdefault("factors", [])
    sing.setdefault("notes", [])
    for f in sing["factors"]:
        if not (isinstance(f, dict) and isinstance(f.get("condition"), str)
                and isinstance(f.get("class"), str) and isinstance(f.get("joints"), list)
                and all(isinstance(j, int) and not isinstance(j, bool)
                        for j in f["joints"])):
            raise _BadRow(f"singularity: a factor is not a condition with its class and "
                          f"joints ({_short(f)})")
    if not all(isinstance(n, str) for n in sing["notes"]):
        raise _BadRow("singularity: a note is not text")


def _decode_row(path: Path, row: tuple) -> dict[str, Any]:
    """A row of ``structures`` as a dict, JSON decoded and every value type-checked."""
    d = dict(zip(_COLUMNS, row))
    code = d["code"]
    try:
        if not isinstance(code, str) or not _CODE.match(code):
            raise _BadRow(f"code: not a structure code ({_short(code)})")
        _text(d["model"], "model", nullable=False)
        _integer(d["n"], "n", nullable=False)
        types = _text(d["types"], "types", nullable=False)
        if not types or set(types) - set("RT"):
            raise _BadRow(f"types: expected letters R and T, got {_short(types)}")
        twists = _json(d["twists"], "twists")
        if not (isinstance(twists, list) and all(isinstance(t, int) and not isinstance(t, bool)
                                                 for t in twists)):
            raise _BadRow(f"twists: expected a list of integers, got {_short(twists)}")
        d["twists"] = twists
        if d["family"] is not None and d["family"] not in FAMILIES:
            raise _BadRow(f"family: expected 'robot', 'cnc' or NULL, got {_short(d['family'])}")
        if d["status"] not in STATUSES:
            raise _BadRow(f"status: expected one of {', '.join(STATUSES)}, got "
                          f"{_short(d['status'])}")
        for c in ("generic_rank", "ops_vector", "ops_newton_euler", "singular_everywhere",
                  "singularity_complete"):
            _integer(d[c], c)
        if d["singularity"] is not None:
            d["singularity"] = _json(d["singularity"], "singularity")
            _check_singularity(d["singularity"])
        for c in ("message", "worker", "finished_at"):
            _text(d[c], c)
        for c in ("wall_time", "time_limit"):
            d[c] = _number(d[c], c)
        classes = _json(row[-1], "singular_classes")
        if not (isinstance(classes, list) and all(isinstance(c, str) for c in classes)):
            raise _BadRow(f"singular_classes: expected class names, got {_short(classes)}")
        d["classes"] = classes
    except _BadRow as exc:
        where = f"structure {code}" if isinstance(code, str) and len(code) < 80 else "a row"
        raise MachineError(f"{path}: {where}: column {exc}; the file is damaged or was "
                           f"edited by hand, refusing to use it") from None
    return d
