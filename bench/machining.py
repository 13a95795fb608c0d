"""Benchmark of the five-axis post-processor and verifier (a script, not a test).

Posts a program of ``--points`` CL points (a spiral over a dome on the table-table
mill: the tool axis tilting 0–30° and turning with the spiral, so C turns 20 times
and must rewind where its ±360° range ends) and verifies it, on one core; prints the
median seconds of ``--repeats`` runs of ``post``, writing the G-code, reading it back
and ``verify``, and what the post reported.

    python bench/machining.py [--points 100000] [--repeats 3] [--machine five-axis-table-table]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import reconkin
from reconkin.machining.gcode import read_program
from reconkin.machining.post import post
from reconkin.machining.verify import verify


def spiral(n: int) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0, 40 * np.pi, n)
    r = 40 + 20 * np.sin(s / 40)
    P = np.stack([r * np.cos(s), r * np.sin(s), 150 + 10 * np.sin(s / 7)], 1)
    tilt = np.radians(30) * (0.5 + 0.5 * np.sin(s / 13))
    A = np.stack([np.sin(tilt) * np.cos(s), np.sin(tilt) * np.sin(s), np.cos(tilt)], 1)
    return P, A


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--machine", default="five-axis-table-table")
    ap.add_argument("--retract", type=float, default=50.0,
                    help="clearance of the retract at a rewind (mm)")
    a = ap.parse_args()
    m = reconkin.load(a.machine)
    P, A = spiral(a.points)
    post(m, P[:50], A[:50])                                   # libraries loaded here
    times: dict = {"post": [], "write": [], "read": [], "verify": []}
    for _ in range(a.repeats):
        t = time.perf_counter()
        r = post(m, P, A, feed=np.full(len(P), 2000.0), retract=a.retract)
        times["post"].append(time.perf_counter() - t)
        t = time.perf_counter()
        text = r.program()
        times["write"].append(time.perf_counter() - t)
        t = time.perf_counter()
        prog = read_program(text, r.names, r.rotary)
        times["read"].append(time.perf_counter() - t)
        t = time.perf_counter()
        v = verify(m, prog, P, A)
        times["verify"].append(time.perf_counter() - t)
    print(f"{a.machine}, {a.points:,} CL points, median of {a.repeats}:")
    print("| step | s |\n|---|---|")
    for k, ts in times.items():
        print(f"| {k} | {statistics.median(ts):.2f} |")
    print("post:", r.summary)
    print("verify:", v.summary)


if __name__ == "__main__":
    main()
