"""Following a path: inverse kinematics along it, planned over the whole path.

:func:`follow` solves the inverse kinematics along a sequence of targets so that the
machine moves continuously: by default every branch of the first pose's solutions is
tracked and the sequence chosen over the whole path (:mod:`reconkin.path_plan`), or,
with ``plan="greedy"``, each pose is started from the previous solution. It reports
per pose whether it was reached, the joint values, the smallest singular value and
the condition number of the (scaled) task Jacobian there, the margin to the joint
limits, and the *jumps*: consecutive poses between which a joint moves more than a
threshold (a change of branch), and the events along the path
(:mod:`reconkin.path_events`).
:func:`read_poses` reads a path from CSV.

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.path import follow
>>> m = reconkin.load("pa10-6c")
>>> Q = np.linspace([0.1, 0.5, 1.0, 0.2, 0.7, 0.1], [0.4, 0.6, 1.2, 0.3, 0.9, 0.2], 5)
>>> result = follow(m, m.fkine_batch(Q), q0=Q[0])
>>> result.reachable_fraction, result.jumps
(1.0, [])
"""

from __future__ import annotations

import csv
import math
import os
import re
from array import array
from itertools import islice
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .support import memory
from .errors import MachineError
from .frames import pose_from_xyzrpy
from .ik import DEFAULT_MAX_ITERATIONS, DEFAULT_RESTARTS, check_targets, ikine
from .path_events import events
from .options import check_option
from .tasks import REGISTRY, check_task, task_of
from .ik.targets import solver_constants
from .model import MachineModel as Machine

__all__ = ["PathResult", "PLANS", "Targets", "follow", "read_poses", "HEADERS", "MAX_CSV_BYTES",
           "MAX_POSES", "task_singular_values", "task_for_file"]

#: The CSV headers and the task each one gives.
HEADERS = {("x", "y", "z", "roll", "pitch", "yaw"): "pose",
           ("x", "y", "z"): "position",
           ("x", "y", "z", "i", "j", "k"): "tool-axis"}

#: Largest CSV file :func:`read_poses` reads.
MAX_CSV_BYTES = 64 << 20

#: Most poses :func:`read_poses` reads from one file (``reconkin path`` and ``select``):
#: a tool path sampled every millimetre over a kilometre, or at 1 kHz for a quarter of
#: an hour. Following it takes minutes and about a gigabyte; a longer path is better
#: split (or resampled) than waited for.
MAX_POSES = 1_000_000

#: Peak bytes of :func:`follow` per pose and joint (at least 6 joints counted):
#: measured for the PA10-6C, about 650 B a pose at 4·10^4 poses, with a margin.
FOLLOW_BYTES = 170
#: The same for the global plan: measured for the PA10-6C (8 branches), about 2.1 kB
#: a pose at 2·10^4 and 4·10^4 poses; counted for up to 16 branches.
PLAN_BYTES = 700

#: A non-blank CSV line: from a character that is no space, comma or quote to the end
#: of the line (the line ends of :meth:`str.splitlines`). Every pose's line has one (a
#: number has a digit), so counting these before parsing counts every pose.
_CONTENT_LINE = re.compile(r'[^\s,"][^\n\r\x0b\x0c\x1c-\x1e\x85\u2028\u2029]*')


@dataclass
class PathResult:
    """The result of :func:`follow`; arrays over the N poses of the path.

    Attributes
    ----------
    task : str
    reached : ndarray of bool, shape (N,)
    q : ndarray, shape (N, n)
        The solution at each pose (the best found where not reached).
    residual_position, residual_angle : ndarray, shape (N,)
        Length unit, rad.
    iterations : ndarray of int, shape (N,)
        Iterations of the solver per pose (greedy plan; 0 for the global plan, whose
        candidates are solved for every branch at once).
    sigma_min, condition : ndarray, shape (N,)
        Smallest singular value and condition number (``inf`` when singular) of the
        scaled task Jacobian (:mod:`reconkin.singularity.measures`) at ``q``.
    margin : ndarray, shape (N, n)
        Distance of each joint to its nearer limit (rad for R, length unit for T;
        ``inf`` without limits).
    jumps : list of int
        Indices k ≥ 1 where some joint moved more than the threshold from pose k − 1.
    joint_travel : ndarray, shape (n,)
        Sum of ``|Δq|`` per joint along the path.
    plan : str
        ``"global"`` or ``"greedy"`` (:func:`follow`).
    events : list of PathEvent
        What happens along the path, in pose order (0-based pose indices;
        :mod:`reconkin.path_events`): branch changes, rewinds, limits, singular
        crossings, fast swings.
    starts : ndarray, shape (k, n)
        The solutions of the first pose the plan chose among (``branch`` of
        :func:`follow` numbers them from 0); the greedy plan's one start.
    """

    task: str
    reached: np.ndarray
    q: np.ndarray
    residual_position: np.ndarray
    residual_angle: np.ndarray
    iterations: np.ndarray
    sigma_min: np.ndarray
    condition: np.ndarray
    margin: np.ndarray
    jumps: list = field(default_factory=list)
    joint_travel: np.ndarray = None
    plan: str = "greedy"
    events: list = field(default_factory=list)
    starts: np.ndarray = None

    @property
    def reachable_fraction(self) -> float:
        """Share of the poses reached, in [0, 1]."""
        return float(self.reached.mean()) if len(self.reached) else 0.0

    @property
    def worst_condition(self) -> float:
        """Largest condition number over the reached poses (``inf`` when one is
        singular; ``nan`` when none was reached)."""
        return float(self.condition[self.reached].max()) if self.reached.any() else math.nan

    def summary(self) -> dict:
        """The summary as a dictionary of plain numbers and lists."""
        return {"poses": int(len(self.reached)), "reached": int(self.reached.sum()),
                "reachable_fraction": self.reachable_fraction,
                "worst_condition": self.worst_condition,
                "min_sigma_min": (float(self.sigma_min[self.reached].min())
                                  if self.reached.any() else math.nan),
                "jumps": list(self.jumps), "joint_travel": self.joint_travel.tolist(),
                "plan": self.plan, "pose_base": 0,
                "events": [e.as_dict() for e in self.events]}


def task_singular_values(machine: Machine, Q: np.ndarray, task: str) -> np.ndarray:
    """Singular values (descending) of the scaled task Jacobian at the poses ``Q`` (N, n):
    :func:`reconkin.singularity.measures.singular_values` with ``task``."""
    from .singularity.measures import singular_values
    if len(Q) == 0:
        return np.zeros((0, min(6, machine.n)))
    return singular_values(machine, Q, task=task, backend="reference")


class Targets(np.ndarray):
    """Targets ``(N, 4, 4)`` that know their task: what :func:`read_poses` returns,
    so that :func:`follow` takes the task from them (a tool-axis target's rotation
    about the axis is made up, a position target's rotation is the identity).
    Slices keep the task; a plain array made from them (``np.asarray``) does not.

    Attributes
    ----------
    task : str
        ``"pose"``, ``"position"`` or ``"tool-axis"``.
    """

    task: str

    def __new__(cls, poses: np.ndarray, task: str) -> "Targets":
        out = np.asarray(poses).view(cls)
        out.task = task
        return out

    def __array_finalize__(self, obj) -> None:
        self.task = getattr(obj, "task", None)

    def __reduce__(self):
        """Pickled with the task (to worker processes)."""
        cls, args, state = super().__reduce__()
        return cls, args, (state, self.task)

    def __setstate__(self, state) -> None:
        super().__setstate__(state[0])
        self.task = state[1]


def _task_of(task: str | None, poses) -> str:
    """The task to follow ``poses`` with: ``task``, else the targets' own
    (:class:`Targets`), else ``"pose"``; refused when the targets lack what the task
    needs (a pose task on tool axes, for example)."""
    given = getattr(poses, "task", None)
    if given not in REGISTRY:
        return "pose" if task is None else check_task(task)
    task = given if task is None else check_task(task)
    if task_of(task).needs > task_of(given).needs:
        raise MachineError(f"task {task!r}: the poses are {given} targets (they do "
                           f"not give the full rotation); follow them with task {given!r}"
                           + (" or 'position'" if given == "tool-axis" else ""))
    return task


#: The plans of :func:`follow`.
PLANS = ("global", "greedy")


def follow(machine: Machine, poses, task: str | None = None, q0=None, branch=None,
           plan: str = "global", *,
           jump_angle: float = math.radians(30), jump_length: float | None = None,
           tol_position: float | None = None, tol_angle: float = 1e-6,
           max_iterations: int = DEFAULT_MAX_ITERATIONS, restarts: int = DEFAULT_RESTARTS,
           seed=0, singular_rtol: float = 1e-15,
           progress: Callable[[], None] | None = None, backend: str = "auto") -> PathResult:
    """Inverse kinematics along a path, planned over the whole path or pose by pose.

    Parameters
    ----------
    machine : Machine
    poses : array_like, shape (N, 4, 4)
        The targets in order (see :func:`reconkin.ik.check_targets`); the
        :class:`Targets` of :func:`read_poses` carry their task.
    task : {"pose", "position", "tool-axis"}, optional
        Default: the task of the targets (:class:`Targets`), else ``"pose"``.
        MachineError when the targets lack what the task needs (a pose task on
        tool-axis or position targets).
    q0 : array_like, shape (n,), optional
        Where to start. ``"global"``: at the solution of the first pose nearest to
        ``q0`` (scaled joint units); ``"greedy"``: the start of the first pose's
        solver (default: the nearest pose of the solver's seed table,
        :func:`reconkin.ik.ikine`).
    branch : int or str, optional
        ``"global"`` only: start at this solution of the first pose: its index
        (0-based, in the order of :attr:`PathResult.starts`) or its label (as
        :func:`reconkin.ik.ikine_all` names them: ``"RUN"``, ``"A+"``, …); not with
        ``q0``.
    plan : {"global", "greedy"}, default "global"
        ``"global"``: every branch of the first pose's solutions is tracked along the
        path and the sequence is chosen over the whole path (:mod:`reconkin.path_plan`):
        no jump where a continuous sequence exists, else the fewest, each an event;
        the least weighted joint motion, away from limits and singularities.
        ``"greedy"``: each pose solved from the previous solution (a branch once
        taken is kept until it fails).
    jump_angle : float, default 30° in rad
        A change of an R joint larger than this between consecutive poses is a jump.
    jump_length : float, optional
        The same for T joints, in the length unit; default 0.1 × L.
    tol_position, tol_angle, max_iterations, restarts, seed
        As for :func:`reconkin.ik.ikine`; the joint values are not wrapped, so a
        joint turning past ±π stays continuous.
    singular_rtol : float
        A pose counts as singular (condition ``inf``) when σ_min ≤ singular_rtol · σ_max.
    progress : callable, optional
        Called once per pose solved.
    backend : {"auto", "c", "reference"}
        Where the iterations run, as for :func:`reconkin.ik.ikine`. No code is
        generated for the machine: the singular values along the path come from the
        reference Jacobians.

    Returns
    -------
    PathResult
    """
    task = _task_of(task, poses)
    plan = check_option("plan", plan, PLANS)
    count = memory.rows(poses, 3)
    per = FOLLOW_BYTES if plan == "greedy" else PLAN_BYTES
    memory.require(count * max(machine.n, 6) * per, f"follow of {count:,} poses",
                   "give a shorter path" + ("" if plan == "greedy" else
                                            " or use the greedy plan"))
    Ts, single = check_targets(poses, "poses")
    if single:
        raise MachineError("poses must have shape (N, 4, 4)")
    L, lo, hi, rot, *_ = solver_constants(machine)
    if jump_length is None:
        jump_length = 0.1 * L
    for value, what in ((jump_angle, "jump_angle"), (jump_length, "jump_length")):
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not value > 0 or not math.isfinite(value)):
            raise MachineError(f"{what} must be a positive number, got {value!r}")
    threshold = np.where(rot, jump_angle, jump_length)
    options = dict(tol_position=tol_position, tol_angle=tol_angle,
                   max_iterations=max_iterations, restarts=restarts, seed=seed,
                   backend=backend)
    if plan == "greedy":
        if branch is not None:
            raise MachineError("branch goes with the global plan, not with plan='greedy'")
        Q, reached, rp, ra, its, starts = _greedy(machine, Ts, task, q0, progress, options)
    else:
        from .path_plan import follow_global
        Q, reached, rp, ra, its, starts = follow_global(machine, Ts, task, q0, branch,
                                                        threshold, progress, options)
    N, n = len(Ts), machine.n
    with np.errstate(over="ignore", invalid="ignore"):
        s = task_singular_values(machine, Q, task)
    smin = s[:, -1] if N else np.zeros(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(smin > s[:, 0] * singular_rtol, s[:, 0] / smin, np.inf) if N \
            else np.zeros(0)
    margin = np.minimum(Q - lo, hi - Q)
    dq = np.abs(np.diff(Q, axis=0))
    jumps = [int(k) + 1 for k in np.flatnonzero((dq > threshold).any(axis=1))]
    return PathResult(task, reached, Q, rp, ra, its, smin, cond, margin, jumps,
                      dq.sum(axis=0) if N > 1 else np.zeros(n), plan,
                      events(Q, margin, smin, threshold, rot,
                             names=machine.joint_names), starts)


def _greedy(machine: Machine, Ts: np.ndarray, task: str, q0, progress, options: dict):
    """Each pose solved from the previous solution by the numeric solver (the local
    follower the global plan is compared with)."""
    N, n = len(Ts), machine.n
    Q = np.zeros((N, n))
    reached = np.zeros(N, dtype=bool)
    rp, ra, its = np.zeros(N), np.zeros(N), np.zeros(N, dtype=int)
    q = q0
    seed = options.pop("seed")
    for k in range(N):
        sol = ikine(machine, Ts[k], q0=q, task=task, seed=None if seed is None else (seed, k),
                    wrap=False, method="numeric", **options)
        Q[k], reached[k], its[k] = sol.q, sol.success, sol.iterations
        rp[k], ra[k] = sol.residual
        q = sol.q
        if progress is not None:
            progress()
    return Q, reached, rp, ra, its, Q[:1].copy()


def task_for_file(task: str | None, given: str, path: str | os.PathLike) -> str:
    """The task to follow the targets of a CSV file with: ``task``, or the one its
    header gives (``given``, :func:`read_poses`); refused when the file lacks what the
    task needs (a pose task from positions, for example).

    Raises
    ------
    MachineError
        One line naming the task and the file.

    Examples
    --------
    >>> task_for_file(None, "tool-axis", "p.csv"), task_for_file("position", "pose", "p.csv")
    ('tool-axis', 'position')
    """
    task = given if task is None else check_task(task)
    if task_of(task).needs > task_of(given).needs:
        raise MachineError(f"--task {task}: {path} gives {given} targets only (the header "
                           f"x,y,z,roll,pitch,yaw gives poses, x,y,z,i,j,k tool axes)")
    return task


def read_poses(path: str | os.PathLike, degrees: bool = False) -> tuple[str, np.ndarray]:
    """Read a path from a CSV file: ``(task, poses (N, 4, 4))``, the poses as
    :class:`Targets` of that task.

    The first line is the header, one of :data:`HEADERS` (case and spaces ignored):

    * ``x,y,z,roll,pitch,yaw``: task ``"pose"``, rotation ``Rz(yaw)·Ry(pitch)·Rx(roll)``,
      angles in rad (degrees with ``degrees``);
    * ``x,y,z``: task ``"position"`` (rotation identity, unused);
    * ``x,y,z,i,j,k``: task ``"tool-axis"``, the tool's z axis along ``(i, j, k)``
      (normalised; a zero axis is refused).

    Lengths are in the machine's length unit. Empty lines are skipped.

    Raises
    ------
    MachineError
        The file cannot be read, is too large (:data:`MAX_CSV_BYTES`), has more than
        :data:`MAX_POSES` poses (counted before any is parsed), has another header,
        or a value that is missing, not a number or not finite: one line naming the
        file, the line and the column.
    """
    name = os.fspath(path)
    try:
        if not os.path.isfile(name):
            raise MachineError(f"{name}: not a regular file" if os.path.exists(name)
                               else f"{name}: no such file")
        if os.path.getsize(name) > MAX_CSV_BYTES:
            raise MachineError(f"{name}: larger than {MAX_CSV_BYTES >> 20} MiB")
        with open(name, newline="", encoding="utf-8") as f:
            text = f.read()
    except OSError as exc:
        raise MachineError(f"{name}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise MachineError(f"{name}: not UTF-8 text (byte {exc.start + 1})") from None
    if sum(1 for _ in islice(_CONTENT_LINE.finditer(text), MAX_POSES + 2)) > MAX_POSES + 1:
        raise MachineError(f"{name}: more than {MAX_POSES:,} poses (MAX_POSES, the most a "
                           f"path may have): split the path or sample it more coarsely")
    header = None
    values = array("d")                                   # 8 bytes a value
    for line_no, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or all(not cell.strip() for cell in row):
            continue
        if header is None:
            key = tuple(cell.strip().lower() for cell in row)
            if key not in HEADERS:
                raise MachineError(f"{name}: line {line_no}: header must be one of "
                                   + "; ".join(",".join(h) for h in HEADERS)
                                   + f", got {','.join(row)[:80]!r}")
            header = key
            continue
        if len(row) != len(header):
            raise MachineError(f"{name}: line {line_no}: expected {len(header)} values "
                               f"({','.join(header)}), got {len(row)}")
        numbers = []
        for col, (cell, label) in enumerate(zip(row, header), start=1):
            try:
                value = float(cell)
            except ValueError:
                raise MachineError(f"{name}: line {line_no}, column {col} ({label}): "
                                   f"{cell.strip()[:40]!r} is not a number") from None
            if not math.isfinite(value):
                raise MachineError(f"{name}: line {line_no}, column {col} ({label}): "
                                   f"{cell.strip()[:40]!r} is not finite")
            numbers.append(value)
        if HEADERS[header] == "tool-axis":
            axis = np.array(numbers[3:])
            norm = float(np.linalg.norm(axis))
            if not norm > 1e-12 * max(1.0, float(np.abs(axis).max())) or norm == 0:
                raise MachineError(f"{name}: line {line_no}, columns 4-6 (i,j,k): the tool "
                                   f"axis is zero")
        values.extend(numbers)
    if header is None:
        raise MachineError(f"{name}: empty: expected a header line such as x,y,z")
    if not values:
        raise MachineError(f"{name}: no poses after the header")
    task = HEADERS[header]
    V = np.frombuffer(values, dtype=float).reshape(-1, len(header))
    if task == "pose":
        angles = np.radians(V[:, 3:]) if degrees else V[:, 3:]
        Ts = pose_from_xyzrpy(V[:, 0], V[:, 1], V[:, 2], angles[:, 0], angles[:, 1],
                              angles[:, 2])
    else:
        Ts = pose_from_xyzrpy(V[:, 0], V[:, 1], V[:, 2])
        if task == "tool-axis":
            Ts[:, :3, :3] = _frames_with_z(V[:, 3:])
    return task, Targets(Ts, task)


def _frames_with_z(axes: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) whose z column is along ``axes`` (N, 3), normalised."""
    z = axes / np.linalg.norm(axes, axis=1)[:, None]
    other = np.where((np.abs(z[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    y = np.cross(z, other)
    y /= np.linalg.norm(y, axis=1)[:, None]
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)
