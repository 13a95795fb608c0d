"""Classification of singular conditions: wrist, elbow, shoulder, translational.

Decided geometrically at the real poses found on each condition
(:mod:`~reconkin.singularity.roots`), with the numeric frames of the machine
(tolerance ``geom_tol``); at each pose the Jacobian (paper eq. 14–17, Filiposka,
Djuric, ElMaraghy 2014; the task Jacobian of :mod:`reconkin.tasks` at the tool point
for ``task=``) is first verified rank-deficient:

- ``"wrist"``: the last three axes (all rotational) are coplanar, typically two of them
  aligned (``sin q5 = 0``);
- ``"elbow"``: rotational joints 2 and 3 move the wrist centre along the same line:
  the arm is stretched or folded. For any arm (n ≠ 6, no spherical wrist, a
  translational joint 2): a condition in one rotational joint k (not joint 1, not a
  wrist joint) where the velocities of the wrist centre (the meeting point of the
  last three axes; else a point on the last rotational axis; else the last origin)
  produced by the arm's joints lose rank, joint k moving that point and the point off
  the first axis: the SCARA's ``sin q2 = 0``, a 7-joint arm's ``sin q4 = 0``;
- ``"shoulder"``: the wrist centre lies on the first axis (rotational joint 1) or, for
  an arm with a shoulder offset, joint 1 moves it within the plane that joints 2 and 3
  still span (their two velocity columns of J11 independent);
- ``"translational"``: the axes of the translational joints become dependent
  (parallel, or three coplanar);
- ``"tool-axis"`` (task ``"tool-axis"`` only): the joints turn the tool axis in fewer
  than two directions: the two tool-axis rows ``(y_tᵀω, −x_tᵀω)`` of the task Jacobian
  lose rank, e.g. a rotary axis parallel to the tool axis (a head-head mill at A = 0,
  the tool along C: turning C only spins the tool);
- ``"geometry"``: a factor in the geometry symbols only (no joint): where it holds the
  structure is singular everywhere;
- ``"other"``: none of these, or no real point was found on the condition.

A test that already holds at a generic pose (e.g. the parallel axes of a planar arm)
tells nothing and is ignored. The classes are listed in
:data:`~reconkin.singularity.report.CLASSES`.
"""

from __future__ import annotations

import numpy as np

from ..algebra import FLOAT
from ..kinematics import vector_columns
from ..model import MachineModel as Machine
from ..transforms import joint_weights
from .checks import _rank_ratio, _task_jacobian
from .determinants import has_spherical_wrist
from .report import CheckError, Condition
from .roots import _points_on
from .values import _Instance, _random_q

__all__: list[str] = []


def _classify(cond, ev, insts, pc, rng, zero_points, zero_tol, geom_tol, task="pose"):
    """``cond`` with its class and the number of points found on it, each verified
    rank-deficient (the task Jacobian of ``task``;
    :class:`~reconkin.singularity.report.CheckError` otherwise); the class is the one
    all points agree on, else ``"other"``."""
    if not cond.joints:
        return cond
    inst = insts[0]
    pts = _points_on(cond.expr, ev, inst, rng, cond.joints, zero_points, zero_tol)
    wrist = has_spherical_wrist(pc)
    q_generic = _random_q(inst, rng, 1)[0]
    generic = frozenset(_tests_at(inst, q_generic, geom_tol, wrist, task=task))
    elbow = None
    if len(cond.joints) == 1:
        elbow = (cond.joints[0], _arm_rank(inst, q_generic, geom_tol))
    classes = []
    for q in pts:
        J = _task_jacobian(inst.machine, q, task)
        if _rank_ratio(J) > zero_tol:
            raise CheckError(f"{inst.machine.name}: condition {cond} holds at "
                             f"q={q.tolist()} but the {task} Jacobian has full rank there")
        classes.append(_class_at(inst, q, geom_tol, wrist, generic, elbow, task))
    cls = classes[0] if classes and all(c == classes[0] for c in classes) else "other"
    return Condition(cond.expr, cond.joints, cls, cond.power, cond.block, len(pts))


def _class_at(inst: _Instance, q: np.ndarray, tol: float, has_wrist: bool,
              generic: frozenset = frozenset(), elbow=None, task: str = "pose") -> str:
    """The geometric class of a singular pose ``q`` (module docstring):
    the first of wrist, elbow, shoulder, translational whose test holds at ``q`` and
    not in ``generic`` (the tests that already hold at a generic pose, e.g. the
    parallel axes of a planar arm, which tell nothing). ``elbow``: ``(k, rank)`` for
    a condition in the single joint k, ``rank`` the arm's generic rank
    (:func:`_arm_rank`); ``task`` adds the tool-axis test for ``"tool-axis"``."""
    for name in _tests_at(inst, q, tol, has_wrist, elbow, task):
        if name not in generic:
            return name
    return "other"


def _wrist_point(m: Machine, T: np.ndarray, tol: float, L: float):
    """``(W, arm)``: the point where the last three (rotational) axes meet and the
    number of joints before them; when they do not meet (numerically, at this pose),
    the origin of frame n−1 (on the last axis) and n − 1 if the last joint is
    rotational, else the origin of the last frame and n."""
    n = m.n
    if n >= 4 and m.types[-3:] == "RRR":
        z, o = T[n - 3:n, :3, 2], T[n - 3:n, :3, 3]
        P = [np.eye(3) - np.outer(zi, zi) for zi in z]     # projectors across each axis
        x = np.linalg.lstsq(sum(P), sum(Pi @ oi for Pi, oi in zip(P, o)), rcond=None)[0]
        if all(np.linalg.norm(np.cross(zi, x - oi)) <= tol * L for zi, oi in zip(z, o)):
            return x, n - 3
    if m.joints[-1].is_rotational:
        return T[n - 1, :3, 3], n - 1          # on the last axis: that joint does not move it
    return T[n, :3, 3], n


def _point_columns(m: Machine, T: np.ndarray, point, joints: int) -> list[np.ndarray]:
    """Velocity of ``point`` per unit rate of each of the first ``joints`` joints: the
    linear rows of the vector method's columns (eq. 14–15,
    :func:`reconkin.kinematics.vector_columns`), ``T`` from ``fkine_all``."""
    frames = [tuple(Ti[:3].ravel()) for Ti in T[:joints]]
    cols = vector_columns(frames, joint_weights(m)[:joints], FLOAT, point=tuple(point))
    return [np.array(c[:3]) for c in cols]


def _arm_columns(m: Machine, T: np.ndarray, tol: float, L: float):
    """``(cols, W)``: velocities of the point W of :func:`_wrist_point` produced by the
    arm's joints (R columns divided by L, so both kinds are dimensionless)."""
    W, arm = _wrist_point(m, T, tol, L)
    cols = [c / L if m.joints[i].is_rotational else c
            for i, c in enumerate(_point_columns(m, T, W, arm))]
    return cols, W


def _rank(cols, tol: float) -> int:
    """Numeric rank of the vectors ``cols`` (singular values above ``tol`` · σ_max)."""
    if not cols:
        return 0
    s = np.linalg.svd(np.array(cols).T, compute_uv=False)
    return int(np.sum(s > tol * max(s[0], 1e-300))) if s[0] > 0 else 0


def _arm_rank(inst: _Instance, q: np.ndarray, tol: float) -> int:
    """Rank of the arm's velocities of the wrist centre (:func:`_arm_columns`) at ``q``."""
    T = inst.machine.fkine_all(q)
    return _rank(_arm_columns(inst.machine, T, tol, inst.length)[0], tol)


def _tests_at(inst: _Instance, q: np.ndarray, tol: float, has_wrist: bool,
              elbow=None, task: str = "pose") -> list[str]:
    """Every geometric test that holds at ``q``, in the order of :data:`CLASSES`."""
    m = inst.machine
    T = m.fkine_all(q)
    z = T[:, :3, 2]                      # z_k, k = 0..n
    o = T[:, :3, 3]
    n, L = m.n, inst.length
    out = []
    if n >= 3 and m.types[-3:] == "RRR":
        s = np.linalg.svd(z[n - 3:n].T, compute_uv=False)
        if s[-1] <= tol * s[0]:
            out.append("wrist")
    if has_wrist:
        cols = _point_columns(m, T, o[5], 3)        # J11: wrist-centre velocity, joints 1-3
        if m.joints[1].is_rotational and m.joints[2].is_rotational:
            u, w = cols[1], cols[2]
            nu, nw = np.linalg.norm(u), np.linalg.norm(w)
            if nu > tol * L and nw > tol * L and np.linalg.norm(np.cross(u, w)) <= tol * nu * nw:
                out.append("elbow")
        if m.joints[0].is_rotational:
            s23 = np.linalg.svd(np.array(cols[1:]).T, compute_uv=False)
            s = np.linalg.svd(np.array(cols).T, compute_uv=False)
            if np.linalg.norm(cols[0]) <= tol * L:
                out.append("shoulder")          # wrist centre on axis 1
            elif s23[-1] > tol * s23[0] and s[-1] <= tol * s[0]:
                out.append("shoulder")          # joint 1 moves c within joints 2-3's plane
    if elbow is not None and "elbow" not in out and _stretched(m, T, tol, L, *elbow):
        out.append("elbow")
    tcols = [z[i] for i in range(n) if not m.joints[i].is_rotational]
    if len(tcols) >= 2:
        s = np.linalg.svd(np.array(tcols), compute_uv=False)
        if s[-1] <= tol * s[0]:
            out.append("translational")
    if task == "tool-axis":
        turn = _task_jacobian(m, q, task)[3:5]         # (y_tᵀω, −x_tᵀω): dimensionless
        s = np.linalg.svd(turn, compute_uv=False)
        if s[0] == 0 or s[-1] <= tol * s[0] or s[0] <= tol:
            out.append("tool-axis")
    return out


def _stretched(m: Machine, T: np.ndarray, tol: float, L: float, k: int,
               generic_rank: int) -> bool:
    """The elbow test of any arm, for a condition in the single joint ``k``: joint k is
    rotational, neither the first joint nor one of the wrist, it moves the wrist centre
    W (:func:`_wrist_point`; the last origin without a wrist), W is off the first axis,
    and the arm's velocities of W lose rank against a generic pose. Since the
    condition involves q_k alone, the distance from the joints before k to W changes
    with q_k only, and the lost direction is that distance: the arm is stretched or
    folded at joint k (the SCARA's ``sin q2 = 0``, a 7-joint arm's ``sin q4 = 0``)."""
    cols, W = _arm_columns(m, T, tol, L)
    if not (2 <= k <= len(cols)) or not m.joints[k - 1].is_rotational:
        return False
    if np.linalg.norm(cols[k - 1]) <= tol:
        return False
    if m.joints[0].is_rotational and np.linalg.norm(cols[0]) <= tol:
        return False                                  # W on the first axis: shoulder
    return _rank(cols, tol) < generic_rank


def _everywhere_notes(pieces, insts, rng, zero_tol, geom_tol, task="pose"
                      ) -> tuple[str, ...]:
    """Notes for a structure singular everywhere (a block identically zero), after
    checking the numeric (task) Jacobian is rank-deficient at random poses; its class
    at a random pose when one test holds."""
    zero = [b for b, p in pieces if not p]
    notes = [f"identically zero: {', '.join(zero)} block; the structure is singular "
             f"everywhere"]
    for inst in insts:
        for q in _random_q(inst, rng, 3):
            J = _task_jacobian(inst.machine, q, task)
            if _rank_ratio(J) > zero_tol:
                raise CheckError(f"{inst.machine.name}: symbolic determinant is 0 but the "
                                 f"numeric {task} Jacobian has full rank at "
                                 f"q={q.tolist()}")
    if insts:
        inst = insts[0]
        q = _random_q(inst, rng, 1)[0]
        cls = _class_at(inst, q, geom_tol, has_wrist=False, task=task)
        if cls != "other":
            notes.append(f"class at random poses: {cls}")
    return tuple(notes)
