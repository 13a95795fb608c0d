"""Time of reading cutter-location files: 100,000 points as CSV and as APT CL data
(target: well under 1 s each).

Run: ``python bench/cl.py [--points N] [--repeat R] [--json]``. Writes the two files to
a temporary folder (a five-axis path: a helix with a tilting tool axis, a feed on every
tenth APT point, ``$$`` comments), then prints the median, min and max over repeats of
:func:`reconkin.machining.cl.read_cl` of each, and the peak of memory that Python
allocated while reading (``tracemalloc``). Not a test: this machine is shared and noisy,
so quote medians.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
import tracemalloc

import numpy as np

from reconkin.machining.cl import read_cl


def path(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 3), unit axes (n, 3)): a helix, the tool tilted up to 30° and turning."""
    t = np.linspace(0.0, 20 * np.pi, n)
    points = np.column_stack([50 * np.cos(t), 50 * np.sin(t), t])
    tilt = np.radians(30) * np.sin(t / 7)
    axes = np.column_stack([np.sin(tilt) * np.cos(t), np.sin(tilt) * np.sin(t),
                            np.cos(tilt)])
    return points, axes


def write_files(folder: str, n: int) -> dict[str, str]:
    points, axes = path(n)
    rows = np.column_stack([points, axes])
    csv_path = os.path.join(folder, "path.csv")
    with open(csv_path, "w") as f:
        f.write("x,y,z,i,j,k,feed\n")
        for row in rows:
            f.write("%.4f,%.4f,%.4f,%.7f,%.7f,%.7f,800\n" % tuple(row))
    apt_path = os.path.join(folder, "path.apt")
    with open(apt_path, "w") as f:
        f.write("PARTNO BENCH HELIX\nUNITS/MM\nMULTAX/ON\nCUTTER/10.0,2.0\nLOADTL/1\n"
                "SPINDL/12000,CLW\nRAPID\n")
        for k, row in enumerate(rows):
            if k % 10 == 1:
                f.write(f"FEDRAT/{800 + k % 7},MMPM $$ feed {k}\n")
            f.write("GOTO/%.4f,%.4f,%.4f,%.7f,%.7f,%.7f\n" % tuple(row))
        f.write("END\nFINI\n")
    return {"csv": csv_path, "apt": apt_path}


def measure(file: str, repeat: int) -> dict:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        data = read_cl(file)
        times.append(time.perf_counter() - start)
    tracemalloc.start()
    read_cl(file)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return {"points": len(data), "bytes": os.path.getsize(file),
            "median_s": statistics.median(times), "min_s": min(times),
            "max_s": max(times), "peak_bytes": peak}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--points", type=int, default=100_000)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        files = write_files(folder, args.points)
        results = {kind: measure(file, args.repeat) for kind, file in files.items()}
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"{'format':<7} {'points':>8} {'MB':>6} {'median s':>9} {'min':>7} {'max':>7} "
          f"{'peak MB':>8}")
    for kind, r in results.items():
        print(f"{kind:<7} {r['points']:>8} {r['bytes'] / 1e6:6.1f} {r['median_s']:9.3f} "
              f"{r['min_s']:7.3f} {r['max_s']:7.3f} {r['peak_bytes'] / 1e6:8.1f}")


if __name__ == "__main__":
    main()
