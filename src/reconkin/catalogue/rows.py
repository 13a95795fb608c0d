"""A catalogue row: an analysis record as the values of a row, and a row read back.

Rows are written by :meth:`.store.Catalogue.insert` (:func:`encode_record`) and every
row read is type-checked before it is used (:func:`decode_row`): a damaged or
hand-edited file is refused naming the row and the column, never half-read.

Examples
--------
>>> from pathlib import Path
>>> row, classes = encode_record({"code": "R0", "model": "chain", "n": 1, "types": "R",
...     "twists": [0], "family": None, "status": "timeout", "message": "too slow",
...     "wall_time": 1.0}, 1.0, "2024-01-01T00:00:00.000+00:00")
>>> decode_row(Path("c.sqlite"), row + ("[]",))["twists"], classes
([0], [])
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from ..errors import MachineError
from .schema import COLUMNS, STATUSES
from .structures import FAMILIES

__all__ = ["encode_record", "decode_row", "short", "BadRow"]

_CODE = re.compile(r"^[RT][+-]?\d{1,4}(\.[RT][+-]?\d{1,4}){0,11}$")


def encode_record(r: dict[str, Any], time_limit: float, finished: str
                  ) -> tuple[tuple, list[tuple[str, str]]]:
    """The ``structures`` row of an analysis record and its ``singular_classes`` rows
    (``time_limit``: the record's own, if it has one, as a second try has).

    Raises
    ------
    MachineError
        An unknown status or family.
    """
    if r["status"] not in STATUSES:
        raise MachineError(f"{r['code']}: unknown status {r['status']!r}")
    if r.get("family") is not None and r["family"] not in FAMILIES:
        raise MachineError(f"{r['code']}: unknown family {r['family']!r}")
    sing = r.get("singularity")
    row = (r["code"], r["model"], r["n"], r["types"], json.dumps(r["twists"]),
           r.get("family"), r["status"], r.get("generic_rank"),
           r.get("ops_vector"), r.get("ops_newton_euler"),
           None if r.get("ops_frames") is None else json.dumps(r["ops_frames"]),
           r.get("cheapest_frame"),
           None if sing is None else json.dumps(sing, sort_keys=True),
           None if sing is None else int(bool(sing["singular_everywhere"])),
           None if sing is None else int(bool(sing["complete"])),
           r.get("message"), float(r["wall_time"]), float(r.get("time_limit", time_limit)),
           r.get("worker"), finished)
    return row, [(r["code"], c) for c in r.get("classes") or ()]


def short(value: Any, limit: int = 60) -> str:
    """``repr`` of a value from the file, one line and at most ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class BadRow(Exception):
    """A value of a row does not have the schema's type (message: column and why)."""


def _json(text: Any, column: str) -> Any:
    if not isinstance(text, str):
        raise BadRow(f"{column}: expected JSON text, got {short(text)}")
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise BadRow(f"{column}: not valid JSON ({short(str(exc), 80)})") from None


def _integer(value: Any, column: str, nullable: bool = True) -> int | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise BadRow(f"{column}: expected an integer, got {short(value)}")
    return value


def _number(value: Any, column: str) -> float | None:
    """A real from the file; NULL and non-finite values (SQLite stores ±inf) are None."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadRow(f"{column}: expected a number, got {short(value)}")
    value = float(value)
    return value if math.isfinite(value) else None


def _text(value: Any, column: str, nullable: bool = True) -> str | None:
    if value is None and nullable:
        return None
    if not isinstance(value, str):
        raise BadRow(f"{column}: expected text, got {short(value)}")
    return value


def _check_singularity(sing: Any) -> None:
    """The keys of the singularity report that reconkin reads, with their types."""
    if not isinstance(sing, dict):
        raise BadRow(f"singularity: expected a JSON object, got {short(sing)}")
    for key, kinds in (("quantity", str), ("method", str), ("complete", (bool, int)),
                       ("singular_everywhere", (bool, int)), ("factors", list),
                       ("notes", list)):
        if key in sing and not isinstance(sing[key], kinds):
            raise BadRow(f"singularity: {key!r} has the wrong type ({short(sing[key])})")
    for key in ("complete", "singular_everywhere"):
        if key not in sing:
            raise BadRow(f"singularity: no {key!r}")
    if sing.get("determinant") is not None and not isinstance(sing["determinant"], str):
        raise BadRow(f"singularity: 'determinant' is not text ({short(sing['determinant'])})")
    sing.setdefault("determinant", None)
    sing.setdefault("factors", [])
    sing.setdefault("notes", [])
    for f in sing["factors"]:
        if not (isinstance(f, dict) and isinstance(f.get("condition"), str)
                and isinstance(f.get("class"), str) and isinstance(f.get("joints"), list)
                and all(isinstance(j, int) and not isinstance(j, bool)
                        for j in f["joints"])):
            raise BadRow(f"singularity: a factor is not a condition with its class and "
                          f"joints ({short(f)})")
    if not all(isinstance(n, str) for n in sing["notes"]):
        raise BadRow("singularity: a note is not text")


def decode_row(path: Path, row: tuple) -> dict[str, Any]:
    """A row of ``structures`` as a dict, JSON decoded and every value type-checked."""
    d = dict(zip(COLUMNS, row))
    code = d["code"]
    try:
        if not isinstance(code, str) or not _CODE.match(code):
            raise BadRow(f"code: not a structure code ({short(code)})")
        _text(d["model"], "model", nullable=False)
        _integer(d["n"], "n", nullable=False)
        types = _text(d["types"], "types", nullable=False)
        if not types or set(types) - set("RT"):
            raise BadRow(f"types: expected letters R and T, got {short(types)}")
        twists = _json(d["twists"], "twists")
        if not (isinstance(twists, list) and all(isinstance(t, int) and not isinstance(t, bool)
                                                 for t in twists)):
            raise BadRow(f"twists: expected a list of integers, got {short(twists)}")
        d["twists"] = twists
        if d["family"] is not None and d["family"] not in FAMILIES:
            raise BadRow(f"family: expected 'robot', 'cnc' or NULL, got {short(d['family'])}")
        if d["status"] not in STATUSES:
            raise BadRow(f"status: expected one of {', '.join(STATUSES)}, got "
                          f"{short(d['status'])}")
        for c in ("generic_rank", "ops_vector", "ops_newton_euler", "cheapest_frame",
                  "singular_everywhere", "singularity_complete"):
            _integer(d[c], c)
        if d["ops_frames"] is not None:
            frames = _json(d["ops_frames"], "ops_frames")
            if not (isinstance(frames, list) and len(frames) == d["n"] + 1 and all(
                    isinstance(k, int) and not isinstance(k, bool) for k in frames)):
                raise BadRow(f"ops_frames: expected {d['n'] + 1} integers (frames 0..n), "
                             f"got {short(frames)}")
            if d["cheapest_frame"] != frames.index(min(frames)):
                raise BadRow(f"cheapest_frame: {short(d['cheapest_frame'])} is not the "
                             f"frame of fewest operations in ops_frames")
            d["ops_frames"] = frames
        if d["singularity"] is not None:
            d["singularity"] = _json(d["singularity"], "singularity")
            _check_singularity(d["singularity"])
        for c in ("message", "worker", "finished_at"):
            _text(d[c], c)
        for c in ("wall_time", "time_limit"):
            d[c] = _number(d[c], c)
        classes = _json(row[-1], "singular_classes")
        if not (isinstance(classes, list) and all(isinstance(c, str) for c in classes)):
            raise BadRow(f"singular_classes: expected class names, got {short(classes)}")
        d["classes"] = classes
    except BadRow as exc:
        where = f"structure {code}" if isinstance(code, str) and len(code) < 80 else "a row"
        raise MachineError(f"{path}: {where}: column {exc}; the file is damaged or was "
                           f"edited by hand, refusing to use it") from None
    return d
