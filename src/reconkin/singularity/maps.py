"""Maps of a singularity measure over two joints, with the symbolic singular curves.

:func:`singularity_map` evaluates a measure of :mod:`reconkin.singularity.measures` on
a grid over joints I and J, the other joints fixed; :func:`map_curves` traces the zero
sets of every condition from :func:`reconkin.singularity.singular_conditions` on that
slice; :func:`write_csv` writes the numbers. Axes are in degrees for rotational joints,
the machine's length unit for translational ones. The image is drawn by
:mod:`reconkin.singularity.plots`.

``task=`` (``"pose"``, ``"position"``, ``"tool-axis"``, :mod:`reconkin.tasks`) maps the
measure of that task's Jacobian at the tool point, and the curves are those of the
same task's conditions (``singular_conditions(machine, task=...)``); without it the
measure is that of the pose Jacobian of the tool point (the last DH frame's origin
when the machine has no base or tool frame).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import sympy as sp

from ..support import memory
from ..support.display import one_line
from ..errors import MachineError
from ..support.files import atomic_write
from ..model import MAX_ANGLE, MAX_LENGTH, MachineModel as Machine, real_numbers
from ..options import check_option, short_repr
from ..transforms import joint_symbols
from .measures import MEASURES, characteristic_length, check_length, measure

__all__ = ["SingularityMap", "singularity_map", "default_fixed", "map_curves", "write_csv",
           "check_range", "check_grid", "MAX_BYTES", "SINGULAR_RTOL", "CONSTANT_RTOL",
           "map_bytes"]

MAX_BYTES = 1 << 30
"""Default memory budget of a map (1 GiB): the grid, its joint values and the image."""

POINT_BYTES = 88
"""Peak bytes of a map per grid point: its values, joint values and plotted image
(``reconkin map`` measured at 70 B a point over grids of 1000 to 2000, with a margin)."""

CSV_POINT_BYTES = 32
"""Peak bytes per grid point added by writing the map's CSV (measured 23 B)."""

WORK_BYTES = 48 << 20
"""Peak bytes of a map beyond those per point: the measure's work on one chunk of
poses and the drawing (measured 17-30 MB)."""

SINGULAR_RTOL = 1e-12
"""A grid point counts as singular when σ_min ≤ SINGULAR_RTOL · σ_max (scaled Jacobian)."""

CONSTANT_RTOL = 1e-9
"""A map is constant when ``max − min ≤ CONSTANT_RTOL · max |value|`` over its finite
values."""

@dataclass(frozen=True)
class SingularityMap:
    """A measure on a grid over two joints.

    Attributes
    ----------
    machine : Machine
    joints : tuple of int
        The two joints (1-based) of the x and y axes.
    x, y : ndarray, shape (N,)
        Axis values in display units (degrees for R joints, the length unit for T).
    values : ndarray, shape (N, N)
        ``values[iy, ix]``: the measure at ``(x[ix], y[iy])``.
    measure : str
    fixed : ndarray, shape (n,)
        Joint values of the other joints (rad / length unit); entries I, J unused.
    length : float
        Characteristic length used by the measure.
    singular_everywhere : bool
        Every grid point is numerically singular (σ_min/σ_max of the scaled Jacobian at
        most :data:`SINGULAR_RTOL`): e.g. a fixed joint on a wrist singularity. The
        values are then zero (or infinite) up to rounding noise.
    constant : float or None
        The value of a (numerically) constant map — all its finite values within
        :data:`CONSTANT_RTOL` of each other — as drawn; 0 (manipulability, σ_min,
        inverse condition) or inf (condition number) when singular everywhere; else
        None.
    task : {"pose", "position", "tool-axis"} or None
        The task whose Jacobian is measured (None: the 6-row Jacobian of the last DH
        frame's origin).
    notes : tuple of str
        One line each: what a reader of the map must know (singular everywhere,
        constant). :func:`~reconkin.singularity.plots.plot_map` and
        :func:`~reconkin.singularity.plots.save_map` put them in the figure, and
        log them when the map is singular everywhere (logger ``"reconkin"``, level
        WARNING: one line on stderr when logging is not configured).
    """

    machine: Machine
    joints: tuple[int, int]
    x: np.ndarray
    y: np.ndarray
    values: np.ndarray
    measure: str
    fixed: np.ndarray
    length: float
    singular_everywhere: bool = False
    constant: float | None = None
    notes: tuple[str, ...] = ()
    task: str | None = None

    @property
    def rows(self) -> int:
        """Rows of the Jacobian measured (6 without a task)."""
        from ..tasks import task_rows
        return 6 if self.task is None else task_rows(self.task)

    def axis_unit(self, k: int) -> str:
        """``"deg"`` or the length unit, for axis 0 (x) or 1 (y)."""
        return _unit(self.machine, self.joints[k])

    def poses(self, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        """Joint vectors (rad / length unit), shape ``(len(ix), n)``, of grid cells."""
        return _poses(self.machine, self.joints, self.fixed, self.x[ix], self.y[iy])


def _unit(m: Machine, joint: int) -> str:
    return "deg" if m.joints[joint - 1].is_rotational else (m.length_unit or "length")


def _to_internal(m: Machine, joint: int, v: np.ndarray) -> np.ndarray:
    return np.radians(v) if m.joints[joint - 1].is_rotational else v


def _poses(m, joints, fixed, xv, yv) -> np.ndarray:
    Q = np.tile(np.asarray(fixed, dtype=float), (np.size(xv), 1))
    Q[:, joints[0] - 1] = _to_internal(m, joints[0], np.asarray(xv, dtype=float))
    Q[:, joints[1] - 1] = _to_internal(m, joints[1], np.asarray(yv, dtype=float))
    return Q


def map_bytes(grid: int, csv: bool = False) -> int:
    """Peak memory of a ``grid × grid`` map, in bytes: its values, joint values and one
    plotted image (:data:`POINT_BYTES` a point), and with ``csv`` the writing of its
    numbers (:data:`CSV_POINT_BYTES` more), and :data:`WORK_BYTES` (measured; the same
    for every machine, whose symbolic work is done before the grid is filled).

    Examples
    --------
    >>> map_bytes(1000) == 1000 ** 2 * POINT_BYTES + WORK_BYTES
    True
    """
    return int(grid) ** 2 * (POINT_BYTES + CSV_POINT_BYTES * bool(csv)) + WORK_BYTES


def _check_joints(machine: Machine, joints: Sequence[int]) -> tuple[int, int]:
    if len(joints) != 2:
        raise MachineError(f"--joints: give two joints I,J, got {len(joints)}")
    for j in joints:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 1 <= j <= machine.n:
            raise MachineError(f"--joints: {machine.name} has joints 1..{machine.n}, got {j!r}")
    if joints[0] == joints[1]:
        raise MachineError(f"--joints: two different joints needed, got {joints[0]} twice")
    return int(joints[0]), int(joints[1])


def default_fixed(machine: Machine, joints: Sequence[int], report=None,
                  tol: float = 1e-9, task: str | None = None) -> np.ndarray:
    """Values for the joints a map does not sweep: zeros, moved off every singular
    condition that involves only those fixed joints.

    At zeros many machines sit on a wrist singularity (the PA10-6C's ``sin q5 = 0``),
    which would make the whole map zero. Each condition of ``report`` whose joints are
    all fixed and which vanishes (``|factor| < tol``) at the current values has its
    joints moved to 30° (R) or a quarter of the characteristic length (T), then 60° /
    half the length if it still vanishes.

    Parameters
    ----------
    machine : Machine
    joints : (int, int)
        The swept joints (1-based); they are left at 0 here.
    report : SingularityReport, optional
        From :func:`reconkin.singularity.singular_conditions`; computed (for ``task``)
        if not given. When it is incomplete, the zeros are returned as they are.
    tol : float, default 1e-9
        A factor below this in absolute value counts as vanishing.
    task : {"pose", "position", "tool-axis"}, optional
        The task whose conditions are avoided when ``report`` is not given.

    Returns
    -------
    ndarray, shape (n,)

    Examples
    --------
    >>> import reconkin
    >>> import numpy as np
    >>> np.degrees(default_fixed(reconkin.load("pa10-6c"), (2, 3))).round(6).tolist()
    [0.0, 0.0, 0.0, 0.0, 30.0, 0.0]
    """
    I, J = _check_joints(machine, joints)
    fixed = np.zeros(machine.n)
    if report is None:
        from .conditions import singular_conditions
        report = singular_conditions(machine, task="pose" if task is None else task)
    if not report.complete:
        return fixed
    qs = joint_symbols(machine.n)
    L = characteristic_length(machine)
    for cond in report.factors:
        if not cond.joints or set(cond.joints) & {I, J}:
            continue
        f = sp.lambdify([qs[k - 1] for k in cond.joints], cond.expr, "math")
        for step in (1, 2, None):
            if abs(float(f(*(fixed[k - 1] for k in cond.joints)))) >= tol or step is None:
                break
            for k in cond.joints:
                rot = machine.joints[k - 1].is_rotational
                fixed[k - 1] = step * math.pi / 6 if rot else step * L / 4
    return fixed


def singularity_map(machine: Machine, joints: Sequence[int], *, grid: int = 200,
                    fixed: Sequence[float] | np.ndarray | None = None,
                    measure_name: str = "manipulability",
                    ranges: Sequence[Sequence[float]] | None = None,
                    length: float | None = None, max_bytes: int = MAX_BYTES,
                    chunk: int = 65536, task: str | None = None) -> SingularityMap:
    """Evaluate a measure over a ``grid × grid`` grid of joints I and J.

    Parameters
    ----------
    machine : Machine
    joints : (int, int)
        1-based joints of the x and y axes.
    grid : int, default 200
        Points per axis (≥ 2).
    fixed : array_like, shape (n,), optional
        Values of the other joints (rad for R, length unit for T); default
        :func:`default_fixed` (zeros, moved off the singularities of the fixed joints).
    measure_name : str, default "manipulability"
        A key of :data:`reconkin.singularity.measures.MEASURES`.
    ranges : ((lo, hi), (lo, hi)), optional
        Axis ranges in display units, each checked by :func:`check_range` (None: the
        default); default ``(-180, 180)`` degrees for an R joint,
        ``±L`` for a T joint, L the characteristic length
        (:func:`~reconkin.singularity.measures.characteristic_length`: the arm's
        lengths, else the offsets of the T joints, else one metre in the machine's
        length unit).
    length : float, optional
        Characteristic length of the measure (default
        :func:`~reconkin.singularity.measures.characteristic_length`).
    max_bytes : int, default :data:`MAX_BYTES`
        Refuse (MachineError) a grid needing more memory than this (:func:`map_bytes`).
    chunk : int, default 65536
        Poses per batch of Jacobians (bounds the working memory).
    task : {"pose", "position", "tool-axis"}, optional
        Measure this task's Jacobian at the tool point (module docstring).

    Returns
    -------
    SingularityMap

    Examples
    --------
    >>> import reconkin
    >>> import numpy as np
    >>> m = reconkin.load("pa10-6c")
    >>> s = singularity_map(m, (3, 5), grid=5, fixed=np.zeros(6))
    >>> s.values.shape, float(s.values[2, 2])       # q3 = q5 = 0: singular
    ((5, 5), 0.0)
    """
    I, J = _check_joints(machine, joints)
    if task is not None:
        from ..tasks import check_task
        task = check_task(task)
    check_grid(grid, max_bytes)
    check_option("measure_name", measure_name, tuple(MEASURES))
    fixed = (default_fixed(machine, (I, J), task=task) if fixed is None
             else machine.check_q(fixed).copy())
    L = check_length(machine, length)
    if ranges is not None and (isinstance(ranges, (str, bytes))
                               or not hasattr(ranges, "__len__") or len(ranges) != 2):
        raise MachineError(f"ranges: expected two ranges (x, y), got {short_repr(ranges)}")
    x, y = (_axis(machine, j, None if ranges is None else ranges[k], L, grid)
            for k, j in enumerate((I, J)))
    with np.errstate(all="ignore"):       # inf/0 at singular poses are results, not noise
        values = _grid_values(machine, (I, J), fixed, x, y, measure_name, L, chunk, task)
        everywhere = _singular_everywhere(machine, (I, J), fixed, x, y, L, chunk, task)
    constant, notes = _constant(values, measure_name, everywhere, (I, J), machine, fixed)
    return SingularityMap(machine, (I, J), x, y, values, measure_name, fixed, float(L),
                          everywhere, constant, notes, task)


def check_grid(grid, max_bytes: int = MAX_BYTES, csv: bool = False) -> None:
    """Refuse (MachineError, one line) a grid that is no integer ≥ 2, or whose map
    (:func:`map_bytes`, with its CSV when ``csv``) needs more than ``max_bytes`` or more
    than the memory available (:func:`reconkin.support.memory.require`)."""
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise MachineError(f"--grid must be an integer of at least 2, got {grid!r}")
    need = map_bytes(grid, csv)
    if need > max_bytes:
        raise MachineError(f"--grid {grid}: the map needs about {memory.gib(need)}, more "
                           f"than the {memory.gib(max_bytes)} allowed")
    memory.require(need, f"--grid {grid}: the map")


def check_range(span, what: str, rotational: bool, grid: int = 2) -> tuple[float, float]:
    """``(lo, hi)`` of an axis range in display units, or MachineError, one line naming
    ``what`` (``"--xrange"``, ``"range of q2"``): two real numbers, ``lo < hi``,
    within ±:data:`~reconkin.model.MAX_ANGLE` degrees for an R joint and
    ±:data:`~reconkin.model.MAX_LENGTH` for a T joint (the bounds of a machine file's
    angles and lengths), and wide enough for ``grid`` distinct values.

    Examples
    --------
    >>> check_range((-90, 90), "--xrange", rotational=True)
    (-90.0, 90.0)
    >>> check_range((-1e308, 1e308), "--xrange", rotational=True)
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: --xrange: LO and HI must be within ±1e+09 deg, got -1e+308, 1e+308
    """
    values = real_numbers(span, what, "LO, HI").astype(float)
    if values.shape != (2,):
        raise MachineError(f"{what}: expected two values LO,HI, got shape {values.shape}")
    lo, hi = values.tolist()
    bound, unit = (MAX_ANGLE, " deg") if rotational else (MAX_LENGTH, "")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise MachineError(f"{what}: LO and HI must be finite, got {lo:g}, {hi:g}")
    if not (abs(lo) <= bound and abs(hi) <= bound):
        raise MachineError(f"{what}: LO and HI must be within ±{bound:g}{unit}, got "
                           f"{lo:g}, {hi:g}")
    if not lo < hi:
        raise MachineError(f"{what}: need LO < HI, got {lo:g}, {hi:g}")
    if grid >= 2 and (hi - lo) / (grid - 1) <= 4 * np.spacing(max(abs(lo), abs(hi))):
        raise MachineError(f"{what}: {lo!r}, {hi!r} are too close together for {grid} "
                           f"distinct values")
    return lo, hi


def _axis(machine: Machine, j: int, span, L: float, grid: int) -> np.ndarray:
    """The ``grid`` values of joint ``j`` in display units: over ``span`` (checked) or
    by default the joint type's sampling range: ``(-180, 180)`` degrees for an R
    joint, ``±L`` for a T joint."""
    kind = machine.joints[j - 1].kind
    if span is not None:
        lo, hi = check_range(span, f"range of q{j}", kind.is_rotational, grid)
    else:
        lo, hi = kind.sampling_range(L)
        if kind.is_rotational:
            lo, hi = math.degrees(lo), math.degrees(hi)
    return np.linspace(lo, hi, grid)


def _grid_values(machine: Machine, joints, fixed, x, y, measure_name: str, L: float,
                 chunk: int, task: str | None = None) -> np.ndarray:
    """The measure at every grid point, ``values[iy, ix]``, in batches of ``chunk``."""
    X, Y = np.meshgrid(x, y)                       # (N, N): row iy, column ix
    flat_x, flat_y = X.ravel(), Y.ravel()
    values = np.empty(flat_x.size)
    for start in range(0, flat_x.size, chunk):
        sl = slice(start, start + chunk)
        Q = _poses(machine, joints, fixed, flat_x[sl], flat_y[sl])
        values[sl] = measure(measure_name, machine, Q, length=L, task=task)
    return values.reshape(y.size, x.size)


def _singular_everywhere(machine, joints, fixed, x, y, L, chunk, task=None) -> bool:
    """Every grid point singular (σ_min ≤ :data:`SINGULAR_RTOL`·σ_max)? A subgrid of at
    most 17 × 17 points first; all points only when every one of those is singular."""
    def singular(xv, yv):
        Q = _poses(machine, joints, fixed, xv, yv)
        return np.all(measure("inverse-condition", machine, Q, length=L, task=task)
                      <= SINGULAR_RTOL)
    step = max(1, (x.size - 1) // 16)
    X, Y = np.meshgrid(x[::step], y[::step])
    if not singular(X.ravel(), Y.ravel()):
        return False
    X, Y = np.meshgrid(x, y)
    fx, fy = X.ravel(), Y.ravel()
    return all(singular(fx[k:k + chunk], fy[k:k + chunk]) for k in range(0, fx.size, chunk))


def _constant(values, measure_name, everywhere, joints, machine, fixed):
    """``(constant value or None, notes)`` of a map (see :class:`SingularityMap`)."""
    I, J = joints
    if everywhere:
        value = math.inf if measure_name == "condition" else 0.0
        others = [k + 1 for k in range(machine.n) if k + 1 not in joints]
        where = (f"the fixed joints ({', '.join(f'q{k}' for k in others)}) hold a singular "
                 f"pose, or the structure is singular everywhere" if others
                 else "the structure is singular everywhere")
        return value, (f"every point of the map over q{I}, q{J} is singular: {where}; "
                       f"the {measure_name} is {value:g} up to rounding",)
    finite = values[np.isfinite(values)]
    if finite.size == values.size and finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        if hi - lo <= CONSTANT_RTOL * max(abs(lo), abs(hi)):
            value = float(np.median(finite))
            return value, (f"the {measure_name} does not change over q{I}, q{J}: constant "
                           f"{value:.6g}",)
    return None, ()


def map_curves(smap: SingularityMap, report, fine: int = 400):
    """Zero sets of each condition on the map's slice, for contouring.

    Parameters
    ----------
    smap : SingularityMap
    report : SingularityReport
        From :func:`reconkin.singularity.singular_conditions` with numeric geometry
        (for the map's task).
    fine : int, default 400
        Points per axis of the grid the curves are traced on.

    Returns
    -------
    list of (Condition, X, Y, Z)
        ``Z`` of shape ``(fine, fine)`` is the factor on the slice (X, Y in display
        units); its level-0 contour is the singular curve. Conditions constant on the
        slice are left out (a nonzero constant has no curve; one that is zero makes the
        whole slice singular, which the map itself shows).
    """
    m = smap.machine
    qs = joint_symbols(m.n)
    I, J = smap.joints
    x = np.linspace(smap.x[0], smap.x[-1], fine)
    y = np.linspace(smap.y[0], smap.y[-1], fine)
    X, Y = np.meshgrid(x, y)
    out = []
    for cond in report.factors:
        if not (set(cond.joints) & {I, J}):
            continue
        subs = {qs[k]: float(smap.fixed[k]) for k in range(m.n) if k + 1 not in (I, J)}
        expr = cond.expr.subs(subs)
        f = sp.lambdify((qs[I - 1], qs[J - 1]), expr, "numpy")
        with np.errstate(all="ignore"):     # non-finite values: no contour there
            Z = np.broadcast_to(np.asarray(
                f(_to_internal(m, I, X), _to_internal(m, J, Y)), dtype=float), X.shape)
        out.append((cond, X, Y, Z))
    return out


def _csv_writer(smap: SingularityMap):
    I, J = smap.joints
    X, Y = np.meshgrid(smap.x, smap.y)
    data = np.column_stack([X.ravel(), Y.ravel(), smap.values.ravel()])
    header = one_line(f"q{I} [{smap.axis_unit(0)}],q{J} [{smap.axis_unit(1)}],{smap.measure}")
    return lambda name: np.savetxt(name, data, delimiter=",", header=header,
                                   comments="", fmt="%.10g")


def write_csv(smap: SingularityMap, path: str | os.PathLike) -> None:
    """Write ``x, y, value`` rows (display units), one per grid point, atomically
    (:func:`reconkin.support.files.atomic_write`: a link is kept, a non-regular file refused)."""
    atomic_write(path, _csv_writer(smap))
