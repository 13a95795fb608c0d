"""One structure on a path: :func:`evaluate` follows it and measures the result.

:func:`evaluate` follows the path with one concrete machine
(:func:`reconkin.path.follow`: by default its global plan, every branch of the
solutions tracked and the sequence chosen over the whole path) and measures the result (:class:`Evaluation`): the share of poses reached within the joint
limits, the worst and median condition number, the smallest σ_min and the smallest
manipulability of the task Jacobian along the path, the joint travel, the share of
each joint's range the path uses, the machine's size (its module lengths and the
strokes of its translational joints along the path), the jumps between branches of
the solution, the events along the path and, when the structure's singular
conditions are given, how close the solution comes to each of them.

A structure is **feasible** for a path when it reaches every pose within its joint
limits and without a jump. Every pose counted as reached is checked again, apart
from the solver, by the forward kinematics of the joint values found (the reference
backend: nothing is generated or compiled per structure).

Examples
--------
>>> import numpy as np
>>> from reconkin import gkm
>>> g = gkm.load_geometry("pa10-modules")
>>> m = gkm.concrete_machine("R-90.R0.R90.R-90.R90.R0", g)
>>> Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.4, 0.6, 1.2, 0.3, 0.9, 0.2], 5)
>>> e = evaluate(m, m.fkine_batch(Q), q0=Q[0])
>>> e.feasible, e.reach_fraction, e.jumps
(True, 1.0, [])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MachineError
from ..machine import Machine
from ..path import PathResult, follow
from ..tasks import check_task, task_error_batch, task_of

__all__ = ["Evaluation", "evaluate", "VERIFY_RTOL", "VERIFY_ANGLE"]

#: A reached pose is checked by forward kinematics: position within VERIFY_RTOL · L.
VERIFY_RTOL = 1e-5
#: ... and the orientation (or the tool axis) within VERIFY_ANGLE rad.
VERIFY_ANGLE = 1e-5


@dataclass
class Evaluation:
    """How one structure does on a path (:func:`evaluate`).

    Attributes
    ----------
    name : str
        The machine's name (``"GKM <code> ..."`` for a machine of
        :func:`reconkin.gkm.concrete_machine`).
    code : str or None
        The structure code, when the machine is a structure of the CNC-R GKM.
    task : str
    path : PathResult
        The full result of :func:`reconkin.path.follow`.
    reached : ndarray of bool, shape (N,)
        Pose reached: the solver succeeded, the joint values are within the limits,
        and the forward kinematics of the joint values reproduces the target
        (:data:`VERIFY_RTOL`, :data:`VERIFY_ANGLE`).
    reach_fraction : float
        Share of the poses reached, in [0, 1].
    worst_condition, median_condition : float
        Largest and median condition number of the scaled task Jacobian over the
        poses reached (``inf`` at a singular pose; ``inf`` when no pose is reached).
    min_sigma_min : float
        Smallest σ_min of the scaled task Jacobian over the poses reached (``nan``
        when none is).
    joint_travel : ndarray, shape (n,)
        Σ|Δq| per joint along the path (rad for R joints, the length unit for T).
    travel : float
        The joint travel as one number: R joints in rad plus T joints in units of
        ``travel_length``.
    travel_length : float
        The length that makes the travel of a T joint dimensionless.
    jumps : list of int
        Indices k where some joint jumped between poses k − 1 and k (a change of
        branch of the solution).
    min_manipulability : float
        Smallest Yoshikawa manipulability (the product of the singular values) of the
        scaled task Jacobian over the poses reached (``nan`` when none is).
    joint_range_use : ndarray, shape (n,)
        Per joint, the share of its range the poses reached use:
        ``(max q − min q) / (hi − lo)`` (0 for a joint whose limits are equal;
        ``nan`` for a joint without limits, and for all when no pose is reached).
    range_use : float
        The largest of :attr:`joint_range_use` (0 when no joint has limits, ``nan``
        when no pose is reached).
    module_length : float
        The machine's own module lengths: Σ|a_i| + Σ|d_i| of its DH table (the
        constant d of a translational joint counted), in its length unit.
    joint_stroke : ndarray, shape (n,)
        Per translational joint, the stroke the poses reached use, ``max q − min q``
        (length unit; ``nan`` for R joints, and for all when no pose is reached).
    stroke : float
        The strokes summed (0 without translational joints; ``nan`` when no pose is
        reached).
    size : float
        ``module_length + stroke``: how big the machine must be for the path (``nan``
        when no pose is reached).
    condition_distance : dict of str to float
        For each singular condition given, the smallest |value| of its factor over
        the poses reached (0: the path passes through that singular condition). The
        value is in the factor's own terms: compare it between poses and paths of one
        structure, not between structures.
    skipped : list of str
        Why some given conditions were not evaluated.
    feasible : bool
        Every pose reached within the limits, no jump.
    pareto : bool
        On the Pareto front of a :func:`rank` (False from :func:`evaluate`).
    rank : int or None
        The place in a :func:`rank`, from 1; structures that tie share it (None from
        :func:`evaluate`).
    tie : bool
        Another structure of the :func:`rank` has the same rank.
    """

    name: str
    code: str | None
    task: str
    path: PathResult
    reached: np.ndarray
    reach_fraction: float
    worst_condition: float
    median_condition: float
    min_sigma_min: float
    joint_travel: np.ndarray
    travel: float
    travel_length: float
    jumps: list
    min_manipulability: float = math.nan
    joint_range_use: np.ndarray = None
    range_use: float = math.nan
    module_length: float = math.nan
    joint_stroke: np.ndarray = None
    stroke: float = math.nan
    size: float = math.nan
    condition_distance: dict = field(default_factory=dict)
    skipped: list = field(default_factory=list)
    feasible: bool = False
    pareto: bool = False
    rank: int | None = None
    tie: bool = False

    @property
    def q(self) -> np.ndarray:
        """The joint values at each pose, shape (N, n)."""
        return self.path.q

    def summary(self) -> dict:
        """The evaluation as plain numbers, lists and strings; ``events`` are the
        path's events (:meth:`reconkin.path_events.PathEvent.as_dict`), their poses,
        like ``jumps``, counted from ``pose_base`` (0)."""
        return {"name": self.name, "code": self.code, "task": self.task,
                "feasible": self.feasible, "pareto": self.pareto, "rank": self.rank,
                "tie": self.tie,
                "poses": int(len(self.reached)), "reached": int(self.reached.sum()),
                "reach_fraction": self.reach_fraction,
                "worst_condition": self.worst_condition,
                "median_condition": self.median_condition,
                "min_sigma_min": self.min_sigma_min,
                "min_manipulability": self.min_manipulability, "travel": self.travel,
                "joint_travel": self.joint_travel.tolist(),
                "range_use": self.range_use,
                "joint_range_use": self.joint_range_use.tolist(),
                "module_length": self.module_length, "stroke": self.stroke,
                "joint_stroke": self.joint_stroke.tolist(), "size": self.size,
                "jumps": list(self.jumps), "pose_base": 0,
                "events": [e.as_dict() for e in self.path.events],
                "condition_distance": dict(self.condition_distance),
                "skipped": list(self.skipped)}


def _code_of(machine: Machine) -> str | None:
    from ..gkm import configuration_of
    try:
        return configuration_of(machine).code
    except MachineError:
        return None


def _verified(machine: Machine, Q: np.ndarray, Ts: np.ndarray, task: str,
              L: float) -> np.ndarray:
    """Per pose: the forward kinematics of ``Q`` reproduces ``Ts`` for ``task``: the
    task's error (:func:`reconkin.tasks.task_error_batch`), its lengths within
    :data:`VERIFY_RTOL` · L and its angles within :data:`VERIFY_ANGLE`."""
    F = machine.fkine_batch(Q, backend="reference")
    e = task_error_batch(F, Ts, task)
    k = task_of(task).lengths
    return ((np.linalg.norm(e[:, :k], axis=1) <= VERIFY_RTOL * L)
            & (np.linalg.norm(e[:, k:], axis=1) <= VERIFY_ANGLE))


def _span(Q: np.ndarray, n: int) -> np.ndarray:
    """``max − min`` of each column of ``Q`` (nan for every one when it has no row)."""
    return Q.max(axis=0) - Q.min(axis=0) if len(Q) else np.full(n, math.nan)


def _size_figures(machine: Machine, Q: np.ndarray) -> dict:
    """The range use, module length and strokes of :class:`Evaluation` for the
    joint values ``Q`` (N, n) of the poses reached."""
    n = machine.n
    span = _span(Q, n)
    lo, hi = machine.limits.T
    width = hi - lo
    limited = np.isfinite(width)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(limited, np.where(width > 0, span / width, 0.0 * span), math.nan)
    if not len(Q):
        range_use = math.nan
    else:
        range_use = float(use[limited].max()) if limited.any() else 0.0
    rot = np.array([j.is_rotational for j in machine.joints])
    stroke = np.where(rot, math.nan, span)
    total = float(np.sum(stroke[~rot])) if len(Q) else math.nan
    module = float(sum(abs(j.a) + abs(j.d) for j in machine.joints))
    return {"joint_range_use": use, "range_use": range_use, "module_length": module,
            "joint_stroke": stroke, "stroke": total, "size": module + total}


def _min_manipulability(machine: Machine, Q: np.ndarray, task: str) -> float:
    """The smallest manipulability (product of the singular values of the scaled task
    Jacobian, :func:`reconkin.path.task_singular_values`) at the rows of ``Q``."""
    from ..path import task_singular_values
    if not len(Q):
        return math.nan
    return float(np.prod(task_singular_values(machine, Q, task), axis=1).min())


def _condition_exprs(conditions, machine: Machine) -> tuple[list, list[str]]:
    """``(label, expr)`` pairs of SymPy expressions from reconkin, and skip reasons."""
    import sympy as sp

    from ..singularity.report import Condition, SingularityReport
    skipped: list[str] = []
    if isinstance(conditions, dict):           # a catalogue row: text, read safely
        from ..singularity.stored import catalogue_conditions
        return catalogue_conditions(conditions, machine)
    if isinstance(conditions, SingularityReport):
        if not conditions.complete:
            skipped.append("the singularity report is incomplete: only the factors it "
                           "found are evaluated")
        items = list(conditions.factors)
    else:
        items = list(conditions)
    out = []
    n = machine.n
    names = {f"q{i}" for i in range(1, n + 1)}
    for item in items:
        if isinstance(item, Condition):
            label, expr = str(item), item.expr
        elif isinstance(item, sp.Expr):
            from ..transforms import format_expr
            label, expr = f"{format_expr(item)} = 0", item
        else:
            skipped.append(f"a condition of type {type(item).__name__} (expected a "
                           f"reconkin Condition or a SymPy expression; text is never "
                           f"parsed)")
            continue
        other = sorted(str(s) for s in expr.free_symbols if str(s) not in names)
        if other:
            skipped.append(f"{label}: holds symbols other than q1..q{n} "
                           f"({', '.join(other)}): the geometry is not fixed")
            continue
        out.append((label, expr))
    return out, skipped


def _stored_distances(items, Q: np.ndarray) -> dict[str, float]:
    """The smallest |value| of each stored condition tree at the rows of ``Q``."""
    from ..singularity.stored import evaluate as evaluate_tree
    out = {}
    for label, tree, values in items:
        if len(Q) == 0:
            out[label] = math.nan
            continue
        at = dict(values)
        at.update({f"q{i + 1}": Q[:, i] + values.get(f"shift_q{i + 1}", 0.0)
                   for i in range(Q.shape[1])})
        with np.errstate(all="ignore"):
            v = np.broadcast_to(np.asarray(evaluate_tree(tree, at), dtype=float), (len(Q),))
        out[label] = float(np.min(np.abs(v)))
    return out


def _distances(pairs, Q: np.ndarray) -> dict[str, float]:
    import sympy as sp
    n = Q.shape[1]
    qs = sp.symbols(f"q1:{n + 1}", real=True)
    out = {}
    for label, expr in pairs:
        by_name = {str(s): s for s in expr.free_symbols}
        args = [by_name.get(str(q), q) for q in qs]
        f = sp.lambdify(args, expr, "numpy")
        if len(Q) == 0:
            out[label] = math.nan
            continue
        with np.errstate(all="ignore"):
            values = np.broadcast_to(np.asarray(f(*Q.T), dtype=float), (len(Q),))
        out[label] = float(np.min(np.abs(values)))
    return out


def evaluate(machine: Machine, poses, task: str = "pose", *, conditions=None,
             travel_length: float | None = None, **follow_options) -> Evaluation:
    """Follow ``poses`` with ``machine`` and measure how well it does the task.

    Parameters
    ----------
    machine : Machine
        E.g. a structure under a geometry file, :func:`reconkin.gkm.concrete_machine`.
    poses : array_like, shape (N, 4, 4)
        The path, in the world frame, lengths in the machine's length unit (for
        ``"position"`` only the translations count, for ``"tool-axis"`` the
        translations and the z axes).
    task : {"pose", "position", "tool-axis"}
    conditions : optional
        The structure's singular conditions: a
        :class:`~reconkin.singularity.report.SingularityReport` (e.g.
        ``reconkin.singularity.singular_conditions(machine, task=task)``), or a
        sequence of its :class:`~reconkin.singularity.report.Condition` or of SymPy
        expressions in ``q1..qn``, each evaluated (``sympy.lambdify``) at the joint
        values of the poses reached; or a catalogue row of the structure (a dict,
        e.g. ``Catalogue.get(code)``): its stored conditions are read by the safe
        parser of :mod:`reconkin.singularity.stored` (no SymPy, nothing evaluated as
        code) and evaluated with the machine's lengths, when the machine has the
        values the catalogue's geometry template fixed (else :attr:`Evaluation.skipped`
        says why).
    travel_length : float, optional
        T-joint travel is counted in units of this length in :attr:`Evaluation.travel`;
        default the machine's characteristic length
        (:func:`reconkin.singularity.measures.characteristic_length`).
    **follow_options
        Passed to :func:`reconkin.path.follow` (``plan``, ``q0``, ``branch``: an index,
        or a label such as ``"RUN"``, which a structure without a solution of that
        label at the first pose does not take: the plan chooses its start and
        :attr:`Evaluation.skipped` says so,
        ``jump_angle``, ``jump_length``, ``tol_position``, ``tol_angle``,
        ``max_iterations``, ``restarts``, ``seed``); the global plan by default, so a
        structure is feasible when some continuous sequence reaches every pose.

    Returns
    -------
    Evaluation

    Raises
    ------
    MachineError
        A bad task, path or option (as :func:`reconkin.path.follow` raises).
    """
    from ..ik import check_targets
    from ..singularity.measures import characteristic_length
    task = check_task(task)
    if "progress" in follow_options:
        raise MachineError("evaluate: 'progress' is an option of rank and sweep, not of "
                           "evaluate")
    notes = []
    branch = follow_options.get("branch")
    if isinstance(branch, str):                   # a label: where the structure has it
        from ..ik import ikine_all
        first = ikine_all(machine, check_targets(poses, "poses")[0][0], task=task)
        if branch not in first.branch:
            follow_options = {k: v for k, v in follow_options.items() if k != "branch"}
            notes.append(f"branch {branch!r}: the first pose has no solution of that "
                         f"label (it has: {', '.join(first.branch) or 'none'}); the plan "
                         f"chose the start")
    result = follow(machine, poses, task=task, **follow_options)
    Ts, _ = check_targets(poses, "poses")
    L = characteristic_length(machine)
    if travel_length is None:
        travel_length = L
    if (isinstance(travel_length, bool) or not isinstance(travel_length, (int, float))
            or not math.isfinite(travel_length) or not travel_length > 0):
        raise MachineError(f"travel_length must be a positive number, got "
                           f"{travel_length!r}")
    N = len(result.reached)
    within = (result.margin >= 0).all(axis=1) if N else np.zeros(0, dtype=bool)
    reached = result.reached & within
    if N:
        reached &= _verified(machine, result.q, Ts, task, L)
    frac = float(reached.mean()) if N else 0.0
    cond = result.condition[reached]
    worst = float(cond.max()) if cond.size else math.inf
    median = float(np.median(cond)) if cond.size else math.inf
    smin = float(result.sigma_min[reached].min()) if cond.size else math.nan
    rot = np.array([j.is_rotational for j in machine.joints])
    travel = float(np.sum(np.where(rot, result.joint_travel,
                                   result.joint_travel / travel_length)))
    distance, skipped = {}, []
    Qr = result.q[reached]
    if conditions is not None:
        pairs, skipped = _condition_exprs(conditions, machine)
        if isinstance(conditions, dict):
            distance = _stored_distances(pairs, Qr)
        else:
            distance = _distances(pairs, Qr)
    feasible = bool(N > 0 and reached.all() and not result.jumps)
    return Evaluation(machine.name, _code_of(machine), task, result, reached, frac,
                      worst, median, smin, result.joint_travel, travel,
                      float(travel_length), list(result.jumps),
                      _min_manipulability(machine, Qr, task),
                      **_size_figures(machine, Qr), condition_distance=distance,
                      skipped=notes + list(skipped), feasible=feasible)
