"""From cutter-location data to a five-axis program: :func:`post`.

The steps, each on the whole program at once:

1. **Targets.** Each CL point is a tool-axis target: the tool tip, and the tool axis
   (APT's ``i, j, k``: from the tip towards the spindle; the machine's tool z axis
   is compared with that direction once, :func:`tool_axis_sign`).
2. **Configurations** along the whole program by the global planner
   (:func:`reconkin.path.follow`, ``plan="global"``): every solution of every point
   (the closed form of a five-axis machine: the two rotary branches and the wraps of
   a rotary axis that turns more than once), the sequence of least weighted motion,
   no flip where a continuous sequence exists, rewinds only where the range forces
   them. ``q0`` / ``branch`` (a label such as ``"A+"``: the tilt axis's sign) say
   where to start.
3. **Pole handling.** Where the tool axis is within ``cone`` of the pole (the tool
   axis along the first rotary axis, which the pole leaves free), that axis is
   interpolated between its values where the stretch begins and ends, the second
   rotary axis brings the tool axis as near to the programmed one as that allows
   (within the cone angle) and the linear axes place the tip exactly
   (:func:`reconkin.ik.closed_form.held`). Each stretch is an event.
4. **Linearization.** With the axes interpolated linearly between blocks (a
   controller without tool-centre-point control), the tip leaves the programmed
   line and the tool axis its programmed turn; points are inserted (the CL point
   and axis interpolated, solved on the same branch) until, sampled along every
   block, the tip is within ``tolerance`` of the line and the axis within
   ``angle_tolerance``.
5. **Feed and axis limits.** Each feed block's time is its tip path over its feed
   (the CL feed, else ``feed``), lengthened where an axis would pass its maximum
   velocity, or its velocity would change faster than its maximum acceleration
   between two blocks (events); a block that moves a rotary axis is programmed in inverse
   time (``G93``, F = 1 / minutes), the others in mm/min (``G94``). Rapid points
   become ``G0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import MachineError
from ..ik import closed_form
from ..model import MachineModel as Machine
from .blocks import PostEvent, at
from .feeds import feeds_and_times
from .gcode import write_program

__all__ = ["post", "PostResult", "PostEvent", "axis_words", "tool_axis_sign",
           "DEFAULT_CONE", "DEFAULT_TOLERANCE", "DEFAULT_ANGLE_TOLERANCE", "DEFAULT_FEED"]

#: Half-angle of the cone about the pole within which the free axis is held (rad).
DEFAULT_CONE = math.radians(0.5)
#: Largest distance of the tip from the programmed line between blocks (mm).
DEFAULT_TOLERANCE = 0.01
#: Largest angle of the tool axis from its programmed turn between blocks (rad).
DEFAULT_ANGLE_TOLERANCE = math.radians(0.05)
#: Feed where the CL data gives none (mm/min).
DEFAULT_FEED = 1000.0
#: Points along each block where the deviation is measured (as the verifier does:
#: at k / SAMPLES, k = 1 … SAMPLES).
SAMPLES = 8
#: What the rounding of the G-code words (1e-5 mm, 1e-5°) may add to a deviation,
#: kept free of the tolerance (mm; rad for the axis).
ROUNDING = 5e-4
#: Halvings of a block at most.
MAX_DEPTH = 16


@dataclass(frozen=True)
class PostResult:
    """The blocks of a program (:func:`post`).

    Attributes
    ----------
    q : ndarray, shape (M, n)
        Axis values at the end of each block (rotary in rad, linear in mm).
    motion : tuple of str
        ``"G0"`` or ``"G1"``.
    feed : ndarray, shape (M,)
        F: mm/min (``G94``) or 1/min (``G93``, where ``inverse``); NaN for G0.
    inverse : ndarray of bool, shape (M,)
    time : ndarray, shape (M,)
        Minutes a feed block takes (0 for G0).
    source : ndarray, shape (M,)
        Where each block is in the CL data: the point's index, fractional for an
        inserted point.
    names : tuple of str
        The axis words, in joint order.
    rotary : tuple of bool
    events : list of PostEvent
    summary : dict
        Points in and blocks out, inserted points, the largest deviations measured,
        the pole stretches, rewinds, feed-limited blocks, the slowest blocks, the
        program's time.
    """

    q: np.ndarray
    motion: tuple
    feed: np.ndarray
    inverse: np.ndarray
    time: np.ndarray
    source: np.ndarray
    names: tuple
    rotary: tuple
    events: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    def program(self, dialect: str = "generic", title: str = "reconkin post",
                tolerance: float | None = None) -> str:
        """The G-code (:func:`reconkin.machining.gcode.write_program`)."""
        return write_program(self.names, self.rotary, self.q, motion=self.motion,
                             feed=self.feed, inverse=self.inverse, dialect=dialect,
                             title=title, tolerance=tolerance)

    def csv(self) -> str:
        """The blocks as CSV: block, motion, each axis (degrees for rotary), feed,
        inverse time, source point."""
        head = ["block", "motion", *[f"{n} [{'deg' if r else 'mm'}]"
                                     for n, r in zip(self.names, self.rotary)],
                "feed", "inverse_time", "source"]
        shown = np.where(np.array(self.rotary), np.degrees(self.q), self.q)
        rows = [",".join(head)]
        for k, (row, m) in enumerate(zip(shown.tolist(), self.motion)):
            f = "" if math.isnan(self.feed[k]) else repr(float(self.feed[k]))
            rows.append(",".join([str(k + 1), m, *map(repr, row), f,
                                  str(int(self.inverse[k])), repr(float(self.source[k]))]))
        return "\n".join(rows) + "\n"


def axis_words(machine: Machine) -> tuple:
    """The G-code word of each joint: the machine's joint names where it has them
    (``name = "C"`` in the machine file), else from the axes at q = 0: a linear axis
    along the world x, y or z is X, Y or Z, a rotary axis about them A, B or C.
    MachineError when that does not name every axis once (give the names)."""
    names = getattr(machine, "joint_names", None)
    default = tuple(f"q{i + 1}" for i in range(machine.n))
    if names is not None and tuple(names) != default:
        return tuple(names)
    J = machine.jacobian(np.clip(np.zeros(machine.n), machine.limits[:, 0],
                                 machine.limits[:, 1]))
    words = []
    for j, row in enumerate(machine.dh):
        v = J[3:, j] if row.rot else J[:3, j]
        k = int(np.argmax(np.abs(v)))
        if abs(abs(v[k]) - np.linalg.norm(v)) > 1e-9 * max(np.linalg.norm(v), 1e-300):
            raise MachineError(f"{machine.name}: axis {j + 1} is not along a world axis: "
                               f"give the axes names (name = \"C\" in the machine file)")
        words.append(("ABC" if row.rot else "XYZ")[k])
    if len(set(words)) != len(words):
        raise MachineError(f"{machine.name}: the axes would be named {' '.join(words)}: "
                           f"give them names (name = \"C\" in the machine file)")
    return tuple(words)


def tool_axis_sign(machine: Machine) -> float:
    """+1 when the machine's tool z axis points from the tip towards the spindle
    (as APT's ``i, j, k``), −1 when towards the part: the sign of z · (o − tip) at
    q = 0, o the origin of the last DH frame (before the tool placement); +1 when
    the tool placement has no length along z."""
    from ..compiled_state import compiled
    q = np.clip(np.zeros(machine.n), machine.limits[:, 0], machine.limits[:, 1])
    T = machine.fkine(q)
    tool = compiled(machine).frames[1]
    o = T if tool is None else T @ np.linalg.inv(tool)          # the last DH frame
    d = float(np.dot(T[:3, 2], o[:3, 3] - T[:3, 3]))
    return -1.0 if d < -1e-9 else 1.0


def _targets(points: np.ndarray, axes: np.ndarray, sign: float) -> np.ndarray:
    """Tool-axis targets (N, 4, 4): position the point, z the axis (times ``sign``),
    x any unit vector normal to it."""
    z = axes * sign
    a = np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = a - (a * z).sum(1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    T = np.zeros((len(points), 4, 4))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = x, np.cross(z, x), z
    T[:, :3, 3], T[:, 3, 3] = points, 1.0
    return T


def _pole_angle(cf, axes_world: np.ndarray) -> np.ndarray:
    """The angle of each tool axis (N, 3) from the pole, the first rotary axis's own
    direction in the world (either sense)."""
    v = axes_world @ np.reshape(cf.axes[0], (3, 3))             # in the axis's frame
    return np.arctan2(np.hypot(v[:, 0], v[:, 1]), np.abs(v[:, 2]))


def post(machine: Machine, points, axes, feed=None, rapid=None, *,
         cone: float = DEFAULT_CONE, tolerance: float = DEFAULT_TOLERANCE,
         angle_tolerance: float = DEFAULT_ANGLE_TOLERANCE, default_feed: float = DEFAULT_FEED,
         max_velocity: "Sequence[float] | None" = None,
         max_acceleration: "Sequence[float] | None" = None, q0=None, branch=None,
         retract: float | None = None, progress=None) -> PostResult:
    """The program of the CL points (N, 3) and tool axes (N, 3) on ``machine`` (a
    five-axis machine: two rotary and three linear axes). See the module docstring.

    Parameters
    ----------
    machine : Machine
    points, axes : array_like, shape (N, 3)
        Tool tips (mm) and tool axes (from the tip towards the spindle; normalized).
    feed : array_like, shape (N,), optional
        mm/min of the motion to each point (NaN: ``default_feed``).
    rapid : array_like of bool, shape (N,), optional
        The motion to the point is a rapid (G0).
    cone : float, default 0.5° (rad)
        Half-angle about the pole within which the free axis is held.
    tolerance : float, default 0.01 (mm)
    angle_tolerance : float, default 0.05° (rad)
    default_feed : float, default 1000 (mm/min)
    max_velocity : sequence of float, optional
        Per axis: mm/min, rad/min for rotary axes.
    max_acceleration : sequence of float, optional
        Per axis: mm/s², rad/s² for rotary axes (a block's time is lengthened where
        an axis's velocity would change faster between it and the next).
    q0, branch
        Where to start (:func:`reconkin.path.follow`), e.g. ``branch="A+"``.
    retract : float, optional
        A clearance (mm): a forced rewind or change of branch is then done as a
        retract along the tool axis, the rotation and a plunge, at rapid (three
        blocks); without it the axes move in one block, which the verifier flags.
    """
    from ..path import follow
    cf = closed_form.closed_form(machine, "tool-axis")
    if cf is None or cf.kind != "five-axis":
        raise MachineError(f"{machine.name}: post needs a five-axis machine (two rotary "
                           f"and three linear axes) in the tool-axis task: "
                           f"{closed_form.why_not(machine, 'tool-axis')}")
    P, A = _points(points, axes)
    N = len(P)
    F = np.full(N, np.nan) if feed is None else np.asarray(feed, dtype=float).reshape(N)
    R = np.zeros(N, dtype=bool) if rapid is None else np.asarray(rapid, dtype=bool).reshape(N)
    for value, what in ((cone, "cone"), (tolerance, "tolerance"),
                        (angle_tolerance, "angle_tolerance"), (default_feed, "feed")):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise MachineError(f"{what} must be a positive number, got {value!r}")
    names, rot = axis_words(machine), tuple(bool(r.rot) for r in machine.dh)
    sign = tool_axis_sign(machine)
    Ts = _targets(P, A, sign)
    r = follow(machine, Ts, task="tool-axis", q0=q0, branch=branch, progress=progress)
    Q = np.array(r.q)
    events = [PostEvent("not-reached", k, k, (), f"CL point {k + 1} not reached")
              for k in np.flatnonzero(~r.reached).tolist()]
    events += [PostEvent(e.kind, e.pose, e.pose, tuple(names[j - 1] for j in e.joints),
                         e.detail) for e in r.events if e.kind in ("rewind", "branch-change")]
    Q, pole = _poles(machine, cf, Ts, A * sign, Q, cone, names)
    held = np.zeros(N, dtype=bool)
    for a, b, _ in pole:
        held[a:b + 1] = True
    events = [e for e in events if not (e.kind == "branch-change"      # turned at the pole
                                        and held[max(e.first - 1, 0):e.first + 1].any())]
    events += [PostEvent("pole", a, b, (names[cf.rot[0]],), d) for a, b, d in pole]
    from ..ik.targets import solver_constants
    jump = np.where(rot, math.radians(30), 0.1 * solver_constants(machine)[0])
    Q, src, inserted, dev, short = _linearize(machine, cf, Ts, Q, tolerance, angle_tolerance,
                                              cone, r.reached, held, jump)
    events = [PostEvent(e.kind, int(np.searchsorted(src, e.first)),     # CL point → block
                        int(np.searchsorted(src, e.last)), e.axes, e.detail) for e in events]
    rapid_block = np.array([k == 0 or bool(R[int(math.ceil(s - 1e-9))])
                            for k, s in enumerate(src)])   # the first: a rapid to it
    if retract is not None:
        if not (isinstance(retract, (int, float)) and math.isfinite(retract) and retract > 0):
            raise MachineError(f"retract must be a positive clearance, got {retract!r}")
        Q, src, rapid_block, events = _retracts(machine, Ts, Q, src, rapid_block, jump,
                                                retract, events, names)
    motion = tuple("G0" if g else "G1" for g in rapid_block)
    feeds = np.interp(np.ceil(src - 1e-9), np.arange(N), np.where(np.isnan(F), default_feed, F))
    time, fval, inv, limited = feeds_and_times(Ts, src, Q, motion, feeds, rot, max_velocity,
                                               names, max_acceleration)
    events += limited
    events.sort(key=lambda e: (e.first, e.kind))
    if short:
        events.append(PostEvent("over-tolerance", 0, len(Q) - 1, (),
                                f"{short} block(s) still over the tolerances (halved "
                                f"{MAX_DEPTH} times, or a point between not reached)"))
    summary = {"points_in": N, "blocks_out": len(Q), "inserted": inserted,
               "max_deviation_mm": dev[0], "max_axis_deviation_rad": dev[1],
               "pole_stretches": len(pole), "rewinds": sum(e.kind == "rewind" for e in events),
               "feed_limited_blocks": len(limited), "time_min": float(time.sum()),
               "slowest_blocks": [int(k) for k in np.argsort(-time)[:5] if time[k] > 0]}
    return PostResult(Q, motion, fval, inv, time, src, names, rot, events, summary)


def _points(points, axes) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(points, dtype=float)
    A = np.asarray(axes, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or A.shape != P.shape or not len(P):
        raise MachineError(f"points and axes must have one shape (N, 3), N ≥ 1; got "
                           f"{P.shape} and {A.shape}")
    if not (np.isfinite(P).all() and np.isfinite(A).all()):
        raise MachineError("points and axes must be finite")
    norm = np.linalg.norm(A, axis=1)
    if (norm < 1e-12).any():
        raise MachineError(f"tool axis {int(np.argmax(norm < 1e-12)) + 1} has length 0")
    return P, A / norm[:, None]


def _poles(machine, cf, Ts, z, Q, cone, names):
    """``Q`` with the free axis interpolated through each stretch within ``cone`` of
    the pole (:func:`reconkin.ik.closed_form.held`), and the stretches (first, last
    CL index, one line)."""
    near = _pole_angle(cf, z) <= cone
    a = cf.rot[0]
    out, stretches = Q.copy(), []
    k, N = 0, len(Q)
    while k < N:
        if not near[k]:
            k += 1
            continue
        e = k
        while e + 1 < N and near[e + 1]:
            e += 1
        lo = Q[k - 1, a] if k else Q[e + 1, a] if e + 1 < N else Q[k, a]
        hi = Q[e + 1, a] if e + 1 < N else lo
        t = (np.arange(k, e + 1) - (k - 1)) / (e - k + 2)
        hold = lo + (hi - lo) * t
        H = closed_form.held(machine, cf, Ts[k:e + 1], hold)
        good = np.isfinite(H).all(axis=1)
        out[k:e + 1][good] = H[good]
        F = machine.fkine_batch(out[k:e + 1], backend="reference")
        dev = np.degrees(np.arccos(np.clip((F[:, :3, 2] * Ts[k:e + 1, :3, 2]).sum(1), -1, 1)))
        stretches.append((k, e, f"within {math.degrees(cone):g} deg of the pole: "
                                f"{names[a]} from {math.degrees(lo):.4g} to "
                                f"{math.degrees(hi):.4g} deg over CL points {k + 1}-{e + 1}, "
                                f"tool axis off by at most {dev.max():.3g} deg"))
        k = e + 1
    return out, stretches


def _deviation(machine, Ts, Q, src, samples=SAMPLES, blocks=None):
    """Per block (from point k to k + 1; all M − 1, or those of ``blocks``): the
    largest distance of the tip, the axes moving linearly between the points, from
    the programmed line, and of the tool axis from the programmed axes' turn (rad),
    sampled at ``samples`` inner points."""
    k = np.arange(len(Q) - 1) if blocks is None else np.asarray(blocks)
    t = (np.arange(1, samples + 1) / samples)[None, :, None]
    Qs = Q[k, None] + (Q[k + 1, None] - Q[k, None]) * t          # (B, S, n)
    F = machine.fkine_batch(Qs.reshape(-1, Q.shape[1]), backend="reference")
    F = F.reshape(len(k), samples, 4, 4)
    p0, p1 = at(Ts, src[k]), at(Ts, src[k + 1])
    seg = (p1[0] - p0[0])[:, None]
    rel = F[..., :3, 3] - p0[0][:, None]
    L2 = (seg * seg).sum(-1)
    u = np.clip((rel * seg).sum(-1) / np.where(L2 > 0, L2, 1.0), 0, 1)
    dist = np.linalg.norm(rel - u[..., None] * seg, axis=-1).max(axis=1)
    za, zb = p0[1][:, None], p1[1][:, None]
    w = za + (zb - za) * u[..., None]                            # the programmed turn
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    ang = np.arccos(np.clip((F[..., :3, 2] * w).sum(-1), -1, 1)).max(axis=1)
    return dist, ang


def _linearize(machine, cf, Ts, Q, tolerance, angle_tolerance, cone, reached, held, jump):
    """Blocks inserted until every block is within the tolerances: ``(Q, source,
    inserted, (largest distance, largest angle), blocks still over)``. An inserted
    point is solved nearest to the mean of its neighbours' axis values (the same
    branch); within ``cone`` of the pole with the free axis held at that mean, and
    there the tool axis may be off by the cone angle too. Left as they are: blocks
    to or from a point not reached, and blocks where an axis jumps (a step above
    ``jump``: a rewind or a change of branch, reported as such). Only the new
    blocks are measured again after each round; a block is halved
    :data:`MAX_DEPTH` times at most."""
    from ..ik.branches import nearest_batch
    src = np.arange(len(Q), dtype=float)
    if len(Q) < 2:
        return Q, src, 0, (0.0, 0.0), 0
    dist, ang = _deviation(machine, Ts, Q, src)
    inserted, stuck = 0, np.zeros(len(Q) - 1, dtype=bool)
    for depth in range(MAX_DEPTH + 1):
        lo, hi = np.floor(src).astype(int), np.ceil(src).astype(int)
        ends = reached[lo] & reached[hi]
        near = held[lo] | held[hi]
        pole = near[1:] | near[:-1]
        jumps = (np.abs(np.diff(Q, axis=0)) > jump).any(axis=1) & ~pole
        use = ends[1:] & ends[:-1] & ~jumps
        slack = np.where(pole, cone, 0.0)
        over = use & ((dist > tolerance - ROUNDING)
                      | (ang > angle_tolerance + slack - ROUNDING * 1e-3))
        bad = np.flatnonzero(over & ~stuck)
        if not len(bad) or depth == MAX_DEPTH:
            return (Q, src, inserted, (float(np.where(use, dist, 0).max()),
                                       float(np.where(use, ang - slack, 0).max())),
                    int(over.sum()))
        mid = (src[bad] + src[bad + 1]) / 2
        T = _between(Ts, mid)
        guess = (Q[bad] + Q[bad + 1]) / 2
        q = nearest_batch(machine, cf, T, guess)
        pole = _pole_angle(cf, T[:, :3, 2]) <= cone
        if pole.any():
            q[pole] = closed_form.held(machine, cf, T[pole], guess[pole, cf.rot[0]])
        keep = np.isfinite(q).all(axis=1)
        stuck[bad[~keep]] = True
        bad, mid, q = bad[keep], mid[keep], q[keep]
        if not len(bad):
            continue
        place = bad + 1                                      # the new points' places
        Q, src = np.insert(Q, place, q, axis=0), np.insert(src, place, mid)
        new = place + np.arange(len(place))                  # in the new order
        dist, ang = np.insert(dist, place, 0.0), np.insert(ang, place, 0.0)
        stuck = np.insert(stuck, place, False)
        redo = np.unique(np.concatenate([new - 1, new]))
        d, g = _deviation(machine, Ts, Q, src, blocks=redo)
        dist[redo], ang[redo] = d, g
        inserted += len(place)
    return Q, src, inserted, (0.0, 0.0), 0


def _retracts(machine, Ts, Q, src, rapid, jump, clearance, events, names):
    """Each block where an axis jumps (a rewind, a change of branch) made a retract
    along the tool axis by ``clearance``, the turn at that height and the plunge:
    two rapid blocks inserted before it (their source: the point they leave)."""
    steps = (np.abs(np.diff(Q, axis=0)) > jump).any(axis=1)
    where = np.flatnonzero(steps) + 1
    if not len(where):
        return Q, src, rapid, events
    lin = [j for j, r in enumerate(machine.dh) if not r.rot]
    sign = tool_axis_sign(machine)                   # the target's z: towards the spindle
    up = []
    for k in where.tolist():
        for q, s in ((Q[k - 1], src[k - 1]), (Q[k], src[k])):
            J = machine.jacobian(q)[:3, lin]
            axis = at(Ts, np.array([s]))[1][0]
            lift = np.array(q)
            lift[lin] += np.linalg.lstsq(J, clearance * axis * sign, rcond=None)[0]
            up.append(lift)
    places = np.repeat(where, 2)
    Q = np.insert(Q, places, np.array(up), axis=0)
    src = np.insert(src, places, np.repeat(src[where - 1], 2))
    rapid = np.insert(rapid, places, True)
    moved = [PostEvent(e.kind, e.first + 2 * int(np.searchsorted(where, e.first, "right")),
                       e.last + 2 * int(np.searchsorted(where, e.last, "right")), e.axes,
                       e.detail + (f"; done as a retract by {clearance:g} mm, the turn and "
                                   f"the plunge" if e.first in where.tolist() else ""))
             for e in events]
    return Q, src, rapid, moved


def _between(Ts, s):
    """Targets at fractional CL indices ``s``: the tip interpolated on the line, the
    axis on its turn."""
    p, z = at(Ts, s)
    T = np.zeros((len(s), 4, 4))
    a = np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = a - (a * z).sum(1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3] = x, np.cross(z, x), z, p
    T[:, 3, 3] = 1.0
    return T
