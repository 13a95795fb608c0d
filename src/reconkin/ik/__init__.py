"""Inverse kinematics: joint values that bring the tool to a target, by damped least squares.

The motivation of the paper (Filiposka, Djuric, ElMaraghy 2014) is the inverse mapping:
small velocities in the operational space may need large joint velocities near a
singularity. The solver here is the Levenberg–Marquardt method in the form of
Sugihara (2011), *Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt
method*: each step solves

``(ĴᵀĴ + λ I) Δq̂ = Ĵᵀ ê``,   ``λ = c · (E + b)``,   ``E = ½ |ê|²``

where ``ê`` is the task error and ``Ĵ`` the task Jacobian, both scaled so that every
entry is dimensionless: position errors and the linear rows are divided by the
machine's characteristic length L (:func:`reconkin.singularity.measures.characteristic_length`)
and the variables of translational joints are counted in units of L. The damping
grows with the error (large steps far from the target, Gauss–Newton speed near it)
and never falls below the bias ``b``, so the step stays bounded at and near
singular poses, and for unreachable targets (it then converges to the pose of
least error). A step that does not lower E is rejected and ``c`` is raised tenfold;
an accepted one lowers ``c`` again. After every step the joint values are clipped
to the machine's limits. An attempt stops when it converges, when its iterations are
used up, or when E stops falling (E not halved within 10 iterations, or 8 steps
without a 1e-4 relative decrease: checked not to cut off valid convergence, see
docs/ik.md).

Start values (:mod:`reconkin.ik.seeds`): unless ``q0`` is given, the first attempt
starts from the nearest of a fixed table of ``seeds`` (default
:data:`DEFAULT_SEEDS` = 4096) joint vectors, drawn once per machine with a fixed
seed within the limits (R joints without limits in ±π, T joints without limits in
±L) and their tool poses computed once; "nearest" in the
solver's measure, ``|p − p*|²/L²`` plus the task's orientation term (``3 − tr(R*ᵀR)``
for ``"pose"``, ``2(1 − z·z*)`` for ``"tool-axis"``). An attempt that fails is
followed by restarts from the next-nearest seeds (up to 20; in :func:`ikine`, among
the 64 nearest, each differing from every earlier one by more than 1 rad, or L for a
T joint, in some joint), then from random joint values (``seed``); the best result
is kept. The table is seeded, so results are
reproducible; ``seeds=0`` starts from zeros (clipped), as before the table.
``ikine_batch`` looks for each first seed among the first 1024 of the table (the
cost of the N × K distances), its restarts among all of it.

Tasks (:data:`TASKS`; each a :class:`reconkin.tasks.Task` that supplies its error
rows, Jacobian rows and seed features, so a task registered in
:data:`reconkin.tasks.REGISTRY` is solved too):

* ``"pose"``: position and orientation; error ``[p* − p; θ·u]`` with ``θ·u`` the
  rotation vector of ``R* Rᵀ`` (world frame);
* ``"position"``: the translation of the target only;
* ``"tool-axis"``: the position and the direction of the tool's z axis; the rotation
  about that axis is free. Error ``[p* − p; θ·u]`` with ``θ·u`` the rotation taking
  z to z*, whose direction is that of ``z × z*``.

A result is a success when the position residual is within ``tol_position``
(default 1e-6 × L), the angle residual within ``tol_angle`` (default 1e-6 rad) and
the joint values within the limits. An unreachable target is never a success: the
solver reports the best residual it found.

Examples
--------
>>> import numpy as np, reconkin
>>> from reconkin.ik import ikine
>>> m = reconkin.load("pa10-6c")
>>> T = m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1])
>>> sol = ikine(m, T)
>>> bool(sol.success), bool(np.allclose(m.fkine(sol.q), T, atol=1e-5))
(True, True)
"""


from __future__ import annotations

import math

import numpy as np

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import BACKENDS, check_option
from ..support import memory
from ..tasks import check_task
from .reasons import explain
from . import closed_form
from .branches import DEFAULT_STARTS, ikine_all, ikine_all_batch, nearest_closed
from .results import IKBatch, IKSolution, IKSolutions, IKSolutionsBatch, Residual
from .seeds import DEFAULT_SEEDS
from .solver import (DEFAULT_MAX_ITERATIONS, DEFAULT_RESTARTS, _batch_backend,
                     context, _solve, _solve_one)
from .targets import (ORTHONORMAL_TOL, TASKS, _check_one, _check_q0, _positive,
                      check_targets, limits_of, solver_constants)

#: Backends of :func:`ikine`: the compiled solver or the Python iteration.
IK_BACKENDS = ("auto", "c", "reference")

__all__ = ["TASKS", "IKSolution", "IKBatch", "Residual", "ikine", "ikine_batch",
           "IKSolutions", "IKSolutionsBatch", "ikine_all", "ikine_all_batch",
           "DEFAULT_STARTS",
           "solver_backend", "check_targets",
           "ORTHONORMAL_TOL", "DEFAULT_MAX_ITERATIONS", "DEFAULT_RESTARTS", "DEFAULT_SEEDS",
           "limits_of"]


def solver_backend(machine: Machine, backend: str = "auto") -> str:
    """The backend that :func:`ikine_batch` (and so :func:`reconkin.path.follow`) will
    use for ``machine``, the compiled solver built or loaded now if it is to be used.

    Parameters
    ----------
    machine : Machine
    backend : {"auto", "c", "numpy", "reference"}
        As for :func:`ikine_batch`. With ``"auto"``, a compiled solver that cannot be
        built or loaded gives ``"reference"`` after one warning line, said once per
        number of joints and process: a caller that hands the work to other processes
        (a sweep over structures) calls this first, so that the warning reaches its
        user and the workers load the solver from the disk cache.

    Returns
    -------
    str
        ``"c"``, ``"numpy"`` or ``"reference"``.

    Examples
    --------
    >>> import reconkin
    >>> solver_backend(reconkin.load("pa10-6c"), "reference")
    'reference'
    """
    return _batch_backend(context(machine),
                          check_option("backend", backend, ("auto",) + BACKENDS))

def _options(machine, tol_position, tol_angle, max_iterations, restarts, seeds):
    if tol_position is not None:
        _positive(tol_position, "tol_position")
    _positive(tol_angle, "tol_angle")
    _positive(max_iterations, "max_iterations", integer=True)
    _positive(restarts, "restarts", integer=True, zero=True)
    _positive(seeds, "seeds", integer=True, zero=True)


#: Peak bytes of :func:`ikine_batch` per target and joint (at least 6 joints counted),
#: by backend: measured for the PA10-6C at 3·10^4 to 2·10^5 targets (the compiled
#: solver about 440 B a target, the NumPy and reference iterations 2.5-2.9 kB), with a
#: margin of 1.2-1.5.
BATCH_BYTES = {"c": 110, "numpy": 600, "reference": 600}


def _require_batch(machine: Machine, Ts, backend: str) -> None:
    """Refuse (:func:`reconkin.support.memory.require`) a batch of targets ``Ts`` (an array of
    shape (N, 4, 4), perhaps a broadcast view of no memory) whose solve cannot fit, before
    the targets are checked (which allocates)."""
    N = memory.rows(Ts, 3)
    memory.require(N * max(machine.n, 6) * BATCH_BYTES[backend],
                   f"ikine_batch of {N:,} targets", "give fewer at a time")


def _wrap(machine: Machine, q: np.ndarray) -> np.ndarray:
    """R joints without limits into (−π, π] (the same pose)."""
    free = solver_constants(machine)[5]
    if free.any():
        q = q.copy()
        q[..., free] = np.pi - np.mod(np.pi - q[..., free], 2 * np.pi)
    return q


def ikine(machine: Machine, T, q0=None, task: str = "pose", tol_position: float | None = None,
          tol_angle: float = 1e-6, max_iterations: int = DEFAULT_MAX_ITERATIONS,
          restarts: int = DEFAULT_RESTARTS, seed=0, wrap: bool = True,
          seeds: int = DEFAULT_SEEDS, backend: str = "auto",
          method: str = "auto") -> IKSolution:
    """Joint values that bring the tool of ``machine`` to the pose ``T``.

    A machine with a closed form for the task (:mod:`reconkin.ik.closed_form`: the
    spherical-wrist arms, every full-rank structure of the CNC-R GKM, the five-axis
    machines in the ``tool-axis`` task) gets the solution within the limits nearest
    to ``q0`` (scaled joint units; default nearest to q = 0), reason
    ``"closed form"``, 0 iterations. When the closed form has none within the limits
    (or with ``method="numeric"``, or without a closed form) the numeric solver
    runs: its answer, or its best attempt and why it failed.

    Parameters
    ----------
    machine : Machine
    T : array_like, shape (4, 4)
        Target pose in the world frame (a homogeneous transform; see
        :func:`check_targets`). ``"position"`` uses its translation, ``"tool-axis"``
        its translation and its z column.
    q0 : array_like, shape (n,), optional
        Start values (rad for R, length unit for T), clipped to the limits; default
        the nearest seed of the table (see the module docstring).
    task : {"pose", "position", "tool-axis"}
    tol_position : float, optional
        Largest position error of a success, in the length unit; default 1e-6 × L
        (L: :func:`~reconkin.singularity.measures.characteristic_length`).
    tol_angle : float, default 1e-6
        Largest angle error of a success, rad.
    max_iterations : int
        Iterations per attempt.
    restarts : int, default 20
        Attempts after the first: from the next-nearest seeds of the table (up to
        20), then from random joint values within the limits.
    seed : int or None
        Seed of the random restarts (the same seed, the same result).
    wrap : bool, default True
        Return R joints without limits in (−π, π].
    seeds : int, default DEFAULT_SEEDS (4096)
        Size K of the seed table of the default start and the first restarts (built
        once per machine and size, fixed seed); 0: no table (start from zeros,
        clipped; random restarts only).
    method : {"auto", "numeric"}
        ``"numeric"``: the numeric solver even where there is a closed form.
    backend : {"auto", "c", "reference"}
        Where the iteration runs. ``"c"``: the compiled solver
        (:mod:`reconkin.ik.compiled`: one library per number of joints, for every
        machine, compiled on first use and cached on disk; MachineError without a C
        compiler). ``"reference"``: the same iteration in Python. ``"auto"``
        (default): ``"c"`` when a C compiler is found, else ``"reference"``; also
        ``"reference"``, with one warning line per process, when the compiled solver
        cannot be built or loaded (the compiler fails, the cache cannot be written,
        more than 32 joints). Both take the same steps (to rounding), so the choice
        changes the speed, not the answer.

    Returns
    -------
    IKSolution

    Raises
    ------
    MachineError
        T not a finite 4×4 homogeneous transform, q0 of the wrong length or not
        finite, an unknown task, a bad tolerance or count.
    """
    task = check_task(task)
    Tt = _check_one(T)
    if Tt is None:
        Ts, single = check_targets(T)
        if not single:
            raise MachineError(f"T must have shape (4, 4), got {np.shape(T)}; use "
                               f"ikine_batch for several targets")
        Tt = Ts[0]
    _options(machine, tol_position, tol_angle, max_iterations, restarts, seeds)
    ctx = context(machine)
    backend = _batch_backend(ctx, check_option("backend", backend, IK_BACKENDS))
    if q0 is None:
        Q0 = None
    elif (type(q0) is np.ndarray and q0.shape == (ctx.n,) and q0.dtype == np.float64
          and all(map(math.isfinite, Q0 := q0.tolist()))):          # the fast path
        Q0 = [min(max(x, a), b) for x, a, b in zip(Q0, ctx.lo_list, ctx.hi_list)]
    else:
        Q0 = _check_q0(machine, q0, 1, ctx.lo, ctx.hi)[0].copy()
    cf = (None if check_option("method", method, ("auto", "numeric")) == "numeric"
          else closed_form.closed_form(machine, task))
    if cf is not None:
        found = nearest_closed(machine, cf, Tt, Q0, task, tol_position, tol_angle)
        if found is not None:
            return IKSolution(found[0], True, 0, Residual(*found[1]), "closed form",
                              machine.joint_names)
    with np.errstate(over="ignore", invalid="ignore"):
        q, ok, it, pres, ares, attempts = _solve_one(machine, Tt, Q0, task,
                                                     tol_position, tol_angle,
                                                     max_iterations, restarts, seed,
                                                     seeds, backend)
    raw = q
    if wrap and ctx.free_list:
        q = q.copy()
        for k in ctx.free_list:
            q[k] = math.pi - (math.pi - float(q[k])) % (2 * math.pi)
    success = bool(ok)
    if success:
        reason = "converged"
    else:
        def solve(other, start):
            with np.errstate(over="ignore", invalid="ignore"):
                r = _solve_one(other, Tt, start.tolist(), task, tol_position, tol_angle,
                               max_iterations, restarts, seed, seeds, backend)
            return r[0], r[1]
        reason = (f"not reached after {attempts} attempt(s): best position "
                  f"residual {pres:.3g} {machine.length_unit}".rstrip()
                  + f", angle {ares:.3g} rad: "
                  + explain(machine, Tt, raw, task, solve))
    return IKSolution(q, success, int(it), Residual(float(pres), float(ares)),
                      reason, machine.joint_names)


def ikine_batch(machine: Machine, Ts, q0=None, task: str = "pose",
                tol_position: float | None = None, tol_angle: float = 1e-6,
                max_iterations: int = DEFAULT_MAX_ITERATIONS,
                restarts: int = DEFAULT_RESTARTS, seed=0, backend: str = "auto",
                wrap: bool = True, seeds: int = DEFAULT_SEEDS) -> IKBatch:
    """:func:`ikine` for N targets at once, vectorised over N.

    Parameters
    ----------
    machine : Machine
    Ts : array_like, shape (N, 4, 4)
        Targets.
    q0 : array_like, shape (n,) or (N, n), optional
        Start values: one for all, or one per target.
    task, tol_position, tol_angle, max_iterations, restarts, seed, wrap, seeds
        As for :func:`ikine` (the first seed of each target among the first 1024 of
        the table).
    backend : {"auto", "c", "numpy", "reference"}
        ``"c"``: the compiled solver runs the iteration of :func:`ikine` on each row
        (:mod:`reconkin.ik.compiled`; MachineError without a C compiler).
        ``"numpy"`` and ``"reference"``: the iteration vectorised over the rows with
        NumPy, the poses and Jacobians from the batch kernels of that backend
        (:mod:`reconkin.kernels`; ``"numpy"`` generates a kernel per machine, with
        SymPy); the last few unsolved rows of an attempt are finished with the scalar
        iteration. ``"auto"`` (default): ``"c"`` when a C compiler is found, else
        ``"reference"`` (no SymPy); ``"reference"`` too when the compiled solver
        cannot be built or loaded (one warning line, as for :func:`ikine`). All take the same steps up
        to rounding, so the choice changes the speed, not the answers.

    Returns
    -------
    IKBatch
    """
    task = check_task(task)
    backend = solver_backend(machine, backend)
    _require_batch(machine, Ts, backend)
    Tt, single = check_targets(Ts, "Ts")
    if single:
        raise MachineError(f"Ts must have shape (N, 4, 4), got {np.shape(Ts)}; use ikine "
                           f"for one target")
    _options(machine, tol_position, tol_angle, max_iterations, restarts, seeds)
    N = len(Tt)
    _, lo, hi, *_ = solver_constants(machine)
    Q0 = None if q0 is None else np.array(_check_q0(machine, q0, N, lo, hi), dtype=float)
    if N == 0:
        return IKBatch(np.zeros((0, machine.n)), np.zeros(0, bool), np.zeros(0, int),
                       np.zeros(0), np.zeros(0))
    with np.errstate(over="ignore", invalid="ignore"):
        q, ok, it, pres, ares, _ = _solve(machine, Tt, Q0, task, tol_position, tol_angle,
                                          max_iterations, restarts, seed, backend, seeds)
    return IKBatch(_wrap(machine, q) if wrap else q, ok, it, pres, ares)
