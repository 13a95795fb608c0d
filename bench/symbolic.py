"""Benchmark: the symbolic Jacobians against their performance targets.

Runs ``reconkin.symbolic.complexity.measure`` (each repetition in a fresh Python process, cold
caches) for the unified CNC-R GKM with SymPy and SymEngine and for the PA10-6C, and
prints a Markdown table of medians against the targets, plus the full Table 3; then
the wall time of the command ``reconkin compare pa10-6c`` (default repeats, start-up
included) against its target.
Usage: ``python bench/symbolic.py [--repeat N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

from reconkin.symbolic import complexity, complexity_report

TARGETS = {  # one core of this 2-core machine
    ("gkm", "sympy", "vector"): 0.5, ("gkm", "sympy", "newton-euler"): 1.0,
    ("gkm", "symengine", "vector"): 0.05, ("gkm", "symengine", "newton-euler"): 0.05,
    ("pa10-6c", "sympy", "vector"): 2.0, ("pa10-6c", "sympy", "newton-euler"): 2.0,
}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args()
    results = {"gkm": complexity.measure("gkm", ("sympy", "symengine"), args.repeat),
               "pa10-6c": complexity.measure("pa10-6c", ("sympy",), args.repeat)}
    print("| target | engine | method | total s (median) | target s | peak Python MB "
          "| ≤ 50 MB | ops after CSE | ops simplified | meets |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (t, e, m), limit in TARGETS.items():
        r = results[t]["results"][e][m]
        total, mem = r["total_s"]["median"], r["python_peak_mb"]["median"]
        ok = total <= limit and mem <= 50 and (t != "pa10-6c" or r["ops_simplified"] <= 400)
        print(f"| {t} | {e} | {m} | {total:.4f} | {limit} | {mem:.2f} | {mem <= 50} | "
              f"{r['ops_cse']} | {r['ops_simplified']} | {'yes' if ok else 'NO'} |")
    for t, res in results.items():
        print()
        print(complexity_report.table3_markdown(res))
    symbolic, imports = [], []
    for _ in range(5):        # the base-frame Newton-Euler form of the unified model
        for argv, into in (([sys.executable, "-m", "reconkin", "jacobian", "gkm", "--symbolic",
                             "--method", "newton-euler"], symbolic),
                           ([sys.executable, "-c", "import reconkin.cli, reconkin.gkm, "
                             "reconkin.symbolic.simplify, sympy"], imports)):
            t0 = time.perf_counter()
            subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
            into.append(time.perf_counter() - t0)
    beyond = statistics.median(symbolic) - statistics.median(imports)
    results["symbolic_newton_euler_wall_s"] = symbolic
    results["import_wall_s"] = imports
    print(f"\n`reconkin jacobian gkm --symbolic --method newton-euler` (base frame) wall, "
          f"median of 5: {statistics.median(symbolic):.2f} s; the imports alone "
          f"{statistics.median(imports):.2f} s; beyond them {beyond:.2f} s; target ≤ 0.5 s: "
          f"{'yes' if beyond <= 0.5 else 'NO'}")
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "reconkin", "compare", "pa10-6c"], check=True,
                       stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    results["compare_wall_s"] = walls
    print(f"\n`reconkin compare pa10-6c` wall, median of 3: {wall:.2f} s "
          f"({min(walls):.2f}–{max(walls):.2f}); target ≤ 5 s: "
          f"{'yes' if wall <= 5 else 'NO'}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
