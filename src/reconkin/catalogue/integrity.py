"""Checks of a catalogue file that may come from a stranger, before it is used.

:func:`check_file` looks at a path before SQLite opens it: a FIFO, device or socket
is refused without blocking, a file that is not SQLite or is another application's
database is refused (and left untouched), a write-ahead-log file is refused, and so is
a file beside it — beside a missing file too — named like its journal that is not a
SQLite journal, or named like its write-ahead log (SQLite would delete either
silently, or apply the log). :func:`verify` checks an open connection (``PRAGMA quick_check``,
the tables, the ``meta`` table, no triggers), and :func:`sqlite_message` turns an
SQLite error into one line naming the file.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "c.sqlite")
>>> check_file(path, create=True)            # missing: to be created
False
>>> with open(path, "w") as f:
...     _ = f.write("hello")
>>> check_file(path, create=True)         # doctest: +ELLIPSIS
Traceback (most recent call last):
...
reconkin.errors.MachineError: ...: not a SQLite database, so not a reconkin catalogue; refusing to use it (it is left untouched)
"""

from __future__ import annotations

import os
import sqlite3
import stat
from dataclasses import dataclass
from pathlib import Path

from ..errors import MachineError
from ..support.files import file_kind
from .rows import short
from .schema import APPLICATION_ID, FORMAT, SCHEMA_VERSION, TABLES
from .structures import GeometryTemplate

__all__ = ["DatabaseKind", "CATALOGUE", "OpenDatabase", "check_file", "verify", "verify_common",
           "sqlite_message", "connect", "rollback"]

_SQLITE_MAGIC = b"SQLite format 3\x00"
_JOURNAL_MAGIC = bytes.fromhex("d9d505f920a163d7")


@dataclass(frozen=True)
class DatabaseKind:
    """What kind of reconkin SQLite file a path must be: its identity and its words.

    Attributes
    ----------
    noun : str
        Named in messages: ``"catalogue"``, ``"results database"``.
    application_id, schema_version : int
        ``PRAGMA application_id`` and ``PRAGMA user_version`` of the file.
    format : str
        The ``format`` its ``meta`` table names.
    tables : dict of str to tuple of str
        Columns each table must have (a file may have more).
    make : str
        The command that makes or completes a file, for messages (``{path}`` is
        replaced by the file).
    """

    noun: str
    application_id: int
    schema_version: int
    format: str
    tables: dict
    make: str


#: The configuration catalogue (:mod:`.schema`).
CATALOGUE = DatabaseKind("catalogue", APPLICATION_ID, SCHEMA_VERSION, FORMAT, TABLES,
                         "reconkin catalogue build --db {path}")


class OpenDatabase:
    """An open reconkin SQLite file of :attr:`kind`: a context manager that closes it,
    whose reads turn an SQLite error into one :class:`~reconkin.errors.MachineError`
    line naming the file. Subclasses set ``path``, ``_con`` and ``kind``."""

    kind: DatabaseKind = CATALOGUE
    path: Path
    _con: sqlite3.Connection

    def close(self) -> None:
        """Close the connection."""
        self._con.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _run(self, sql: str, args=()) -> list[tuple]:
        """All rows of one read; an SQLite error is one line naming the file."""
        try:
            return self._con.execute(sql, tuple(args)).fetchall()
        except (sqlite3.Error, UnicodeDecodeError) as exc:
            raise MachineError(sqlite_message(self.path, exc, f"cannot read the "
                                              f"{self.kind.noun}", self.kind)) from None


def check_file(path: str | os.PathLike, create: bool, kind: DatabaseKind = CATALOGUE) -> bool:
    """Check that ``path`` is a ``kind`` file (a catalogue), or (with ``create``) may become one.

    Looks at the file's header only (and at ``-journal`` and ``-wal`` files beside it,
    also when it is missing); nothing is written. A path that is not a regular file (a FIFO, a device, a socket) is refused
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
        like its journal that is not a SQLite journal, or one named like its
        write-ahead log; or it is missing and ``create`` is False.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise MachineError(f"{p}: a symbolic link to a missing file; refusing to use "
                               f"it") from None
        if not create:
            raise MachineError(f"{p}: no such {kind.noun} (build it with "
                               f"'{kind.make.format(path=p)}')") from None
        if not p.parent.is_dir():
            raise MachineError(f"{p}: directory {p.parent} does not exist") from None
        _check_journal(p, kind)
        return False
    except NotADirectoryError:
        raise MachineError(f"{p}: {p.parent} is not a folder") from None
    except OSError as exc:
        raise MachineError(f"{p}: cannot read it ({exc.strerror or exc}); refusing to use "
                           f"it") from None
    if stat.S_ISDIR(st.st_mode):
        raise MachineError(f"{p}: is a directory, not a {kind.noun} file")
    if not stat.S_ISREG(st.st_mode):
        raise MachineError(f"{p}: not a regular file ({file_kind(st.st_mode)}), not a "
                           f"{kind.noun}; refusing to use it")
    header = _read_head(p, 100, "cannot read it")
    if not header:
        if not create:
            raise MachineError(f"{p}: empty file, not a {kind.noun}")
        _check_journal(p, kind)
        return False
    if len(header) < 100 or not header.startswith(_SQLITE_MAGIC):
        raise MachineError(f"{p}: not a SQLite database, so not a reconkin {kind.noun}; "
                           f"refusing to use it (it is left untouched)")
    app_id = int.from_bytes(header[68:72], "big")
    user_version = int.from_bytes(header[60:64], "big")
    if app_id == kind.application_id:
        if user_version != kind.schema_version:
            raise MachineError(f"{p}: {kind.noun} schema version {user_version}, this "
                               f"reconkin reads version {kind.schema_version}")
        if header[18] == 2 or header[19] == 2:
            raise MachineError(f"{p}: the {kind.noun} uses write-ahead logging (WAL); this "
                               f"reconkin reads such files in rollback-journal mode (run "
                               f"\"sqlite3 {p} 'PRAGMA journal_mode=DELETE'\" to convert it)")
        _check_journal(p, kind)
        return True
    if app_id == 0 and _is_empty_sqlite(p):
        if not create:
            raise MachineError(f"{p}: empty SQLite database, not a {kind.noun}")
        _check_journal(p, kind)
        return False
    raise MachineError(f"{p}: a SQLite database of another application (application_id "
                       f"{app_id:#x}), not a reconkin {kind.noun}; refusing to use it "
                       f"(it is left untouched)")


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


def _check_journal(p: Path, kind: DatabaseKind = CATALOGUE) -> None:
    """Refuse a ``-journal`` file beside ``p`` that SQLite would otherwise delete, and
    any ``-wal`` file.

    A journal SQLite wrote starts with its magic number (a transaction in progress, or
    one interrupted: SQLite rolls it back) or, once finished, with zeros; anything else
    is not a SQLite journal and would be discarded silently by the next writer. A
    ``-wal`` file (reconkin never writes one) would make SQLite open ``p`` in
    write-ahead-log mode, apply the log's pages to it and delete it, or, for a missing
    or empty ``p``, delete it. (A ``-shm`` file is used only with a ``-wal`` file.)
    """
    wal = Path(f"{p}-wal")
    if os.path.lexists(wal):
        raise MachineError(f"{wal}: beside the {kind.noun} and named like its write-ahead "
                           f"log, which SQLite would apply to it or delete; refusing to use "
                           f"{p} (move {wal.name} away if it is not needed; nothing was "
                           f"changed)")
    j = Path(f"{p}-journal")
    try:
        st = os.lstat(j)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise MachineError(f"{j}: cannot read the {kind.noun}'s journal ({exc.strerror or exc});"
                           f" refusing to use {p}") from None
    if not stat.S_ISREG(st.st_mode):
        raise MachineError(f"{j}: beside the {kind.noun} and named like its journal, but not "
                           f"a regular file ({file_kind(st.st_mode)}); refusing to use {p}")
    head = _read_head(j, len(_JOURNAL_MAGIC), f"cannot read the {kind.noun}'s journal")
    if head and head != _JOURNAL_MAGIC and head.strip(b"\x00"):
        raise MachineError(f"{j}: beside the {kind.noun} and named like its journal, but not a "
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
        raise MachineError(sqlite_message(p, exc, "unreadable SQLite database")) from None
    return n == 0


def sqlite_message(p: Path, exc: Exception, what: str | None = None,
                   kind: DatabaseKind = CATALOGUE) -> str:
    """One line for an SQLite error (or undecodable text) in the ``kind`` file ``p``
    (``what``: default ``"cannot use the <noun>"``)."""
    what = what or f"cannot use the {kind.noun}"
    if isinstance(exc, UnicodeDecodeError):
        return (f"{p}: damaged {kind.noun}: text that is not UTF-8 ({exc.reason} at byte "
                f"{exc.start}); refusing to use it")
    name = getattr(exc, "sqlite_errorname", "") or ""
    text = " ".join(str(exc).split())[:200]
    if name == "SQLITE_READONLY_ROLLBACK":
        return (f"{p}: an interrupted write left {p.name}-journal to be rolled back, which "
                f"a read-only command does not do; '{kind.make.format(path=p)}' "
                f"(or any SQLite client) recovers the file")
    if name.startswith("SQLITE_CORRUPT") or name == "SQLITE_NOTADB" or any(
            w in text for w in ("malformed", "not a database", "unsupported file format",
                                "Could not decode")):
        return f"{p}: damaged SQLite database ({text}); refusing to use it"
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "locked" in text:
        return f"{p}: locked by another process ({text}); try again when it is done"
    if name.startswith("SQLITE_READONLY") or "readonly" in text:
        return f"{p}: cannot write the {kind.noun} ({text})"
    if name == "SQLITE_FULL":
        return f"{p}: cannot write the {kind.noun}: the disk is full ({text})"
    return f"{p}: {what} ({text})"



def verify_common(path: Path, con: sqlite3.Connection, readonly: bool,
                  kind: DatabaseKind) -> dict[str, str]:
    """Refuse a damaged file or one without the tables of ``kind``, before any use.

    Runs ``PRAGMA quick_check``, checks the tables and columns of ``kind.tables``, that
    the ``meta`` table is text and names ``kind.format`` and, unless ``readonly``, that
    the file has no triggers.

    Returns
    -------
    dict of str
        The ``meta`` table.

    Raises
    ------
    MachineError
        Naming the file and what is wrong with it.
    sqlite3.Error, UnicodeDecodeError
        The file could not be read (see :func:`sqlite_message`).
    """
    (problem,) = con.execute("PRAGMA quick_check(1)").fetchone()
    if problem != "ok":
        raise MachineError(f"{path}: damaged SQLite database (quick_check: "
                           f"{short(problem)}); refusing to use it")
    kinds = dict(con.execute("SELECT name, type FROM sqlite_master "
                             "WHERE type IN ('table', 'view')"))
    for table, columns in kind.tables.items():
        if kinds.get(table) != "table":
            raise MachineError(f"{path}: has no table {table!r}, so it is not a "
                               f"complete {kind.noun}; refusing to use it")
        have = {r[1] for r in con.execute(f"PRAGMA table_info({table})")}
        missing = [c for c in columns if c not in have]
        if missing:
            raise MachineError(f"{path}: table {table!r} has no column "
                               f"{', '.join(missing)}; refusing to use it")
    meta = {}
    for key, value in con.execute("SELECT key, value FROM meta"):
        if not isinstance(key, str) or not isinstance(value, str):
            raise MachineError(f"{path}: meta key {short(key)} has a value that is not "
                               f"text; refusing to use it")
        meta[key] = value
    if meta.get("format") != kind.format:
        raise MachineError(f"{path}: its meta table does not name the format "
                           f"{kind.format!r}; refusing to use it")
    if not readonly:
        (triggers,) = con.execute("SELECT count(*) FROM sqlite_master "
                                  "WHERE type = 'trigger'").fetchone()
        if triggers:
            raise MachineError(f"{path}: has triggers, which a {kind.noun} never has; "
                               f"refusing to write it")
    return meta


def verify(path: Path, con: sqlite3.Connection, readonly: bool) -> dict[str, str]:
    """Refuse a damaged file or one that is not a complete catalogue, before any use.

    :func:`verify_common` for a catalogue (it returns and raises the same), then the
    ``meta`` table's model and template.
    """
    meta = verify_common(path, con, readonly, CATALOGUE)
    if meta.get("model") not in ("cnc-r", "chain"):
        raise MachineError(f"{path}: meta model {short(meta.get('model'))} is not "
                           f"'cnc-r' or 'chain'; refusing to use it")
    try:
        GeometryTemplate.from_json(meta.get("template", ""))
    except MachineError as exc:
        raise MachineError(f"{path}: meta: {exc}") from None
    return meta


def connect(p: Path, exists: bool, readonly: bool, kind: DatabaseKind = CATALOGUE
            ) -> sqlite3.Connection:
    """Open the SQLite file ``p`` (checked by :func:`check_file`: ``exists`` is what it
    returned) in autocommit mode, untrusted schema; read-only, or read-write (creating
    a missing file), with foreign keys on.

    Raises
    ------
    MachineError
        One line naming the file.
    """
    try:
        if readonly:
            con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True,
                                  isolation_level=None)
        else:
            con = sqlite3.connect(f"{p.resolve().as_uri()}?mode=rw" if exists else p,
                                  uri=exists, timeout=30, isolation_level=None)
    except sqlite3.Error as exc:
        raise MachineError(sqlite_message(p, exc, f"cannot open the {kind.noun}", kind)) \
            from None
    try:
        con.execute("PRAGMA trusted_schema = OFF")
        if not readonly:
            con.execute("PRAGMA foreign_keys = ON")
    except sqlite3.Error as exc:
        con.close()
        raise MachineError(sqlite_message(p, exc, f"cannot open the {kind.noun}", kind)) \
            from None
    return con


def rollback(con: sqlite3.Connection) -> None:
    """Roll back the open transaction, if one is open (never raises for that)."""
    if con.in_transaction:
        try:
            con.execute("ROLLBACK")
        except sqlite3.Error:      # SQLite rolled back by itself (e.g. an I/O error)
            pass


def create_schema(con: sqlite3.Connection, schema: str, meta: list[tuple[str, str]]) -> None:
    """Create the tables of ``schema`` and its ``meta`` rows (with ``created_at`` and
    ``reconkin_version`` added) in one transaction, unless another process created
    the database between the file check and here; nothing is left half made."""
    from ..version import __version__
    from .schema import statements, timestamp
    con.execute("BEGIN IMMEDIATE")
    try:
        if con.execute("SELECT count(*) FROM sqlite_master").fetchone()[0] == 0:
            for statement in statements(schema):
                con.execute(statement)
            con.executemany("INSERT INTO meta VALUES (?, ?)", [
                *meta, ("created_at", timestamp()), ("reconkin_version", __version__)])
        con.execute("COMMIT")
    except BaseException:
        rollback(con)
        raise
