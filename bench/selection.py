"""Benchmark of the structure-selection sweep (a script, not a test).

Times ``reconkin.select.sweep`` over N structures (an evenly spaced sample of the
3,072, so every block of joint types is represented) on a 200-pose path made by the
forward kinematics of the PA10-6C, under the shipped ``pa10-modules`` geometry, with
the local pool of 1 and 2 workers (and, without ``--skip-dask``, a Dask LocalCluster
of 1 and 2). Each sweep goes to a fresh temporary results database; the figure is the
median over ``--repeats`` sweeps. Reports seconds per structure (wall time / N,
worker start-up included) and the time projected for all 3,072.

    python bench/selection.py [--structures 96] [--poses 200] [--repeats 3] [--skip-dask]
    python bench/selection.py --quick --json        # a few structures, for the smoke test
"""

from __future__ import annotations

import os
import sys

# this file is named like the standard library's ``select``, which ``selectors`` (and
# so subprocess) imports: take its folder off the import path before anything else
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from reconkin import gkm  # noqa: E402
from reconkin.catalogue import count, structures  # noqa: E402
from reconkin.select import sweep  # noqa: E402

PA10 = "R-90.R0.R90.R-90.R90.R0"


def pa10_path(n: int) -> np.ndarray:
    """``n`` poses along a joint-space line of the PA10-6C, by its forward kinematics."""
    m = gkm.concrete_machine(PA10, "pa10-modules")
    Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.9, 0.9, 1.6, 0.8, 1.2, 0.6], n)
    return m.fkine_batch(Q, backend="reference")


def sample(n: int) -> list[str]:
    """``n`` codes spread evenly over the enumeration."""
    codes = [s.code for s in structures()]
    return [codes[k] for k in np.linspace(0, len(codes) - 1, n).round().astype(int)]


def timed(codes: list[str], poses: np.ndarray, repeats: int, **kwargs) -> dict:
    """Median wall time of ``repeats`` fresh sweeps of ``codes``."""
    times, feasible = [], 0
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            r = sweep("pa10-modules", poses, "pose", codes, progress=False,
                      db=os.path.join(tmp, "r.sqlite"), **kwargs)
            times.append(time.perf_counter() - t)
            feasible = r.feasible
            assert r.evaluated + len(r.failed) == len(codes)
    med = statistics.median(times)
    return {"median_s": med, "min_s": min(times), "max_s": max(times),
            "structures": len(codes), "feasible": feasible,
            "s_per_structure": med / len(codes), "projected_all_s": med / len(codes) * count()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--structures", type=int, default=96)
    ap.add_argument("--poses", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--quick", action="store_true", help="4 structures, 20 poses, once")
    ap.add_argument("--json", action="store_true", help="print JSON only")
    args = ap.parse_args()
    if args.quick:
        args.structures, args.poses, args.repeats, args.skip_dask = 4, 20, 1, True
    poses, codes = pa10_path(args.poses), sample(args.structures)
    out: dict = {"quick": args.quick, "cores": len(os.sched_getaffinity(0)),
                 "poses": args.poses, "structures": len(codes), "rows": []}
    runs = [("local", {"workers": w}) for w in (1, 2)]
    if not args.skip_dask:
        runs += [("dask local", {"dask": "local", "workers": w}) for w in (1, 2)]
    for what, kwargs in runs:
        row = dict(timed(codes, poses, args.repeats, **kwargs), what=what,
                   workers=kwargs["workers"])
        out["rows"].append(row)
    by = {(r["what"], r["workers"]): r["median_s"] for r in out["rows"]}
    out["speedup"] = {what: by[(what, 1)] / by[(what, 2)]
                      for what in {r["what"] for r in out["rows"]}}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"sweep of {len(codes)} structures, {args.poses}-pose PA10-6C path, "
          f"{out['cores']} cores, median of {args.repeats}")
    print("| executor | workers | wall s | s / structure | projected 3,072 | feasible |")
    print("|---|---|---|---|---|---|")
    for r in out["rows"]:
        print(f"| {r['what']} | {r['workers']} | {r['median_s']:.2f} | "
              f"{r['s_per_structure']:.4f} | {r['projected_all_s'] / 60:.1f} min | "
              f"{r['feasible']} |")
    for what, s in sorted(out["speedup"].items()):
        print(f"speed-up 1 -> 2 workers ({what}): {s:.2f}")


if __name__ == "__main__":
    main()
