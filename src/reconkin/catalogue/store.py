"""The catalogue file: one SQLite database, a row per structure keyed by its code.

The schema (tables ``meta``, ``structures``, ``singular_classes``) is in :mod:`.schema`
and public (docs/catalogue.md), so that any SQLite client can ask questions.

A file is recognised as a catalogue by its SQLite header (``PRAGMA application_id`` is
:data:`APPLICATION_ID`, ``PRAGMA user_version`` is :data:`SCHEMA_VERSION`) and its
``meta`` table. Any other existing file is refused and never written: a file that is not
SQLite, a SQLite database of another application, an unreadable file. Only an empty
(0-byte) file or an empty SQLite database becomes a new catalogue. The checks of a file are in
:mod:`.integrity`, the values of a row in :mod:`.rows`; this module opens the file,
writes rows and answers queries.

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

import os
import sqlite3
from pathlib import Path
from typing import Any, Iterable

from ..errors import MachineError
from .integrity import (OpenDatabase, check_file, connect, create_schema, rollback,
                        sqlite_message, verify)
from .rows import decode_row, encode_record
from .schema import (APPLICATION_ID, COLUMNS, FORMAT, SCHEMA, SCHEMA_VERSION, STATUSES,
                     timestamp)
from .structures import DEFAULT_TEMPLATE, FAMILIES, GeometryTemplate

__all__ = ["Catalogue", "APPLICATION_ID", "SCHEMA_VERSION", "SCHEMA", "STATUSES",
           "check_file", "shipped_path"]

#: Largest value SQLite stores as an INTEGER.
_INT64_MAX = 2**63 - 1


def shipped_path() -> Path:
    """The catalogue that ships with reconkin: every structure of the CNC-R GKM analysed
    under the default (wrist-centre) template by ``reconkin catalogue build``; ``query``
    and ``show`` read it when no ``--db`` is given (never written)."""
    return Path(__file__).parent / "data" / "cnc-r-wrist-centre.sqlite"


#: The columns a list of rows shows as a table (``print``, notebooks); every key stays
#: in each row's dict.
ROW_COLUMNS = ("code", "types", "family", "status", "generic_rank", "ops_vector",
               "ops_newton_euler", "classes")


class Catalogue(OpenDatabase):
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
            self.meta = verify(path, con, readonly)
        except (sqlite3.Error, UnicodeDecodeError) as exc:
            con.close()
            raise MachineError(sqlite_message(path, exc)) from None
        except BaseException:
            con.close()
            raise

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
        con = connect(p, exists, readonly)
        try:
            if not readonly and not exists:
                cls._create(con, model, template)
        except sqlite3.Error as exc:
            con.close()
            raise MachineError(sqlite_message(p, exc, "cannot open the catalogue")) from None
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
        create_schema(con, SCHEMA, [("format", FORMAT),
                                    ("schema_version", str(SCHEMA_VERSION)),
                                    ("model", model), ("template", template.to_json())])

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
            The per-structure limit the records ran under (seconds), stored per row
            (a record with its own ``time_limit``, a second try, keeps that).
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
        finished = timestamp()
        for r in records:
            row, its_classes = encode_record(r, time_limit, finished)
            rows.append(row)
            classes.extend(its_classes)
        con = self._con
        try:
            con.execute("BEGIN IMMEDIATE")
            try:
                if replace:
                    con.executemany("DELETE FROM structures WHERE code = ?",
                                    [(row[0],) for row in rows])
                added_before = con.total_changes
                con.executemany(f"INSERT OR IGNORE INTO structures ({', '.join(COLUMNS)}) "
                                f"VALUES ({', '.join('?' * len(COLUMNS))})", rows)
                added = con.total_changes - added_before
                con.executemany("INSERT OR IGNORE INTO singular_classes VALUES (?, ?)",
                                classes)
                con.execute("COMMIT")
            except BaseException:
                # an interrupt may come after COMMIT finished: roll back only what is open
                rollback(con)
                raise
        except sqlite3.Error as exc:
            raise MachineError(sqlite_message(self.path, exc, "cannot write the catalogue")) \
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
        ops_method : {"vector", "newton-euler", "cheapest-frame"}
            The vector method's count in the base frame, Newton–Euler's in the
            end-effector frame, or the vector method's in the structure's cheapest DH
            frame (``ops_frames[cheapest_frame]``).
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
            column = {"vector": "s.ops_vector", "newton-euler": "s.ops_newton_euler",
                      "cheapest-frame": "json_extract(s.ops_frames, '$[' || "
                                        "s.cheapest_frame || ']')"}.get(ops_method)
            if column is None:
                raise MachineError(f"unknown method {ops_method!r}: expected 'vector', "
                                   f"'newton-euler' or 'cheapest-frame'")
            where.append(f"{column} <= ?")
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
        cols = ", ".join(f"s.{c}" for c in COLUMNS)
        sql = (f"SELECT {cols}, (SELECT json_group_array(class) FROM "
               f"(SELECT class FROM singular_classes c WHERE c.code = s.code ORDER BY class))"
               f" FROM structures s {clause}")
        if "ORDER BY" not in clause:
            sql += " ORDER BY s.code"
        from ..support.display import Records
        return Records([decode_row(self.path, row) for row in self._run(sql, args)],
                       columns=ROW_COLUMNS, title=f"{self.path.name}: structures")

