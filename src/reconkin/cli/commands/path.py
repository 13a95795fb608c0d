"""``reconkin path``: inverse kinematics along a path read from CSV, with the
condition number, σ_min and joint values along it.

Exit status 0 when every pose is reached, 1 when some is not, 2 for bad input.
"""

from __future__ import annotations

import argparse
import csv
import io as _io
from pathlib import Path

from ... import io
from ..support import (add_machine_argument, add_plan_arguments, joint_values, plan_options,
                       print_json)
from ...support.display import one_line
from ...errors import MachineError
from ...support.files import check_writable, set_inputs, write_all
from ...ik import TASKS
from ...path import follow, read_poses, task_for_file
from ...support.progress import progress_bar

NAME = "path"
HELP = "inverse kinematics along a path (CSV), with condition number, sigma_min, joints"

#: Paths at least this long show a progress bar (on a terminal).
PROGRESS_FROM = 200


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--poses", required=True, metavar="FILE.csv",
                        help="header x,y,z,roll,pitch,yaw (pose), x,y,z (position) or "
                             "x,y,z,i,j,k (tool-axis)")
    parser.add_argument("--task", default=None, choices=TASKS,
                        help="default: the task of the CSV header")
    parser.add_argument("--degrees", action="store_true",
                        help="roll, pitch, yaw of the CSV in degrees")
    parser.add_argument("-o", "--output", default=None, metavar="PLOT.png",
                        help="plot (any format matplotlib writes)")
    parser.add_argument("--csv", default=None, metavar="FILE", help="per-pose results")
    add_plan_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")


def event_lines(events) -> list[str]:
    """The events as text lines, pose 1 the first."""
    return [f"  pose {e.pose + 1}: {e.kind}: {one_line(e.detail)}" for e in events]


def _csv_text(m, r) -> str:
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["pose", "reached", *m.joint_names,
                "residual_position", "residual_angle", "sigma_min", "condition",
                "min_margin"])
    for k in range(len(r.reached)):
        w.writerow([k + 1, int(r.reached[k]), *[repr(float(v)) for v in r.q[k]],
                    repr(float(r.residual_position[k])), repr(float(r.residual_angle[k])),
                    repr(float(r.sigma_min[k])), repr(float(r.condition[k])),
                    repr(float(r.margin[k].min()))])
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
    set_inputs(args.machine, args.poses, getattr(args, "structure_geometry", None))
    if args.output is not None:                           # before any work: fail fast
        from ...singularity.plots import check_outputs
        check_outputs(args.output, args.csv)
    elif args.csv is not None:
        check_writable(args.csv, option="--csv")
    m = io.load(args.machine)
    given, Ts = read_poses(args.poses, degrees=args.degrees)
    if args.degrees and given != "pose":
        raise MachineError(f"--degrees: {args.poses} has no angles (its header is that of "
                           f"the {given} task)")
    task = task_for_file(args.task, given, args.poses)
    options = plan_options(args, m.n)
    with progress_bar(len(Ts), "path", enabled=None if len(Ts) >= PROGRESS_FROM else False,
                      unit="poses") as bar:
        r = follow(m, Ts, task=task, progress=bar.advance, **options)
    items = []
    if args.output:
        from ...pictures.path_plot import write_path_figure
        items.append((args.output, lambda name: write_path_figure(m, r, name)))
    if args.csv:
        text = _csv_text(m, r)
        items.append((args.csv, lambda name: Path(name).write_text(text, encoding="utf-8")))
    if items:
        write_all(items, option=[o for o, p in (("-o", args.output), ("--csv", args.csv)) if p])
    s = r.summary()
    if args.json:
        counted = dict(s, jumps=[j + 1 for j in s["jumps"]], pose_base=1,
                       events=[e.as_dict(base=1) for e in r.events])
        print_json({"machine": m.name, "task": task, "summary": counted,
                    "reached": r.reached.tolist(), "joints": list(m.joint_names),
                    "q": r.q.tolist(),
                    "condition": r.condition.tolist(), "sigma_min": r.sigma_min.tolist(),
                    "plan": r.plan, "starts": r.starts.tolist(), "pose_base": 1,
                    "events": counted["events"]})
    else:
        print(f"{one_line(m.name)}: {task} path, {s['reached']}/{s['poses']} poses reached "
              f"({100 * s['reachable_fraction']:.1f}%)")
        print(f"worst condition number {s['worst_condition']:.4g}, smallest sigma_min "
              f"{s['min_sigma_min']:.4g}")
        print(f"jumps at poses: {', '.join(str(j + 1) for j in s['jumps']) or 'none'}")
        print("joint travel: " + joint_values(m, s["joint_travel"], vector="{}", digits=6))
        print(f"{r.plan} plan, {len(r.events)} event(s) (pose 1 = first)"
              + (":" if r.events else ""))
        for line in event_lines(r.events):
            print(line)
    return 0 if r.reached.all() else 1
