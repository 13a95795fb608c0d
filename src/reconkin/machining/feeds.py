"""Feeds and axis limits of the post-processor's blocks: each feed block's time
from its tip path and its feed, lengthened where an axis would pass its maximum
velocity or acceleration (:func:`feeds_and_times`), and a machine tool's limits for
the joints of its DH machine (:func:`axis_limits`). Inverse time (``G93``, F = 1 /
minutes) for a block that moves a rotary axis, units per minute (``G94``) otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MachineError
from .blocks import PostEvent, at
from .machine_tool import joint_axes, load_machine_tool

__all__ = ["feeds_and_times", "axis_limits", "ACCELERATION_ROUNDS"]


def feeds_and_times(Ts, src, Q, motion, feeds, rot, max_velocity, names,
                    max_acceleration=None) -> tuple:
    """Block times (min), F words, inverse-time flags and the feed-limited events of
    the blocks ``Q`` (M, n) at CL indices ``src`` (module docstring)."""
    p, _ = at(Ts, src)
    length = np.concatenate([[0.0], np.linalg.norm(np.diff(p, axis=0), axis=1)])
    dq = np.abs(np.concatenate([np.zeros((1, Q.shape[1])), np.diff(Q, axis=0)]))
    time = np.where(np.array(motion) == "G1", length / feeds, 0.0)
    limited = []
    if max_velocity is not None:
        vmax = np.asarray(max_velocity, dtype=float).reshape(Q.shape[1])
        need = (dq / vmax).max(axis=1)
        slow = (np.array(motion) == "G1") & (need > time * (1 + 1e-9))
        for k in np.flatnonzero(slow).tolist():
            j = int(np.argmax(dq[k] / vmax))
            limited.append(PostEvent("feed-limited", k, k, (names[j],),
                                     f"{names[j]} at its maximum velocity: the block takes "
                                     f"{need[k] * 60:.4g} s, not {time[k] * 60:.4g} s"))
        time = np.where(slow, need, time)
    if max_acceleration is not None:
        time, more = _accelerations(Q, time, np.array(motion) == "G1",
                                    np.asarray(max_acceleration, dtype=float), names)
        limited += more
    rotary_moves = (dq[:, np.array(rot)] > 1e-12).any(axis=1)
    inverse = (np.array(motion) == "G1") & rotary_moves
    with np.errstate(divide="ignore", invalid="ignore"):
        fval = np.where(np.array(motion) == "G0", np.nan,
                        np.where(inverse, 1.0 / np.maximum(time, 1e-12),
                                 np.where(time > 0, length / np.maximum(time, 1e-300),
                                          feeds)))
    return time, fval, inverse, limited


#: Rounds of :func:`_accelerations` at most. A slowed block changes its neighbours'
#: junctions, so a slowing travels one block a round; only the junctions next to a
#: block just slowed are looked at again, so a round is cheap once the front is
#: narrow (a 100,000-point program with a 20-turn spiral settles in some 10,000).
ACCELERATION_ROUNDS = 50_000


def _accelerations(Q, time, feed, amax, names):
    """Block times lengthened where an axis's velocity changes faster than its
    maximum acceleration between two consecutive feed blocks (the velocity of a
    block its step over its time, constant along it; the change taken over the
    mean of the two blocks' times): both blocks slowed by the square root of the
    excess, repeated until none is over (:data:`ACCELERATION_ROUNDS` at most). A
    simple model: no look-ahead, no jerk. Returns the times and the events."""
    t = time.astype(float).copy()
    step = np.concatenate([np.zeros((1, Q.shape[1])), np.diff(Q, axis=0)])
    both = feed[1:] & feed[:-1] & (t[1:] > 0) & (t[:-1] > 0)
    slowed = np.zeros(len(t), dtype=bool)
    worst = np.zeros(len(t), dtype=int)
    active = np.flatnonzero(both)                  # the junctions to look at: all, then
    over = np.zeros(0, dtype=bool)                 # those next to a block just slowed
    for _ in range(ACCELERATION_ROUNDS):
        if not len(active):
            break
        a, b = active, active + 1
        v0 = step[a] / (t[a, None] * 60.0)                       # per second
        v1 = step[b] / (t[b, None] * 60.0)
        ratio = (np.abs(v1 - v0) / ((t[a] + t[b]) * 30.0)[:, None] / amax).max(axis=1)
        over = ratio > 1 + 1e-9
        if not over.any():
            break
        grow = np.sqrt(ratio[over]) * 1.01        # a little more: no endless approach
        f = np.ones(len(t))
        np.maximum.at(f, a[over], grow)
        np.maximum.at(f, b[over], grow)
        worst[b[over]] = (np.abs(v1 - v0)[over] / amax).argmax(axis=1)
        changed = np.flatnonzero(f > 1)
        slowed[changed] = True
        t *= f
        near = np.unique(np.concatenate([changed - 1, changed]))
        near = near[(near >= 0) & (near < len(both))]
        active = near[both[near]]
    events = [PostEvent("feed-limited", k, k, (names[worst[k]],),
                        f"{names[worst[k]]} at its maximum acceleration: the block takes "
                        f"{t[k] * 60:.4g} s, not {time[k] * 60:.4g} s")
              for k in np.flatnonzero(slowed & (t > time * (1 + 1e-9))).tolist()]
    if over.any():
        first = int(active[over][0]) + 1
        events.append(PostEvent("over-tolerance", first, first, (),
                                f"{int(over.sum())} junction(s) still over an axis's "
                                f"maximum acceleration after {ACCELERATION_ROUNDS} rounds"))
    return t, events


def axis_limits(name, machine) -> tuple:
    """Each joint's maximum velocity (mm/min, rad/min) and acceleration (mm/s²,
    rad/s²; ∞ where the file gives none) when ``name`` is a machine-tool file or a
    shipped machine tool with ``machine``'s joints, else ``(None, None)`` (a DH
    machine file says no speeds)."""
    try:
        mt = load_machine_tool(name)
    except MachineError:
        return None, None
    axes = joint_axes(mt)
    if len(axes) != machine.n:
        return None, None

    def each(key):
        return [math.inf if getattr(a, key) is None else
                (math.radians(getattr(a, key)) if a.is_rotary else getattr(a, key))
                for a in axes]
    return each("max_velocity"), each("max_acceleration")
