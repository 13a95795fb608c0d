"""Single-call time of the reference numeric Jacobian (target ≤ 30 µs).

Run: ``python bench/core.py``. Prints the median over repeats of the per-call time of
``m.jacobian(q)`` for each method and frame, on the built-in machines. Not a test:
this machine is shared and noisy, so quote medians.
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import numpy as np

import reconkin


def per_call(fn, repeat: int, number: int) -> tuple[float, float, float]:
    """(median, min, max) seconds per call over ``repeat`` runs of ``number`` calls."""
    runs = [t / number for t in timeit.repeat(fn, repeat=repeat, number=number)]
    return statistics.median(runs), min(runs), max(runs)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--number", type=int, default=5000)
    args = p.parse_args()
    print(f"{'machine':<12} {'method':<13} {'frame':<13} {'median µs':>10} {'min':>8} {'max':>8}")
    for name in ("pa10-6c", "cnc-fig1b"):
        m = reconkin.load(name)
        q = np.random.default_rng(0).uniform(-1, 1, m.n)
        for method in ("vector", "newton-euler"):
            for frame in ("base", "end-effector"):
                med, lo, hi = per_call(lambda: m.jacobian(q, method=method, frame=frame),
                                       args.repeat, args.number)
                print(f"{name:<12} {method:<13} {frame:<13} {med * 1e6:10.2f} "
                      f"{lo * 1e6:8.2f} {hi * 1e6:8.2f}")


if __name__ == "__main__":
    main()
