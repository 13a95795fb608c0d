"""Benchmark of the configuration catalogue (a script, not a test).

Measures, on this machine:

1. per-structure analysis time in one process (a sample of the 3,072 structures):
   median, 90th percentile and maximum, split into its parts (both Jacobians, CSE and
   operation counts, generic rank, singular conditions);
2. the local process pool with 1 and 2 workers on a subset (wall time, speed-up);
3. Dask LocalCluster with 1 and 2 single-threaded workers on the same subset;
4. with ``--full``: the whole catalogue with the local pool (all cores).

Every sweep goes to a fresh temporary SQLite file. Repeated sweeps report the median.

    python bench/catalogue.py [--sample 96] [--subset 64] [--repeats 3] [--full]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np

from reconkin.catalogue import structures
from reconkin.catalogue.analysis import (cse_ops, generic_rank, jacobians,
                                         singular_conditions)
from reconkin.catalogue.sweep import build


def per_structure(sample: int) -> dict:
    """Analysis time of an evenly spaced sample of structures, in this process."""
    everything = list(structures())
    step = max(1, len(everything) // sample)
    parts: dict[str, list[float]] = {"jacobians": [], "cse+ops": [], "rank": [],
                                     "conditions": [], "total": []}
    for s in everything[::step][:sample]:
        t0 = time.perf_counter()
        Jv, Jn = jacobians(s)
        t1 = time.perf_counter()
        cse_ops(Jv)
        cse_ops(Jn)
        t2 = time.perf_counter()
        generic_rank(s)
        t3 = time.perf_counter()
        singular_conditions(s)
        t4 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0)):
            parts[key].append(dt)
    return {k: {"median": statistics.median(v), "p90": float(np.percentile(v, 90)),
                "max": max(v), "n": len(v)} for k, v in parts.items()}


def sweep(limit: int, repeats: int, **kwargs) -> dict:
    """Median wall time of ``repeats`` fresh builds of the first ``limit`` structures
    of the enumeration (the RRR block, the heaviest)."""
    times, statuses = [], {}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            s = build(os.path.join(tmp, "c.sqlite"), limit=limit, progress=False, **kwargs)
            times.append(time.perf_counter() - t)
            statuses = s.statuses
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times),
            "structures": limit, "statuses": statuses}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=96)
    ap.add_argument("--subset", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="also the whole catalogue")
    ap.add_argument("--skip-dask", action="store_true")
    args = ap.parse_args()
    out: dict = {"cores": len(os.sched_getaffinity(0))}
    out["per_structure"] = per_structure(args.sample)
    print(json.dumps({"per_structure": out["per_structure"]}, indent=2), flush=True)
    for w in (1, 2):
        out[f"local_{w}"] = sweep(args.subset, args.repeats, workers=w)
        print(f"local pool, {w} worker(s): {json.dumps(out[f'local_{w}'])}", flush=True)
    if not args.skip_dask:
        for w in (1, 2):
            out[f"dask_{w}"] = sweep(args.subset, args.repeats, dask="local", workers=w)
            print(f"dask LocalCluster, {w} worker(s): {json.dumps(out[f'dask_{w}'])}",
                  flush=True)
        out["dask_speedup"] = out["dask_1"]["median_s"] / out["dask_2"]["median_s"]
    out["local_speedup"] = out["local_1"]["median_s"] / out["local_2"]["median_s"]
    if args.full:
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            s = build(os.path.join(tmp, "c.sqlite"), progress=None)
            out["full"] = {"seconds": time.perf_counter() - t, "statuses": s.statuses,
                           "executor": s.executor}
        print(f"whole catalogue: {json.dumps(out['full'])}", flush=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
