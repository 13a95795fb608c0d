"""Closed-form inverse kinematics: every solution of a target, from the geometry.

Three shapes of machine are solved in closed form (:func:`closed_form` says which,
and :func:`why_not` why not), all for N targets at once:

* **arm** (task ``pose``): six joints, joints 1–3 each R or T with any table values,
  joints 4–6 R with a spherical wrist (a₄ = a₅ = d₅ = 0, sin α₄ ≠ 0, sin α₅ ≠ 0):
  every structure of the CNC-R GKM, the PUMA 560 and the PA10-6C. The wrist centre
  ``p = o₆ − R₆ (a₆, d₆ sin α₆, d₆ cos α₆)`` (base and tool removed) depends on
  joints 1–3 only; joints 4–6 then turn frame 3 onto the target's rotation;
* **position** (task ``position``): three joints placing the tool point, each R or T;
* **five-axis** (task ``tool-axis``): two R and three T joints in any order (the
  five-axis machines): the R joints alone set the tool axis (Paden–Kahan
  subproblem 2, :func:`~reconkin.ik.subproblems.two_rotations`: two solutions, the
  branches A+ and A−, or the pole where the first rotary axis is free), the T joints
  then place the tool point (a 3×3 linear system).

Joints 1–3 are placed by the elimination of :mod:`reconkin.ik.positioner` (one
equation in q₃ whose real roots give joint 3, then joints 2 and 1): up to 4
positions × 2 wrists for an arm.

A structure whose joints 1 and 2 cannot place a point in 3-D (joints 1 and 2
translating along parallel lines, or R joints 1 and 2 on one line: a₁ = 0 and
sin α₁ = 0) is singular everywhere, and :func:`why_not` says so. So is one whose
joint 3 does not move the wrist centre (its axis through it: ``f`` does not depend
on q₃); that one is still solved: with q₃ held at a sample, the wrist centre is
reached or not by joints 1–2 alone (exactly: the candidate is verified), and
:attr:`ClosedForm.everywhere` says that q₃ is free.

Examples
--------
>>> import numpy as np, reconkin
>>> m = reconkin.load("puma560")
>>> cf = closed_form(m, "pose")
>>> cf.kind
'arm'
>>> Q, ok, free = solve(m, cf, m.fkine([0.1, -0.5, 0.3, 0.2, 0.6, -0.4])[None])
>>> int(ok.sum())
8
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled_state import compiled
from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import check_option
from ..tasks import check_task
from .positioner import ZERO, Positioner, positioner
from .subproblems import rx_matrix, rz, two_rotations

__all__ = ["ClosedForm", "Positioner", "closed_form", "why_not", "solve", "verified",
           "held"]



@dataclass(frozen=True)
class ClosedForm:
    """How a machine is solved in closed form (module docstring): ``kind`` is
    ``"arm"``, ``"position"`` or ``"five-axis"``; ``positioner`` places the wrist
    centre or the tool point; ``rot`` the R joints of a five-axis machine;
    ``everywhere`` says why the machine is singular everywhere when it is (joint 3
    does not move the point that joints 1–3 place: it is held at a sample);
    ``axes``, of a five-axis machine, the rotations ``P0, P1, P2`` (each 9 values,
    row by row) with the tool's rotation ``P0 Rz(θa) P1 Rz(θb) P2``."""

    kind: str
    task: str
    positioner: "Positioner | None" = None
    rot: tuple = ()
    everywhere: "str | None" = None
    axes: tuple = ()


def _exact(machine: Machine) -> bool:
    """Every joint R or T (a weight of 1 on θ or on d)."""
    return all(j.kind.weights in ((1, 0), (0, 1)) for j in machine.joints)


def _span(machine: Machine, L: float) -> tuple:
    """The range of joint 3 where it is a T joint (its limits, else ±L): where the
    samples of a free joint 3 are spread."""
    lo, hi = machine.limits[2]
    return (lo if np.isfinite(lo) else -L, hi if np.isfinite(hi) else L)


def _analyse(machine: Machine, task: str) -> "ClosedForm | str":
    """The :class:`ClosedForm` of ``machine`` for ``task``, or why there is none."""
    from .targets import solver_constants
    L = solver_constants(machine)[0]
    if not _exact(machine):
        return "a joint is neither a plain R nor a plain T joint"
    rows, n = machine.dh, machine.n
    if task == "pose":
        if n != 6 or not all(r.rot for r in rows[3:]):
            return "not six joints with R joints 4-6"
        r4, r5 = rows[3], rows[4]
        if abs(r4.a) > ZERO * L or abs(r5.a) > ZERO * L or abs(r5.d) > ZERO * L:
            return "the wrist is not spherical (a4 = a5 = d5 = 0)"
        if abs(r4.sa) <= ZERO or abs(r5.sa) <= ZERO:
            return "singular everywhere: two wrist axes are parallel (sin alpha4 or sin alpha5 = 0)"
        pos = positioner(rows, (0.0, 0.0, r4.d), L, _span(machine, L))
        kind = "arm"
    elif task == "position":
        if n != 3:
            return "not three joints"
        tool = compiled(machine).frames[1]
        pos = positioner(rows, (0.0, 0.0, 0.0) if tool is None else tuple(tool[:3, 3]), L,
                          _span(machine, L))
        kind = "position"
    else:
        rot = tuple(j for j, r in enumerate(rows) if r.rot)
        if n != 5 or len(rot) != 2:
            return "not five joints of which two are R"
        return _five_axis_check(machine, rot)
    if isinstance(pos, str):
        return "singular everywhere: " + pos
    if _rank_deficient(machine, list(range(6 if kind == "arm" else 3)), list(range(n))):
        point = "wrist centre" if kind == "arm" else "tool point"
        if not pos.solve(np.random.default_rng(0).normal(size=(2, 3)) * L)[2]:
            return (f"singular everywhere: the {task} Jacobian loses rank at every "
                    f"configuration")
        return ClosedForm(kind, task, pos, everywhere=(
            f"singular everywhere: joint 3 does not move the {point}, so q3 is free "
            f"wherever the target is reached (the solutions are samples at one q3)"))
    return ClosedForm(kind, task, pos)


def _rank_deficient(machine: Machine, rows, cols) -> bool:
    """The Jacobian's ``rows`` × ``cols`` (rows (v, ω) scaled by L) lose rank at 8
    random configurations: the structure is singular everywhere."""
    from ..kernels import jacobian_batch
    from .targets import solver_constants
    L = solver_constants(machine)[0]
    rng = np.random.default_rng(0)
    Q = rng.uniform(-math.pi, math.pi, (8, machine.n)) * np.where(
        [r.rot for r in machine.dh], 1.0, L / math.pi)
    J = jacobian_batch(machine, Q, backend="reference")
    J = J * np.array([1 / L] * 3 + [1.0] * 3)[:, None] * np.where(
        [r.rot for r in machine.dh], 1.0, L)
    s = np.linalg.svd(J[:, rows][:, :, cols], compute_uv=False)
    return bool((s[:, -1] <= 1e-9 * np.maximum(s[:, 0], 1e-300)).all())


def _five_axis_constants(machine: Machine, rot: tuple) -> tuple:
    """``(P0, P1, P2)`` of a five-axis machine with R joints a < b: the tool's
    rotation is ``P0 Rz(θa) P1 Rz(θb) P2`` (base and tool included)."""
    rows, n = machine.dh, machine.n
    a, b = rot
    base, tool = compiled(machine).frames

    def product(P, ks):
        for k in ks:
            P = P @ rz(rows[k].theta) @ rx_matrix(rows[k].ca, rows[k].sa)
        return P
    P0 = product(np.eye(3) if base is None else base[:3, :3], range(a))
    P1 = product(rx_matrix(rows[a].ca, rows[a].sa), range(a + 1, b))
    P2 = product(rx_matrix(rows[b].ca, rows[b].sa), range(b + 1, n))
    return P0, P1, P2 if tool is None else P2 @ tool[:3, :3]


def _five_axis_check(machine: Machine, rot: tuple) -> "ClosedForm | str":
    """A five-axis machine whose three T joints are independent somewhere."""
    lin = [j for j in range(machine.n) if j not in rot]
    if _rank_deficient(machine, [0, 1, 2], lin):
        return "singular everywhere: the three T joints do not span space"
    axes = tuple(map(tuple, (P.ravel() for P in _five_axis_constants(machine, rot))))
    return ClosedForm("five-axis", "tool-axis", None, rot, axes=axes)


def closed_form(machine: Machine, task: str = "pose") -> "ClosedForm | None":
    """The closed form of ``machine`` for ``task``, None when there is none
    (:func:`why_not`); made once and kept in the machine's compiled state."""
    found = _cached(machine, task)
    return found if isinstance(found, ClosedForm) else None


def why_not(machine: Machine, task: str = "pose") -> "str | None":
    """Why ``machine`` has no closed form for ``task`` (one phrase), None if it has."""
    found = _cached(machine, task)
    return None if isinstance(found, ClosedForm) else found


def _cached(machine: Machine, task: str):
    task = check_task(task)
    table = compiled(machine).part("closed", dict)
    if task not in table:
        table[task] = _analyse(machine, task)
    return table[task]


# --- solving -----------------------------------------------------------------------

def _to_dh(machine: Machine, Tt: np.ndarray) -> np.ndarray:
    """``base⁻¹ · T · tool⁻¹`` of each target (N, 4, 4)."""
    base, tool = compiled(machine).frames
    T = Tt
    if base is not None:
        T = np.linalg.inv(base) @ T
    if tool is not None:
        T = T @ np.linalg.inv(tool)
    return T


def _frame_rotations(rows, Q: np.ndarray, upto: int) -> np.ndarray:
    """``R₀,upto`` (…, 3, 3) of the joint values ``Q`` (…, ≥ upto): the product of
    ``Rz(θ_k) Rx(α_k)`` applied column by column."""
    x = np.zeros(Q.shape[:-1] + (3,))
    y, z = x.copy(), x.copy()
    x[..., 0] = y[..., 1] = z[..., 2] = 1.0                  # the columns of R
    for k in range(upto):
        r = rows[k]
        th = r.theta + Q[..., k, None] if r.rot else r.theta
        c, s = np.cos(th), np.sin(th)
        x, y = c * x + s * y, c * y - s * x                   # R Rz(θ)
        y, z = r.ca * y + r.sa * z, r.ca * z - r.sa * y       # R Rx(α)
    return np.stack([x, y, z], axis=-1)


def _wrist(rows, R03: np.ndarray, R06: np.ndarray, sample):
    """Joints 4–6 (…, 2, 3) turning ``R03`` (…, 3, 3) onto ``R06`` (…, 3, 3), ok
    (…, 2), and where joint 4 is free (…) (its value then ``sample``, default 0).

    With ``M = R03ᵀ R06 Rx(−α₆) = Rz(θ₄)Rx(α₄)Rz(θ₅)Rx(α₅)Rz(θ₆)``: θ₄, θ₅ bring
    ``Rx(α₅) z`` onto ``M z`` (:func:`~.subproblems.two_rotations`); θ₆ turns the
    first two columns of ``A = Rz(θ₄)Rx(α₄)Rz(θ₅)Rx(α₅)`` onto ``M x``."""
    r4, r5, r6 = rows[3], rows[4], rows[5]
    m0 = np.einsum("...ji,...j->...i", R03, R06[..., 0])      # M x = R03ᵀ R06 x
    m2 = np.einsum("...ji,...j->...i", R03,
                   R06[..., 1] * r6.sa + R06[..., 2] * r6.ca)   # M z
    u = np.array([0.0, -r5.sa, r5.ca])
    t4, t5, ok, free = two_rotations(rx_matrix(r4.ca, r4.sa), m2, u,
                                     sample=(0.0 if sample is None else sample) + r4.theta)
    c4, s4, c5, s5 = np.cos(t4), np.sin(t4), np.cos(t5), np.sin(t5)
    ca4, sa4, ca5, sa5 = r4.ca, r4.sa, r5.ca, r5.sa
    mx, my, mz = (m0[..., None, i] for i in range(3))

    def dot_rz4(x, y, z):                 # (Rz(θ₄) (x, y, z)) · M x
        return (c4 * x - s4 * y) * mx + (s4 * x + c4 * y) * my + z * mz
    a0 = dot_rz4(c5, ca4 * s5, sa4 * s5)                                  # A x · M x
    a1 = dot_rz4(-s5 * ca5, ca4 * c5 * ca5 - sa4 * sa5, sa4 * c5 * ca5 + ca4 * sa5)
    t6 = np.arctan2(a1, a0)
    return np.stack([t4 - r4.theta, t5 - r5.theta, t6 - r6.theta], -1), ok, free


def solve(machine: Machine, cf: ClosedForm, Tt: np.ndarray,
          hint: "np.ndarray | None" = None, backend: str = "auto"
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every candidate solution of the targets ``Tt`` (N, 4, 4) in the world frame.

    Returns ``(Q, ok, free)`` of shapes (N, K, n), (N, K) and (N,): ``free`` marks
    the targets where a joint is free (joint 4 of an arm's wrist, the first rotary
    axis of a five-axis machine at its pole, joint 3 where it does not move the
    wrist centre), whose candidates are samples with that joint at its value in
    ``hint`` (N, n), default 0 (joint 3, a T joint: the middle of its range).
    Candidates are not yet verified nor placed within the limits
    (:func:`reconkin.ik.branches.ikine_all_batch` does).

    ``backend``: ``"c"`` the compiled solve (:mod:`reconkin.ik.closed_compiled`),
    ``"numpy"`` this module's; ``"auto"``: ``"c"`` when a C compiler is found, else
    (or, with one warning line per process, when the library cannot be built)
    ``"numpy"``. Both follow the same steps.
    """
    if check_option("backend", backend, ("auto", "c", "numpy")) != "numpy":
        from . import closed_compiled
        got = closed_compiled.solve(machine, cf, Tt, hint, required=backend == "c")
        if got is not None:
            return got
    T = _to_dh(machine, np.asarray(Tt, dtype=float))
    rows, N = machine.dh, len(T)
    if cf.kind == "position":
        base = compiled(machine).frames[0]
        p = Tt[:, :3, 3] if base is None else (np.linalg.inv(base) @ Tt)[:, :3, 3]
        Q, ok, free = cf.positioner.solve(p, None if hint is None else hint[:, 2])
        return Q, ok, np.full(N, free)
    if cf.kind == "five-axis":
        return _five_axis(machine, cf, Tt, hint)
    r6 = rows[5]
    R06 = T[:, :3, :3]
    pw = T[:, :3, 3] - R06 @ np.array([r6.a, r6.sa * r6.d, r6.ca * r6.d])
    Q3, ok3, free3 = cf.positioner.solve(pw, None if hint is None else hint[:, 2])
    R03 = _frame_rotations(rows, Q3, 3)
    Qw, okw, free = _wrist(rows, R03, R06[:, None],
                           None if hint is None else hint[:, None, 3])   # (N, S, 2, 3)
    S = Q3.shape[1]
    Q = np.concatenate([np.broadcast_to(Q3[:, :, None], (N, S, 2, 3)), Qw], -1)
    return (Q.reshape(N, 2 * S, 6), (ok3[..., None] & okw).reshape(N, 2 * S),
            (free & ok3).any(axis=1) | free3)


def held(machine: Machine, cf: ClosedForm, Tt: np.ndarray, hold: np.ndarray
         ) -> np.ndarray:
    """A five-axis machine's joint values (N, n) for the targets ``Tt`` with its first
    rotary axis held at ``hold`` (N,): the second rotary axis brings the tool axis
    as near to the target's as that allows (exact when it can), the linear axes
    place the tool point exactly — what a post-processor does near the pole, where
    the held axis is nearly free. NaN rows where the linear axes cannot."""
    if cf.kind != "five-axis":
        raise MachineError("held: only a five-axis machine in the tool-axis task")
    Q, ok, _ = _five_axis(machine, cf, np.asarray(Tt, dtype=float), None, hold)
    return np.where(ok[:, :1], Q[:, 0], np.nan)


def verified(machine: Machine, cf: ClosedForm, Tt: np.ndarray, tol_position: float,
             tol_angle: float, hint: "np.ndarray | None" = None, backend: str = "auto"
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`solve` and the residuals (N, K, 2) (position, angle; ∞ where none),
    the candidates whose forward kinematics misses the target by
    more than ``tol_position`` (length unit) or ``tol_angle`` (rad; the task's
    angle: between the poses, or between the tool axes) no longer ``ok``. The
    compiled solve checks them by its own forward kinematics (the product of eq. 1),
    the NumPy one by the reference kernels."""
    from ..tasks import task_error_batch, task_of
    if check_option("backend", backend, ("auto", "c", "numpy")) != "numpy":
        from . import closed_compiled
        got = closed_compiled.solve(machine, cf, Tt, hint, required=backend == "c",
                                    residuals=True)
        if got is not None:
            Q, ok, free, res = got
            return (Q, ok & (res[..., 0] <= tol_position) & (res[..., 1] <= tol_angle),
                    free, res)
    Q, ok, free = solve(machine, cf, Tt, hint, backend="numpy")
    N, K, n = Q.shape
    rows = np.flatnonzero(ok.ravel())
    e = task_error_batch(machine.fkine_batch(Q.reshape(-1, n)[rows], backend="reference"),
                         Tt[rows // K], cf.task)
    k = task_of(cf.task).lengths
    res = np.full((N, K, 2), np.inf)
    res.reshape(-1, 2)[rows] = np.stack([np.linalg.norm(e[:, :k], axis=1),
                                         np.linalg.norm(e[:, k:], axis=1)], 1)
    ok &= (res[..., 0] <= tol_position) & (res[..., 1] <= tol_angle)
    return Q, ok, free, res


def _five_axis(machine: Machine, cf: ClosedForm, Tt: np.ndarray, hint, hold=None):
    """The five-axis solve: the R joints from the tool axis, then the T joints."""
    from ..toolpoint import tool_pose_jacobian
    rows, n = machine.dh, machine.n
    a, b = cf.rot
    P0, P1, P2 = (np.reshape(P, (3, 3)) for P in cf.axes)
    v = Tt[:, :3, 2] @ P0                                      # P0ᵀ z*
    ta, tb, ok, free = two_rotations(P1, v, P2[:, 2], sample=(
        0.0 if hint is None else hint[:, a]) + rows[a].theta,
        fixed=None if hold is None else np.asarray(hold) + rows[a].theta)  # (N, 2)
    N = len(Tt)
    Q = np.zeros((N, 2, n))
    Q[..., a], Q[..., b] = ta - rows[a].theta, tb - rows[b].theta
    lin = [j for j in range(n) if j not in cf.rot]
    F, J = tool_pose_jacobian(machine, Q.reshape(-1, n), "pose", "reference")
    A = J[:, :3, lin]
    rhs = (np.repeat(Tt[:, :3, 3], 2, axis=0) - F[:, :3, 3])[..., None]
    det = np.abs(np.linalg.det(A))
    good = det > 1e-12 * np.abs(A).max(axis=(1, 2)) ** 3
    d = np.linalg.solve(np.where(good[:, None, None], A, np.eye(3)), rhs)[..., 0]
    Q.reshape(-1, n)[:, lin] = d
    return Q, ok & good.reshape(N, 2), free
