"""``reconkin catalogue``: build the configuration catalogue, ask it questions.

``build`` analyses every structure of the CNC-R GKM (or a filtered subset) into one
SQLite file, resumably; ``query`` lists the structures that match filters; ``show``
prints one structure's row. The file's schema is public (docs/catalogue.md).

Exit status: 0; 1 when ``build`` leaves selected structures stored as ``timeout`` or
``error``, or not stored because the machine failed (its last line says so, and which
``--retry`` analyses them again); 2 for bad
input — a refused file (foreign, damaged, special, read-only for ``build``) or option —
in one line; 130 after Ctrl-C, in one line saying what the catalogue holds.
``--json`` output is strict JSON: ``null`` for numbers that are not finite.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from ...support.display import one_line
from ...errors import MachineError

__all__ = ["NAME", "HELP", "add_arguments", "run"]

NAME = "catalogue"
HELP = "the configuration catalogue of the CNC-R GKM: build, query, show"
DEFAULT_DB = "reconkin-catalogue.sqlite"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    _build_arguments(sub)
    _query_arguments(sub)
    s = sub.add_parser("show", help="one structure's row",
                       description="Print the catalogue row of one structure.")
    s.add_argument("code", metavar="CODE", help="structure code, e.g. R-90.R0.R90.R-90.R90.R0")
    _db(s)
    s.add_argument("--json", action="store_true", help="print JSON")


def _build_arguments(sub) -> None:
    """The options of ``catalogue build``."""
    from ...catalogue.store import STATUSES
    from ...catalogue.structures import FAMILIES, TEMPLATES
    from ...catalogue.sweep import DEFAULT_CONNECT_TIMEOUT, DEFAULT_TIME_LIMIT
    b = sub.add_parser("build", help="analyse the structures into the catalogue (resumable)",
                       description="Analyse every structure of the CNC-R GKM (or those the "
                       "filters select) with symbolic geometry and store a row per structure. "
                       "Run it again after an interruption: it does only what is missing. "
                       "Exit status 1 when selected structures are stored as timeout or "
                       "error (see --retry).")
    _db(b, shipped=False)
    b.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: all cores); with --dask local, its size")
    b.add_argument("--dask", metavar="ADDRESS|local",
                   help="run on a Dask cluster: a scheduler address, or 'local' for a "
                   "LocalCluster on this machine")
    b.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT, metavar="S",
                   help=f"seconds per structure before it is stored as 'timeout' "
                   f"(default {DEFAULT_TIME_LIMIT:g})")
    b.add_argument("--connect-timeout", type=float, default=None,
                   metavar="S", help=f"with --dask: seconds to wait for the scheduler "
                   f"(default {DEFAULT_CONNECT_TIMEOUT:g})")
    _filters(b, FAMILIES)
    b.add_argument("--limit", type=int, metavar="N", help="only the first N selected structures")
    b.add_argument("--template", choices=sorted(TEMPLATES), default="wrist-centre",
                   help="geometry template: 'wrist-centre' (every DH value a symbol but "
                   "a4 = a5 = d5 = 0, the default) or 'general' (no zeros)")
    b.add_argument("--retry", action="append", choices=[s for s in STATUSES if s != "ok"],
                   default=[], help="analyse again the rows with this status (repeatable)")
    b.add_argument("--no-progress", action="store_true",
                   help="no progress bar (on a terminal) or progress lines (elsewhere)")
    b.add_argument("--json", action="store_true", help="print the summary as JSON")


def _query_arguments(sub) -> None:
    """The options of ``catalogue query``."""
    from ...catalogue.store import STATUSES
    from ...catalogue.structures import FAMILIES
    q = sub.add_parser("query", help="list the structures that match filters",
                       description="List the catalogue's structures that match every filter "
                       "given. No match is an empty result (exit status 0).")
    _db(q)
    _filters(q, FAMILIES)
    q.add_argument("--singularity-class", action="append", metavar="CLASS",
                   help="structures having this class of singularity (repeatable: all of them)")
    q.add_argument("--no-singularity-class", action="append", metavar="CLASS",
                   help="structures whose singular conditions are complete and have no "
                   "condition of this class (repeatable)")
    q.add_argument("--full-rank", action="store_true",
                   help="only structures of full generic rank (not singular everywhere)")
    q.add_argument("--max-ops", type=int, metavar="N",
                   help="structures whose Jacobian has at most N operations")
    q.add_argument("--ops-method", choices=("vector", "newton-euler", "cheapest-frame"),
                   default=None,
                   help="with --max-ops: the count it bounds: the vector method's (base "
                   "frame, the default), Newton-Euler's, or the vector method's in the "
                   "structure's cheapest DH frame")
    q.add_argument("--status", action="append", choices=STATUSES,
                   help="only rows with this status (repeatable)")
    q.add_argument("--limit", type=int, metavar="N", help="at most N rows")
    q.add_argument("--json", action="store_true", help="print JSON")


def _db(p: argparse.ArgumentParser, shipped: bool = True) -> None:
    """``--db``: for query and show, default the catalogue shipped with reconkin; for
    build (``shipped=False``), default :data:`DEFAULT_DB` in the current folder."""
    if shipped:
        p.add_argument("--db", default=None, metavar="FILE",
                       help="the catalogue file (default: the one shipped with reconkin, "
                       "every structure under the wrist-centre template)")
    else:
        p.add_argument("--db", default=DEFAULT_DB, metavar="FILE",
                       help=f"the catalogue file to make or complete (default {DEFAULT_DB})")


def _filters(p: argparse.ArgumentParser, families) -> None:
    p.add_argument("--types", nargs="+", metavar="PATTERN",
                   help="joint types, R, T or ? (either) per joint from joint 1, e.g. RRT "
                   "or 'T??' (any pattern matches)")
    p.add_argument("--family", choices=families, help="branch of the paper's Fig. 2")


def run(args: argparse.Namespace) -> int:
    return {"build": _build, "query": _query, "show": _show}[args.action](args)


def _build(args: argparse.Namespace) -> int:
    if args.connect_timeout is not None:
        if not args.dask:
            raise MachineError("catalogue build: --connect-timeout goes with --dask")
        if not (math.isfinite(args.connect_timeout) and args.connect_timeout > 0):
            raise MachineError(f"catalogue build: --connect-timeout must be a positive number "
                               f"of seconds, got {args.connect_timeout}")
    from ...catalogue.structures import TEMPLATES
    from ...catalogue.sweep import DEFAULT_CONNECT_TIMEOUT, BuildInterrupted, build
    connect_timeout = (DEFAULT_CONNECT_TIMEOUT if args.connect_timeout is None
                       else args.connect_timeout)
    try:
        summary = build(args.db, types=args.types, family=args.family, workers=args.workers,
                        dask=args.dask, time_limit=args.time_limit,
                        template=TEMPLATES[args.template], retry=args.retry,
                        limit=args.limit, connect_timeout=connect_timeout,
                        progress=False if args.no_progress else None)
    except BuildInterrupted as exc:
        print(f"reconkin: {one_line(exc.message)}", file=sys.stderr)
        return 130
    if args.json:
        _print_json(dict(summary.to_json(), db=str(args.db)))
    else:
        st = ", ".join(f"{v} {k}" for k, v in sorted(summary.statuses.items()))
        added = f"{summary.added} added" + (f" ({st})" if st else "" if summary.not_stored
                                             else " (nothing to do)")
        print(one_line(f"{args.db}: {summary.selected} structures selected, {summary.present} "
                       f"present already, {added} in "
                       f"{summary.elapsed:.1f} s on {summary.executor}"
                       + (f"; {summary.retried} tried twice" if summary.retried else "")))
    unfinished = summary.unfinished_message(
        "analyse", "the build", see=" (see 'reconkin catalogue query --status ...')")
    if unfinished:
        print(f"reconkin: {unfinished}", file=sys.stderr)
        return 1
    return 0


def _finite(obj):
    """``obj`` with every non-finite float (NaN, ±Infinity) replaced by None."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def _print_json(obj: dict) -> None:
    """Print ``obj`` as indented JSON on stdout: strict JSON, null for NaN and ±Infinity."""
    print(json.dumps(_finite(obj), indent=2, allow_nan=False))


def _printable(value) -> str:
    """A value from the file for a terminal: ``-`` for None, else one line
    (:func:`reconkin.support.display.one_line`)."""
    return "-" if value is None else one_line(value)


def _db_path(db):
    """``--db``, or the shipped catalogue when it is not given."""
    from ...catalogue.store import shipped_path
    return shipped_path() if db is None else db


def _open(db):
    from ...catalogue.store import Catalogue
    return Catalogue.open(_db_path(db), readonly=True)


_HEAD = ("code", "family", "status", "rank", "ops_v", "ops_ne", "ops_k@k", "classes")


def _row_cells(r: dict) -> tuple:
    classes = ",".join(r["classes"]) or "-"
    if r["singular_everywhere"]:
        classes = "singular everywhere"
    frames, k = r.get("ops_frames"), r.get("cheapest_frame")
    cheapest = "-" if frames is None else f"{frames[k]}@{k}"
    return tuple(_printable(x) for x in (
        r["code"], r["family"], r["status"], r["generic_rank"], r["ops_vector"],
        r["ops_newton_euler"], cheapest, classes))


def _query(args: argparse.Namespace) -> int:
    from ...singularity import CLASSES
    if args.ops_method is not None and args.max_ops is None:
        raise MachineError("catalogue query: --ops-method goes with --max-ops")
    if args.limit is not None and args.limit < 0:
        raise MachineError(f"catalogue query: --limit must be 0 or more, got {args.limit}")
    with _open(args.db) as cat:
        classes = (args.singularity_class or []) + (args.no_singularity_class or [])
        for cls in classes:
            if cls not in CLASSES:
                raise MachineError(f"unknown singularity class {cls!r}: expected one of "
                                   f"{', '.join(CLASSES)}")
        rows = cat.query(types=args.types, family=args.family,
                         singularity_class=args.singularity_class,
                         without_class=args.no_singularity_class,
                         full_rank=args.full_rank, max_ops=args.max_ops,
                         ops_method=args.ops_method or "vector", status=args.status,
                         limit=args.limit)
    if args.json:
        _print_json({"db": str(_db_path(args.db)), "count": len(rows), "structures": rows})
        return 0
    if not rows:
        print("no structure matches", file=sys.stderr)
        return 0
    cells = [_HEAD] + [_row_cells(r) for r in rows]
    widths = [max(len(c[k]) for c in cells) for k in range(len(_HEAD))]
    for c in cells:
        print("  ".join(x.ljust(w) for x, w in zip(c, widths)).rstrip())
    print(f"{len(rows)} structures", file=sys.stderr)
    return 0


def _show(args: argparse.Namespace) -> int:
    from ...catalogue.structures import parse_code
    with _open(args.db) as cat:
        code = parse_code(args.code, model=cat.meta.get("model", "cnc-r")).code
        row = cat.get(code)
        template = cat.template
    if row is None:
        raise MachineError(f"{_db_path(args.db)}: structure {code} is not in the catalogue "
                           f"(yet)")
    if args.json:
        _print_json(dict(row, template=template.to_json()))
        return 0
    p = _printable
    twists = ", ".join(p(t) for t in row["twists"])
    print(f"{p(row['code'])}  ({p(row['types'])}, twists [{twists}]°, family "
          f"{p(row['family'])})")
    print(f"  status            {p(row['status'])}"
          + (f": {p(row['message'])}" if row["message"] else ""))
    print(f"  generic rank      {p(row['generic_rank'])}")
    print(f"  ops vector        {p(row['ops_vector'])}  (base frame, after CSE)")
    print(f"  ops Newton-Euler  {p(row['ops_newton_euler'])}  (end-effector frame, after CSE)")
    if row.get("ops_frames") is not None:
        k = row["cheapest_frame"]
        print(f"  ops vector, frame k = 0..{len(row['ops_frames']) - 1}  "
              f"{' '.join(p(v) for v in row['ops_frames'])}  (fewest in frame {p(k)}: "
              f"{p(row['ops_frames'][k])})")
    sing = row["singularity"]
    if sing is None:
        print("  singularity       -")
    else:
        quantity = p(sing.get("quantity") or "det J")
        print(f"  singularity       {quantity} by {p(sing.get('method'))}"
              + ("" if sing["complete"] else " (incomplete)")
              + (": singular everywhere" if sing["singular_everywhere"] else ""))
        if sing["determinant"] is not None:
            print(f"    {quantity} = {p(sing['determinant'])}")
        for f in sing["factors"]:
            joints = ",".join(map(str, f["joints"])) or "-"
            print(f"    {p(f['condition']):<48} {p(f['class']):<13} joints {joints}")
        for note in sing["notes"]:
            print(f"    note: {p(note)}")
    print(f"  classes           {p(', '.join(row['classes']) or '-')}")
    wall = "-" if row["wall_time"] is None else f"{row['wall_time']:.3f} s"
    limit = "-" if row["time_limit"] is None else f"{row['time_limit']:g} s"
    print(f"  wall time         {wall} (limit {limit}, {p(row['worker'])})")
    print(f"  template          {p(template.name)} {p(template.to_json())}")
    return 0
