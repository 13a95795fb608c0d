"""Benchmark: operation counts of symbolic Jacobians beside published Maple-optimised ones.

The structure is S6RRRRRR10V2 of the robsynth-serroblib library (a PUMA-type 6R arm in
modified DH: twists 0, 90, 0, 90, 90, 90 degrees; symbolic a2, a3, a4, d1, d4, d6), and
the Jacobian is that of a point C on the last link at a symbolic offset
``r = (rx, ry, rz)`` in the last frame, in base-frame coordinates. The library publishes
the cost that Maple's ``codegen[cost]`` prints for its optimised code: translational
block (3×6) 62 additions, 112 multiplications, 12 functions; rotational block (3×6) 11,
18, 8.

Here the same Jacobian is derived by :mod:`reconkin.kinematics` (the vector method, eq.
14–17, at the point), each entry simplified exactly by
:func:`reconkin.symbolic.simplify.trig_simplify` (``sin² + cos² = 1`` and the angle ``q2 + q3`` of
the parallel axes), and written as a straight-line program: the cheapest of a few
candidate forms (nested as simplified, or collected by the sines and cosines of the
outer joints; SymPy's common subexpression elimination with and without its basic
optimisations), counted by :func:`reconkin.symbolic.opcount.count` (after CSE). Every form is
checked equal to the raw derivation at random points, and the Jacobian against finite
differences of the point's position.

The PA10-6C's and the CNC machine's counts (numeric lengths, the shipped kernels' forms)
are printed beside them.

Usage: ``python bench/opcount.py [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
import sympy as sp

#: robsynth-serroblib S6RRRRRR10V2, point Jacobian (Maple 16 ``codegen[cost]``),
#: additions, multiplications, functions.
PUBLISHED = {"translational": (62, 112, 12), "rotational": (11, 18, 8)}

#: Modified DH rows (alpha_{i-1} in degrees, a_{i-1}, d_i) of S6RRRRRR10V2.
MDH = [(0, 0, "d1"), (90, "a2", 0), (0, "a3", 0), (90, "a4", "d4"), (90, 0, 0), (90, 0, "d6")]


def _value(x):
    return sp.Symbol(x, real=True) if isinstance(x, str) else sp.Integer(x)


def structure():
    """The joint symbols, the length symbols, the offset and the standard-DH links.

    Modified DH rows regroup into standard links exactly: link i of the standard table
    takes d_i of row i and a, alpha of row i + 1 (row 1 has a = alpha = 0, so the base
    frame is the identity, and the last link has a = alpha = 0).
    """
    q = sp.symbols("q1:7", real=True)
    r = sp.symbols("rx ry rz", real=True)
    links = []
    for i, qi in enumerate(q):
        d = _value(MDH[i][2])
        alpha, a = MDH[i + 1][:2] if i + 1 < len(MDH) else (0, 0)
        ks, kc = {0: (0, 1), 90: (1, 0)}[alpha]
        links.append((sp.cos(qi), sp.sin(qi), d, _value(a), sp.Integer(ks), sp.Integer(kc)))
    lengths = sorted({s for link in links for s in (link[2], link[3]) if s.is_Symbol},
                     key=str)
    return q, lengths, r, links


def raw_jacobian():
    """The point Jacobian as derived (a 6 × 6 list of rows) and the point's position."""
    from reconkin.algebra import sympy_algebra
    from reconkin.kinematics import chain, compose, position_of, vector_columns
    q, lengths, r, links = structure()
    alg = sympy_algebra()
    frames = chain(links, alg)
    o, z = sp.Integer(1), sp.Integer(0)
    point = position_of(compose(frames[-1], (o, z, z, r[0], z, o, z, r[1], z, z, o, r[2])))
    cols = vector_columns(frames, [(1, 0)] * 6, alg, point=point)
    return [[cols[c][row] for c in range(6)] for row in range(6)], point


def cheapest_program(exprs, q):
    """The straight-line program of least total cost among the candidate forms."""
    from reconkin.symbolic.opcount import count
    outer = [sp.cos(q[0]), sp.sin(q[0]), sp.cos(q[4]), sp.sin(q[4])]
    forms = {"nested": exprs,
             "collected": [sp.collect(sp.expand(e), outer) for e in exprs]}
    best = None
    for name, form in forms.items():
        for opt in (None, "basic"):
            temps, red = sp.cse(form, optimizations=opt)
            c = count(red, "after CSE", temps)
            if best is None or c.total < best[0].total:
                best = (c, name, opt, temps, red)
    return best


def measure() -> dict:
    from reconkin.symbolic.simplify import CSEForm, check_equal, trig_simplify
    t0 = time.perf_counter()
    rows, point = raw_jacobian()
    q, lengths, r, _ = structure()
    rng = np.random.default_rng(5)
    symbols = list(q) + list(lengths) + list(r)

    def sample(n, rng):
        return {s: rng.uniform(-math.pi, math.pi, n) if s in q else rng.uniform(-1, 1, n)
                for s in symbols}
    out = {}
    for block, rows_ in (("translational", rows[:3]), ("rotational", rows[3:])):
        raw = [e for row in rows_ for e in row]
        simp = [trig_simplify(e, dict(enumerate(q)), [(1, 2, 1)]) for e in raw]
        check_equal(raw, simp, sample, what=f"{block} block")
        c, form, opt, temps, red = cheapest_program(simp, q)
        check_equal(raw, CSEForm(tuple(temps), tuple(red), (3, 6)), sample,
                    what=f"{block} program")
        out[block] = {"additions": c.additions, "multiplications": c.multiplications,
                      "functions": c.functions, "total": c.total, "form": form,
                      "cse": opt or "default", "published": dict(zip(
                          ("additions", "multiplications", "functions"), PUBLISHED[block]))}
    # the translational block against finite differences of the point's position
    f = sp.lambdify(symbols, list(point))
    J = sp.lambdify(symbols, [e for row in rows[:3] for e in row])
    vals = sample(1, rng)
    x = np.array([vals[s][0] for s in symbols])
    h, worst = 1e-6, 0.0
    for j in range(6):
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        fd = (np.array(f(*up)) - np.array(f(*down))) / (2 * h)
        worst = max(worst, float(np.abs(fd - np.array(J(*x)).reshape(3, 6)[:, j]).max()))
    out["finite_difference_error"] = worst
    out["seconds"] = time.perf_counter() - t0
    return out


def machines() -> dict:
    """The shipped machines' counts (numeric lengths): the vector Jacobian after CSE."""
    import reconkin
    from reconkin.symbolic import complexity
    res = {}
    for name in ("pa10-6c", "cnc-fig1b"):
        s = complexity.sizes(name, "vector")
        res[reconkin.load(name).name] = s["operations"]["after CSE"]
    return res


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    result = {"S6RRRRRR10V2": measure(), "machines": machines()}
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        print()
        return 0
    rs = result["S6RRRRRR10V2"]
    print("| Jacobian (after CSE) | reconkin: add + mult + fcn = total | "
          "robsynth-serroblib (Maple, published) | fewer |")
    print("|---|---|---|---|")
    for block in ("translational", "rotational"):
        b = rs[block]
        pub = PUBLISHED[block]
        print(f"| S6RRRRRR10V2, point on link 6, {block} (3×6) | {b['additions']} + "
              f"{b['multiplications']} + {b['functions']} = {b['total']} | "
              f"{pub[0]} + {pub[1]} + {pub[2]} = {sum(pub)} | "
              f"{'yes' if b['total'] < sum(pub) else 'NO'} |")
    for name, c in result["machines"].items():
        print(f"| {name}, vector, base frame (6×n, numeric lengths) | {c['additions']} + "
              f"{c['multiplications']} + {c['functions']} = {c['total']} | – | |")
    print(f"\nTranslational block against finite differences: {rs['finite_difference_error']:.2g}"
          f"; derivation, simplification and checks {rs['seconds']:.1f} s.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
