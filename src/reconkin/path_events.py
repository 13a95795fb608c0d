"""What happens along a followed path: the events of :attr:`reconkin.path.PathResult.events`.

Kinds (:data:`KINDS`), each at a pose index (0-based in the library, ``pose`` + 1 in
the command line's output, where pose 1 is the first):

* ``branch-change``: some joint steps above the jump thresholds from the previous pose
  (a reconfiguration);
* ``rewind``: only R joints step above the threshold, each by a whole number of turns
  (the joint unwinds by about 2π·k; the pose is the same);
* ``limit``: a joint comes within ``limit_tol`` of a limit;
* ``singular-crossing``: σ_min of the scaled task Jacobian has a local minimum below
  ``singular_tol`` (the path passes through or next to a singular set);
* ``fast-swing``: no jump, but an R joint moves more than ``swing`` × ``jump_angle``
  in one step where σ_min is below ``swing_sigma`` (a continuous but fast rotary
  motion near a singularity: not a branch change).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["PathEvent", "KINDS", "events"]

#: The kinds of event, in the order they are listed at one pose.
KINDS = ("branch-change", "rewind", "limit", "singular-crossing", "fast-swing")


@dataclass(frozen=True)
class PathEvent:
    """One event along a path.

    Attributes
    ----------
    pose : int
        Index of the pose (0-based: 0 is the first).
    kind : str
        One of :data:`KINDS`.
    joints : tuple of int
        The joints concerned, numbered from 1 (empty for ``singular-crossing``).
    detail : str
        One line saying what happened.
    """

    pose: int
    kind: str
    joints: tuple
    detail: str

    def as_dict(self, base: int = 0) -> dict:
        """The event as plain values, the pose index counted from ``base``."""
        return {"pose": self.pose + base, "kind": self.kind, "joints": list(self.joints),
                "detail": self.detail}


def _names(idx) -> tuple:
    return tuple(int(i) + 1 for i in idx)


def _step_events(k: int, step: np.ndarray, threshold: np.ndarray, rot: np.ndarray,
                 swing: float, smin: float, swing_sigma: float,
                 names: Sequence[str]) -> list[PathEvent]:
    """The ``branch-change``, ``rewind`` or ``fast-swing`` of the step into pose k
    (the joints called ``names`` in the details)."""
    big = np.abs(step) > threshold
    if big.any():
        turns = np.round(step / (2 * np.pi))
        rest = np.abs(step - 2 * np.pi * turns)
        if (rot[big] & (turns[big] != 0) & (rest[big] <= threshold[big])).all() and \
                not (np.abs(np.where(big, 0, step)) > threshold).any():
            parts = [f"{names[i]} by {int(turns[i]):+d} turn(s)" for i in np.flatnonzero(big)]
            return [PathEvent(k, "rewind", _names(np.flatnonzero(big)),
                              "unwinds " + ", ".join(parts))]
        parts = [f"{names[i]} {step[i]:+.4g}" for i in np.flatnonzero(big)]
        return [PathEvent(k, "branch-change", _names(np.flatnonzero(big)),
                          "reconfiguration: " + ", ".join(parts))]
    fast = rot & (np.abs(step) > swing * threshold)
    if fast.any() and smin <= swing_sigma:
        parts = [f"{names[i]} {np.degrees(step[i]):+.3g} deg" for i in np.flatnonzero(fast)]
        return [PathEvent(k, "fast-swing", _names(np.flatnonzero(fast)),
                          "fast rotary motion: " + ", ".join(parts)
                          + f" in one step (sigma_min {smin:.3g})")]
    return []


def events(q: np.ndarray, margin: np.ndarray, sigma_min: np.ndarray, threshold: np.ndarray,
           rot: np.ndarray, *, limit_tol: float = 1e-3, singular_tol: float = 1e-3,
           swing: float = 0.5, swing_sigma: float = 0.05,
           names: Sequence[str] | None = None) -> list[PathEvent]:
    """The events along joint values ``q`` (N, n), in pose order.

    Parameters
    ----------
    q, margin : ndarray, shape (N, n)
        Joint values and their distance to the nearer limit.
    sigma_min : ndarray, shape (N,)
    threshold : ndarray, shape (n,)
        The jump thresholds (``jump_angle`` for R joints, ``jump_length`` for T).
    rot : ndarray of bool, shape (n,)
    limit_tol : float, default 1e-3
        A joint this close to a limit (rad, length unit) is at it.
    singular_tol : float, default 1e-3
        σ_min at most this is next to a singular set.
    swing : float, default 0.5
        Share of the jump threshold above which a continuous R step is fast.
    swing_sigma : float, default 0.05
        ... when σ_min of the step's end pose is at most this (near a singularity).
    names : sequence of str, optional
        The joints' names in the details (a machine's
        :attr:`~reconkin.model.MachineModel.joint_names`); default ``q1``..``qn``.
    """
    if names is None:
        names = [f"q{i}" for i in range(1, q.shape[1] + 1)]
    out: list[PathEvent] = []
    at_limit = margin <= limit_tol
    s = np.nan_to_num(sigma_min, nan=np.inf)
    step = np.diff(q, axis=0)
    moved = ((np.abs(step) > threshold).any(axis=1)
             | ((rot & (np.abs(step) > swing * threshold)).any(axis=1)
                & (s[1:] <= swing_sigma)))
    new = at_limit & ~np.vstack([np.zeros((1, q.shape[1]), dtype=bool), at_limit[:-1]])
    low = s <= singular_tol
    low &= np.concatenate([[True], s[1:] <= s[:-1]]) & np.concatenate([s[:-1] < s[1:], [True]])
    for k in np.flatnonzero(np.concatenate([[False], moved]) | new.any(axis=1) | low).tolist():
        if k and moved[k - 1]:
            out += _step_events(k, step[k - 1], threshold, rot, swing, float(s[k]),
                                swing_sigma, names)
        if new[k].any():
            out.append(PathEvent(k, "limit", _names(np.flatnonzero(new[k])),
                                 "at its limit: " + ", ".join(
                                     f"{names[i]} = {q[k, i]:.6g}"
                                     for i in np.flatnonzero(new[k]))))
        if low[k]:
            out.append(PathEvent(k, "singular-crossing", (),
                                 f"next to a singular set (sigma_min {s[k]:.3g})"))
    return out
