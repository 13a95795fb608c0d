"""A program checked against its cutter-location data: :func:`verify`.

The axes move linearly between the blocks of the program (a controller without
tool-centre-point control, as :func:`reconkin.machining.post.post` assumes); each
block is sampled at ``samples`` points, the tool tip and axis computed by the
machine's forward kinematics, and compared with the CL polyline: the tip's distance
from the nearest of its segments (searched near the segment of the block before:
the program follows the CL data in order) and the tool axis's angle from the CL
axis at the same place; rapid blocks (``G0``: positioning, a retract) are not
compared, and of a feed block after a rapid (an approach, a plunge) only the end. Also per block: axis values beyond the limits, and, where
``max_velocity`` is given, each axis's speed from the block's time (``G93``: 1 / F;
``G94``: the tip's path over F).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine
from .gcode import Program
from .post import SAMPLES  # the points along each block the post-processor measures

__all__ = ["verify", "VerifyResult", "SAMPLES", "WINDOW", "LOOKAHEAD"]

#: CL segments searched beyond the one of the block before, at most.
WINDOW = 64
#: Segments looked at past the nearest so far before the search stops.
LOOKAHEAD = 3
#: Segments compared with each sample in one array (blocks that span more are
#: compared in a pass of their own).
_NARROW = 4


@dataclass(frozen=True)
class VerifyResult:
    """Per block (M,): ``distance`` (mm) and ``angle`` (rad), the largest of its
    samples; ``end_distance`` and ``end_angle`` at its end; ``outside`` (an axis
    beyond its limits: the axis words); ``speed`` (M, n), axis speeds (mm/min,
    rad/min for rotary axes; NaN for G0); ``summary``."""

    distance: np.ndarray
    angle: np.ndarray
    end_distance: np.ndarray
    end_angle: np.ndarray
    outside: list
    speed: np.ndarray
    summary: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Nothing over the tolerances, no axis beyond a limit or its speed."""
        return bool(self.summary.get("ok", False))


def verify(machine: Machine, program: Program, points, axes, *,
           tolerance: float = 0.01, angle_tolerance: float = math.radians(0.5),
           names: "Sequence[str] | None" = None, max_velocity=None,
           samples: int = SAMPLES) -> VerifyResult:
    """Check ``program`` (:func:`reconkin.machining.gcode.read_program`) on ``machine``
    against the CL ``points`` and ``axes`` (N, 3) (module docstring)."""
    from .post import _points, axis_words, tool_axis_sign
    P, A = _points(points, axes)
    if not len(program.q):
        raise MachineError("the program has no motion block")
    names = tuple(names or axis_words(machine))
    Q = program.q
    M, n = Q.shape
    t = (np.arange(1, samples + 1) / samples)[None, :, None]
    prev = np.vstack([Q[:1], Q[:-1]])
    Qs = prev[:, None] + (Q - prev)[:, None] * t                 # (M, S, n)
    F = machine.fkine_batch(Qs.reshape(-1, n), backend="reference").reshape(M, samples, 4, 4)
    tip = F[..., :3, 3]
    zax = F[..., :3, 2] * tool_axis_sign(machine)
    g0 = np.array([k == "G0" for k in program.motion])
    seg = _segments(P, tip[:, -1], g0)
    dist, ang = _compare(P, A, tip, zax, seg)
    lo, hi = machine.limits[:, 0], machine.limits[:, 1]
    slack = 1e-9 * np.maximum(1.0, np.abs(Q))
    outside = [[names[j] for j in np.flatnonzero((q < lo - s) | (q > hi + s))]
               for q, s in zip(Q, slack)]
    speed = _speeds(program, tip, Q)
    over_v = np.zeros(M, dtype=bool)
    if max_velocity is not None:
        vmax = np.asarray(max_velocity, dtype=float).reshape(n)
        over_v = np.nan_to_num(speed) > vmax * (1 + 1e-6)
        over_v = over_v.any(axis=1)
    dist[g0], ang[g0] = 0.0, 0.0                     # rapids: positioning, not cutting
    approach = ~g0 & np.concatenate([[False], g0[:-1]])  # the feed after a rapid: its end
    dist[approach, :-1], ang[approach, :-1] = 0.0, 0.0
    bad_d, bad_a = dist > tolerance, ang > angle_tolerance
    summary = {"blocks": M, "cl_points": len(P), "max_distance_mm": float(dist.max()),
               "max_angle_rad": float(ang.max()),
               "max_end_distance_mm": float(dist[:, -1].max()),
               "blocks_over_tolerance": int((bad_d | bad_a).any(axis=1).sum()),
               "blocks_outside_limits": int(sum(bool(o) for o in outside)),
               "blocks_over_speed": int(over_v.sum()),
               "worst_block": int(np.argmax(dist.max(axis=1))),
               "ok": not (bad_d.any() or bad_a.any() or any(outside) or over_v.any())}
    # (a block counts once, however many of its samples are over)
    return VerifyResult(dist.max(axis=1), ang.max(axis=1), dist[:, -1], ang[:, -1], outside,
                        speed, summary)


def _segments(P: np.ndarray, ends: np.ndarray, skip: np.ndarray) -> np.ndarray:
    """For each block end (M, 3), the CL segment nearest to it, searched on from the
    segment of the block before (the program follows the CL data in order): forward
    while the next segments come nearer (looking :data:`LOOKAHEAD` further), at
    most :data:`WINDOW` segments. Blocks in ``skip`` (rapids) keep the segment."""
    S = max(len(P) - 1, 1)
    a = P[:-1] if len(P) > 1 else P
    ab = (P[1:] - a) if len(P) > 1 else np.zeros_like(P)
    A, D = a.tolist(), ab.tolist()
    L2 = [x * x + y * y + z * z for x, y, z in D]

    def dist2(j, e):
        (ax, ay, az), (dx, dy, dz), l2 = A[j], D[j], L2[j]
        rx, ry, rz = e[0] - ax, e[1] - ay, e[2] - az
        u = (rx * dx + ry * dy + rz * dz) / l2 if l2 > 0 else 0.0
        u = 0.0 if u < 0 else (1.0 if u > 1 else u)
        rx, ry, rz = rx - u * dx, ry - u * dy, rz - u * dz
        return rx * rx + ry * ry + rz * rz

    out = np.zeros(len(ends), dtype=int)
    j = 0
    for k, e in enumerate(ends.tolist()):
        if skip[k]:
            out[k] = j
            continue
        best, d_best = j, dist2(j, e)
        lo = max(j - 1, 0)
        if lo < j and dist2(lo, e) < d_best:
            best, d_best = lo, dist2(lo, e)
        i, misses = j + 1, 0
        while i < min(j + WINDOW, S) and misses <= LOOKAHEAD:
            d = dist2(i, e)
            if d < d_best:
                best, d_best, misses = i, d, 0
            else:
                misses += 1
            i += 1
        j = out[k] = best
    return out


def _compare(P, A, tip, zax, seg):
    """Per block and sample: the tip's distance from the CL segments near the block
    (from the segment of the block before to the block's own, one more each side)
    and the tool axis's angle from the CL axis there."""
    M, S, _ = tip.shape
    if len(P) == 1:
        d = np.linalg.norm(tip - P[0], axis=-1)
        return d, np.arccos(np.clip((zax * A[0]).sum(-1), -1, 1))
    first = np.concatenate([[seg[0]], seg[:-1]])
    start = np.maximum(np.minimum(first, seg) - 1, 0)
    span = np.abs(seg - first) + 3
    dist, ang = np.zeros((M, S)), np.zeros((M, S))
    narrow = span <= _NARROW
    for rows, width in ((np.flatnonzero(narrow), _NARROW),
                        (np.flatnonzero(~narrow), int(span.max(initial=0)))):
        if len(rows):
            dist[rows], ang[rows] = _window(P, A, tip[rows], zax[rows], start[rows], width)
    return dist, ang


def _window(P, A, tip, zax, start, width):
    """:func:`_compare` of blocks whose segments are ``start`` … ``start + width − 1``."""
    idx = np.minimum(start[:, None] + np.arange(width), len(P) - 2)      # (M, W)
    a, b = P[idx], P[idx + 1]                                    # (M, W, 3)
    ab = b - a
    L2 = (ab * ab).sum(-1)
    rel = tip[:, :, None] - a[:, None]                           # (M, S, W, 3)
    u = np.clip((rel * ab[:, None]).sum(-1) / np.where(L2 > 0, L2, 1.0)[:, None], 0, 1)
    d = np.linalg.norm(rel - u[..., None] * ab[:, None], axis=-1)
    best = np.argmin(d, axis=2)                                  # (M, S)
    dist = np.take_along_axis(d, best[..., None], axis=2)[..., 0]
    ub = np.take_along_axis(u, best[..., None], axis=2)[..., 0]
    j = np.take_along_axis(idx, best, axis=1)
    w = A[j] * (1 - ub[..., None]) + A[j + 1] * ub[..., None]
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    return dist, np.arccos(np.clip((zax * w).sum(-1), -1, 1))


def _speeds(program: Program, tip: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Axis speeds (M, n) per unit of time of each block (NaN for G0 and block 0)."""
    M = len(Q)
    dq = np.abs(np.diff(np.vstack([Q[:1], Q]), axis=0))
    prev = np.vstack([tip[:1, -1], tip[:-1, -1]])
    path = np.linalg.norm(np.diff(np.concatenate([prev[:, None], tip], axis=1), axis=1),
                          axis=-1).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        time = np.where(program.inverse, 1.0 / program.feed, path / program.feed)
        speed = dq / time[:, None]
    g0 = np.array([m == "G0" for m in program.motion])
    speed[g0 | (np.arange(M) == 0)] = np.nan
    return speed
