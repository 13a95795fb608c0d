"""Determinant strategies: the polynomial det J (or its maximal minors) of a machine.

All three work on the Jacobian (paper eq. 14–17, Filiposka, Djuric, ElMaraghy 2014,
rows ``(v, ω)``) held as polynomials in the sines and cosines of the angles
(:class:`~reconkin.singularity.polys.PolyChain`), in frame-1 coordinates (the frame
change of eq. 21). A rotation ``diag(R, R)`` of all columns and a change of the
reference point, ``v_c = v_p + ω × (c − p)`` (a unimodular block-triangular factor),
both keep det J.

- ``"wrist-decoupled"`` (n = 6, joints 4–6 rotational, axes 4–6 meeting in one point,
  :func:`has_spherical_wrist`, an exact polynomial identity): at the wrist centre c the
  Jacobian is block lower-triangular, so ``det J = det J11 · det J22``, with J11 the
  linear velocity of c produced by joints 1–3 (eq. 14–15) and J22 the wrist axes
  ``[z3 z4 z5]``, computed in frame 3;
- ``"full"``: the determinant of the square task Jacobian (6×6 for the pose, 3×3 for
  the position, 5×5 for the tool axis), at the tool point;
- ``"gram"`` (n ≠ rows): the maximal minors of the task Jacobian J, whose squares sum
  (Cauchy–Binet) to ``det(JᵀJ)`` (n < rows) or ``det(JJᵀ)`` (n > rows).

Task rows (each task's ``jacobian`` of :mod:`reconkin.tasks`, run over the ring), at the tool point ``p = p_n + R_n·t`` (the tool
offset t of the ``[tool]`` placement, :meth:`PolyChain.tool_frame`):

- ``"pose"``: ``(v, ω)``, 6 rows;
- ``"position"``: ``v``, 3 rows;
- ``"tool-axis"``: ``v`` and ``(y_tᵀω, −x_tᵀω)``, 5 rows, x_t and y_t the tool
  frame's axes: the rate of the tool axis along them, without the spin about it.

All are taken in frame-1 axes: a rotation of the linear rows and of ω together (the
``[base]`` placement, the frame change of eq. 21) leaves ``x_tᵀω`` unchanged and
multiplies every maximal minor by a determinant 1, so no condition depends on it.

Determinants are expanded without division and reduced with ``sin² + cos² = 1`` after
every product (:meth:`~reconkin.singularity.polys.PolyChain.det`).
"""

from __future__ import annotations

import itertools

from ..tasks import task_of
from .polys import PolyChain

__all__ = ["has_spherical_wrist"]


def has_spherical_wrist(pc: PolyChain) -> bool:
    """Joints n−2..n rotational and their axes through one point, the origin of frame
    n−1 (standard DH: ``a_{n-2} = a_{n-1} = d_{n-1} = 0`` in the usual case), checked
    as exact polynomial identities: ``z × (c − o) = 0`` for each of the three axes."""
    m = pc.machine
    if m.n != 6 or m.types[3:] != "RRR":
        return False
    F = pc.frames_from(3)                 # ^3T_3 .. ^3T_6
    c = F[2][1]                           # origin of frame 5 in frame 3
    for k in (0, 1, 2):
        R, p = F[k]
        z = [R[r][2] for r in range(3)]
        if any(pc.cross(z, [pc.reduce(a - b) for a, b in zip(c, p)])):
            return False
    return True


def _wrist_decoupled(pc: PolyChain):
    """[("arm", det J11), ("wrist", det J22)] at the wrist centre (module docstring;
    the columns are the paper's eq. 14–15)."""
    F = pc.frames_in_1()
    c = F[5][1]                                           # wrist centre, frame 1
    arm = pc.jacobian_columns(F, c, (1, 2, 3))
    J11 = [[arm[j][0][r] for j in range(3)] for r in range(3)]
    F3 = pc.frames_from(3)
    J22 = [[F3[j][0][r][2] for j in range(3)] for r in range(3)]   # [z3 z4 z5], frame 3
    return [("arm", pc.det(J11)), ("wrist", pc.det(J22))]


def _rows(pc: PolyChain, task: str = "pose"):
    """The task Jacobian (module docstring) as lists of n ring elements, one per row,
    frame-1 axes, at the tool point (the columns of eq. 14–15): the task's own rows
    (:class:`reconkin.tasks.Task`) over the ring."""
    F = pc.frames_in_1()
    R, p = pc.tool_frame(F)
    cols = pc.jacobian_columns(F, p, range(1, pc.machine.n + 1))
    Rf = [R[i][j] for i in range(3) for j in range(3)]
    t = task_of(task)
    out = []
    for c in cols:
        given = [*c[0], *c[1]]          # entries of the columns, reduced already
        out.append([x if any(x is y for y in given) else pc.reduce(x)
                    for x in t.jacobian(Rf, c[0], c[1])])
    return [list(row) for row in zip(*out)]


def _full(pc: PolyChain, task: str = "pose"):
    """[("full", det J)], J the square task Jacobian in frame-1 axes at the tool point."""
    return [("full", pc.det(_rows(pc, task)))]


def _maximal_minors(pc: PolyChain, task: str = "pose") -> list:
    """Every maximal minor of the task Jacobian J (k rows): the n×n row subsets
    (n < k) or k×k column subsets (n > k). By Cauchy–Binet det(JᵀJ) (or det(JJᵀ)) is
    the sum of their squares."""
    M = _rows(pc, task)
    n, k = pc.machine.n, len(M)
    if n < k:
        subs = ([[M[r][j] for j in range(n)] for r in S]
                for S in itertools.combinations(range(k), n))
    else:
        subs = ([[M[r][j] for j in S] for r in range(k)]
                for S in itertools.combinations(range(n), k))
    return [pc.det(sub) for sub in subs]
