"""Real poses on a singular condition: root finding along one joint.

To verify a condition ``f = 0`` and to classify it, real poses on it are sought
numerically: from a random pose of a numeric instance
(:mod:`~reconkin.singularity.values`), one joint of ``f`` is swept over its range
(``[-π, π]`` for a rotational joint, ±2 characteristic lengths for a translational
one) and a root is refined by bisection at a sign change or, without a sign change
(an even-multiplicity zero), by a golden-section search on ``|f|``. A factor on which
no real pose is found may have no real zero: :mod:`~reconkin.singularity.signs` then
tries to prove it.
"""

from __future__ import annotations

import math

import numpy as np

from .values import _random_q

__all__: list[str] = []


def _points_on(expr, ev, inst, rng, joints, count, zero_tol):
    """Up to ``count`` poses on ``expr = 0``: random poses, one joint swept and the root
    refined by bisection (or, without a sign change, by a golden-section search on
    |expr|, accepted when |expr| is tiny against its range)."""
    points = []
    for attempt in range(4 * count):
        if len(points) >= count:
            break
        q0 = _random_q(inst, rng, 1)[0]
        for j in rng.permutation(joints):
            j = int(j) - 1
            lo, hi = inst.machine.joints[j].kind.sampling_range(2 * inst.length)
            t = np.linspace(lo, hi, 181)
            Q = np.tile(q0, (t.size, 1))
            Q[:, j] = t
            v = ev(expr, Q, inst.values)
            root = _root_along(lambda x: ev(expr, _with(q0, j, x), inst.values), t, v)
            if root is not None:
                points.append(_with(q0, j, np.array([root]))[0])
                break
    return points


def _with(q0, j, x):
    """Copies of the pose ``q0``, one per value of ``x``, with joint index ``j`` set to it."""
    Q = np.tile(q0, (np.size(x), 1))
    Q[:, j] = x
    return Q


def _root_along(f, t, v):
    """A root of ``f`` on the samples ``v = f(t)``: a sample that is zero, else
    bisection on the first sign change, else a golden-section search on ``|f|`` near
    its smallest sample, accepted when ``|f| ≤ 1e-10`` times the range; ``None`` when
    none is found."""
    idx = np.nonzero(v == 0)[0]
    if idx.size:
        return float(t[idx[0]])
    sign = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
    if sign.size:
        a, b = t[sign[0]], t[sign[0] + 1]
        fa = f(np.array([a]))[0]
        for _ in range(80):
            mid = 0.5 * (a + b)
            fm = f(np.array([mid]))[0]
            if fm == 0:
                return float(mid)
            if np.sign(fm) == np.sign(fa):
                a, fa = mid, fm
            else:
                b = mid
        return float(0.5 * (a + b))
    span = float(np.max(np.abs(v)))
    if span == 0:
        return None
    i = int(np.argmin(np.abs(v)))
    a, b = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    g = (math.sqrt(5) - 1) / 2
    for _ in range(100):
        c, d = b - g * (b - a), a + g * (b - a)
        if abs(f(np.array([c]))[0]) < abs(f(np.array([d]))[0]):
            b = d
        else:
            a = c
    x = 0.5 * (a + b)
    return float(x) if abs(f(np.array([x]))[0]) <= 1e-10 * span else None
