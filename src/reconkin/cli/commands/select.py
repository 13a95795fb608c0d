"""``reconkin select``: rank the structures of the CNC-R GKM on a path (CSV) under a
geometry file, on worker processes or Dask, resumably (``--db``).

Exit status: 0 (also when the filters match nothing, or nothing is feasible); 1 when
selected structures are stored as ``timeout`` or ``error``, or could not be evaluated
because the machine failed (the last line says so, and what evaluates them again); 2
for bad input (geometry, CSV, database, options) in one line; 130 after Ctrl-C, in one
line saying how many structures the database holds.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..support import add_plan_arguments, plan_options, print_json
from ...support.display import figure_text, one_line
from ...errors import MachineError
from ...support.files import set_inputs
from ...ik import TASKS

__all__ = ["NAME", "HELP", "add_arguments", "run"]

NAME = "select"
HELP = "rank the structures of the CNC-R GKM on a path (CSV) under a geometry file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ...catalogue.store import STATUSES
    from ...catalogue.structures import FAMILIES
    from ...select.criteria import CRITERIA, DEFAULT_PARETO, DEFAULT_RANK_BY
    parser.add_argument("--poses", required=True, metavar="PATH.csv",
                        help="the path: header x,y,z,roll,pitch,yaw (pose), x,y,z "
                             "(position) or x,y,z,i,j,k (tool-axis)")
    parser.add_argument("--geometry", required=True, metavar="G.toml",
                        help="geometry file, or a shipped geometry's name (pa10-modules)")
    parser.add_argument("--task", default=None, choices=TASKS,
                        help="default: the task of the CSV header")
    parser.add_argument("--types", nargs="+", metavar="PATTERN",
                        help="joint types, R, T or ? (either) per joint from joint 1, "
                             "e.g. TTT or 'R?' (any pattern matches)")
    parser.add_argument("--family", choices=FAMILIES, help="branch of the paper's Fig. 2")
    parser.add_argument("--top", type=int, default=10, metavar="K",
                        help="feasible structures shown (default 10)")
    parser.add_argument("--rank-by", default=None, metavar="C1,C2,...",
                        help="criteria of the order after feasibility, and of the Pareto "
                             "front: " + ", ".join(CRITERIA) + " (default "
                             + ",".join(DEFAULT_RANK_BY) + "; Pareto front on "
                             + ",".join(DEFAULT_PARETO) + ")")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: all cores); with --dask local, "
                             "its size")
    parser.add_argument("--dask", metavar="ADDRESS|local",
                        help="run on a Dask cluster: a scheduler address, or 'local'")
    parser.add_argument("--db", default=None, metavar="results.sqlite",
                        help="results database: made if missing, completed if a sweep was "
                             "interrupted (default: a temporary one)")
    parser.add_argument("--retry", action="append", default=[],
                        choices=[s for s in STATUSES if s != "ok"],
                        help="with --db: evaluate again the structures stored with this "
                             "status (repeatable)")
    add_plan_arguments(parser, labels_only=True)   # an index differs per structure
    parser.add_argument("--json", action="store_true",
                        help="print every structure evaluated, with its figures, as JSON")
    parser.add_argument("-o", "--output", default=None, metavar="F.png",
                        help="plot of every structure (.png, .svg, .pdf, ...)")


def _task(args, given: str) -> str:
    """The task: ``--task``, or the one of the CSV header; refused if the file lacks it."""
    from ...path import task_for_file
    return task_for_file(args.task, given, args.poses)


def _check(args) -> None:
    from ...select.criteria import check_rank_by
    if args.top < 1:
        raise MachineError(f"--top must be 1 or more, got {args.top}")
    check_rank_by(args.rank_by, "--rank-by")
    if args.retry and args.db is None:
        raise MachineError("--retry goes with --db (without it, nothing is kept "
                           "between runs)")
    if args.output is not None:
        from ...singularity.plots import check_outputs
        check_outputs(args.output)
    if args.db is not None and args.output is not None and \
            os.path.realpath(args.db) == os.path.realpath(args.output):
        raise MachineError(f"-o {args.output}: the same file as --db {args.db}")


def run(args: argparse.Namespace) -> int:
    from ...path import read_poses
    from ...select import SweepInterrupted, plot_ranking, sweep
    from ...select.ranking import as_geometry, selected_codes
    set_inputs(args.poses, args.geometry)
    _check(args)
    geometry = as_geometry(args.geometry)
    given, Ts = read_poses(args.poses)
    task = _task(args, given)
    options = plan_options(args, 6)
    if not selected_codes(None, args.types, args.family):
        print("no structure matches the filters", file=sys.stderr)
        if args.json:
            print_json({"task": task, "selected": 0, "evaluated": 0, "feasible": 0,
                        "structures": [], "ranking": []})
        return 0
    try:
        r = sweep(geometry, Ts, task, types=args.types, family=args.family,
                  workers=args.workers, dask=args.dask, db=args.db, retry=args.retry,
                  rank_by=args.rank_by, **options)
    except SweepInterrupted as exc:
        print(f"reconkin: {one_line(exc.message)}", file=sys.stderr)
        return 130
    if args.output is not None:
        plot_ranking(r.ranking, args.output, option="-o",
                     title=f"{figure_text(geometry.name or 'geometry')}: {len(Ts)}-pose "
                           f"{task} path, {r.evaluated} structures")
    if args.json:
        _print_json(r, task, args.top, args.rank_by)
    else:
        _print_table(r, args.top, args.rank_by)
    unfinished = r.summary.unfinished_message("evaluate", "the same command",
                                              kept=args.db is not None)
    if unfinished:
        print(f"reconkin: {unfinished}", file=sys.stderr)
        return 1
    return 0


def _counted(e: dict) -> dict:
    """A structure's summary with its pose indices (``jumps``, ``events``) counted from
    1, as ``reconkin path --json`` counts them."""
    return dict(e, jumps=[j + 1 for j in e["jumps"]], pose_base=1,
                events=[dict(v, pose=v["pose"] + 1) for v in e["events"]])


def _print_json(r, task: str, top: int, rank_by) -> None:
    from ...select.criteria import check_rank_by
    best = r.top(top)
    print_json({"task": task, "db": r.db, "selected": r.selected, "evaluated": r.evaluated,
                "feasible": r.feasible, "executor": r.summary.executor,
                "present": r.summary.present, "added": r.summary.added,
                "retried": r.summary.retried, "unfinished": r.summary.unfinished,
                "not_stored": r.summary.not_stored,
                "rank_by": list(check_rank_by(rank_by)), "pose_base": 1,
                "structures": [_counted(e) for e in r.ranking], "failed": r.failed,
                "ranking": [{"rank": e["rank"], "tie": e["tie"], "pareto": e["pareto"],
                             "code": e["code"], "q": r.q[e["code"]]} for e in best]})


_HEAD = ("rank", "code", "types", "reach", "worst cond", "median cond", "min sigma",
         "travel", "jumps")

#: Columns of the criteria the default table lacks, shown when --rank-by names them.
_EXTRA = {"range-use": ("range use", lambda e: f"{100 * e['range_use']:.0f}%"),
          "size": ("size", lambda e: f"{e['size']:.4g}"),
          "manipulability": ("min manip", lambda e: f"{e['min_manipulability']:.4g}")}


def _cells(e: dict, extra: list[str]) -> tuple:
    from ...catalogue.structures import parse_code
    return (str(e["rank"]), one_line(e["code"]), parse_code(e["code"]).types,
            f"{100 * e['reach_fraction']:.0f}%", f"{e['worst_condition']:.4g}",
            f"{e['median_condition']:.4g}", f"{e['min_sigma_min']:.4g}",
            f"{e['travel']:.4g}", str(len(e["jumps"])),
            *(_EXTRA[c][1](e) for c in extra), "*" if e["pareto"] else "")


def _print_table(r, top: int, rank_by) -> None:
    from ...select.criteria import check_rank_by
    best = r.top(top)
    extra = [c for c in check_rank_by(rank_by) if c in _EXTRA]
    head = _HEAD + tuple(_EXTRA[c][0] for c in extra) + ("pareto",)
    if best:
        cells = [head] + [_cells(e, extra) for e in best]
        widths = [max(len(c[i]) for c in cells) for i in range(len(head))]
        for c in cells:
            print("  ".join(x.ljust(w) for x, w in zip(c, widths)).rstrip())
    failed = f", {len(r.failed)} timed out or failed" if r.failed else ""
    failed += f", {r.summary.retried} tried twice" if r.summary.retried else ""
    over = "" if rank_by is None else " over " + ", ".join(check_rank_by(rank_by))
    ties = "; equal ranks are ties" if any(e["tie"] for e in best) else ""
    shown = f"; the first {len(best)} shown (* on the Pareto front{over}){ties}" if best \
        else "; no structure is feasible for this path"
    print(f"{r.selected} structures selected, {r.evaluated} evaluated, {r.feasible} "
          f"feasible{failed}{shown}", file=sys.stderr)
