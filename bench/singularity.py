"""Benchmark: PA10-6C singular conditions (target <= 2 s on one core) and a
200x200 singularity map (target <= 2 s). Medians of repeated runs; prints a Markdown
table (copy it into docs/singularity.md).

    python bench/singularity.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import reconkin
from reconkin.singularity import (plot_map, singular_conditions, singularity_map,
                                  table_values)


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), max(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    pa10, cnc = reconkin.load("pa10-6c"), reconkin.load("cnc-fig1b")
    wrist = {"a4": 0, "a5": 0, "d5": 0}
    sym = {**table_values(pa10, ("theta", "Ks", "Kc")), **wrist}
    singular_conditions(pa10)                                 # warm-up: imports, lambdify
    pa10.jacobian_batch(np.zeros((2, 6)))            # warm-up: generated kernel
    rows = [
        ("PA10-6C conditions, numeric (with checks)", lambda: singular_conditions(pa10), 2.0),
        ("PA10-6C conditions, numeric, check=False", lambda: singular_conditions(pa10, check=False),
         None),
        ("PA10-6C conditions, full 6x6 (no decoupling)",
         lambda: singular_conditions(pa10, method="full"), None),
        ("CNC (TTTRRR) conditions", lambda: singular_conditions(cnc), None),
        ("PA10 structure, lengths symbolic (catalogue form)",
         lambda: singular_conditions(pa10, geometry="symbolic", substitutions=sym), 0.4),
        ("200x200 map, manipulability, q2-q3",
         lambda: singularity_map(pa10, (2, 3), grid=200), 2.0),
        ("200x200 map + conditions + PNG",
         lambda: plot_map(singularity_map(pa10, (2, 3), grid=200), "/tmp/_bench_map.png",
                          singular_conditions(pa10)), None),
    ]
    print(f"| task | median s | min s | max s | target s |\n|---|---|---|---|---|")
    for name, fn, target in rows:
        med, lo, hi = median_time(fn, args.repeat)
        print(f"| {name} | {med:.3f} | {lo:.3f} | {hi:.3f} | "
              f"{'' if target is None else target} |")


if __name__ == "__main__":
    main()
