"""The catalogue's schema: the SQL that makes a new file, its identity and its columns.

The schema is public (docs/catalogue.md) so that any SQLite client can ask questions::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- format, schema, model, template
    structures(code TEXT PRIMARY KEY, model, n, types, twists, family, status,
               generic_rank, ops_vector, ops_newton_euler, ops_frames,
               cheapest_frame, singularity, singular_everywhere,
               singularity_complete, message, wall_time, time_limit, worker,
               finished_at)
    singular_classes(code, class)                   -- one row per class of a structure

A file is recognised as a catalogue by its SQLite header (``PRAGMA application_id`` is
:data:`APPLICATION_ID`, ``PRAGMA user_version`` is :data:`SCHEMA_VERSION`) and its
``meta`` table (:data:`FORMAT`); :mod:`.integrity` checks that, :mod:`.store` reads and
writes the rows.

Examples
--------
>>> statements(SCHEMA)[0].split("(")[0]
'CREATE TABLE meta '
>>> len(COLUMNS), STATUSES
(20, ('ok', 'timeout', 'error'))
"""

from __future__ import annotations

import datetime as _dt
import sqlite3

__all__ = ["APPLICATION_ID", "SCHEMA_VERSION", "STATUSES", "FORMAT", "SCHEMA", "COLUMNS",
           "TABLES", "statements", "timestamp"]

#: ``PRAGMA application_id`` of a catalogue: the ASCII bytes "RKCT".
APPLICATION_ID = int.from_bytes(b"RKCT", "big")
#: ``PRAGMA user_version`` of this schema.
SCHEMA_VERSION = 2
#: Status of a row: analysed, exceeded its time limit, or failed with a message.
STATUSES = ("ok", "timeout", "error")
#: The ``format`` a catalogue's ``meta`` table names.
FORMAT = "reconkin-catalogue"

#: The SQL that makes a new catalogue (run by :meth:`.store.Catalogue.open`).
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
    ops_frames       TEXT,                  -- JSON: operations, vector method, in DH frames 0..n
    cheapest_frame   INTEGER,               -- the frame k of fewest of them (the lowest if tied)
    singularity      TEXT,                  -- JSON report of the singular conditions, or NULL
    singular_everywhere INTEGER,            -- 1: det J identically 0 (rank < 6 everywhere)
    singularity_complete INTEGER,           -- 1: all conditions found, 0: too large (see report)
    message          TEXT,                  -- why a row is 'timeout' or 'error'
    wall_time        REAL NOT NULL,         -- seconds spent on this structure
    time_limit       REAL NOT NULL,         -- the per-structure limit it ran under, seconds
    worker           TEXT,                  -- host:pid of the process that analysed it
    finished_at      TEXT NOT NULL,         -- UTC, ISO 8601
    CHECK (status != 'ok' OR (generic_rank IS NOT NULL AND ops_vector IS NOT NULL
                              AND ops_newton_euler IS NOT NULL AND ops_frames IS NOT NULL
                              AND cheapest_frame IS NOT NULL AND singularity IS NOT NULL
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

#: Columns of ``structures``, in the order rows are written and read.
COLUMNS = ("code", "model", "n", "types", "twists", "family", "status", "generic_rank",
           "ops_vector", "ops_newton_euler", "ops_frames", "cheapest_frame", "singularity",
           "singular_everywhere", "singularity_complete", "message", "wall_time",
           "time_limit", "worker",
           "finished_at")


def statements(script: str) -> list[str]:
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


def timestamp() -> str:
    """Now, UTC, ISO 8601 to the millisecond (``finished_at``, ``created_at``)."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


#: Columns of each table that a catalogue must have (a file may have more).
TABLES = {"meta": ("key", "value"), "structures": COLUMNS,
          "singular_classes": ("code", "class")}
