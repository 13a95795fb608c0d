"""Numeric distance-to-singularity measures: manipulability, condition number, σ_min.

All act on the geometric Jacobian, rows ``(v, ω)``, base frame (paper eq. 14–17). Its
linear rows carry a length (mm/rad for a rotational column) while the angular rows do
not, so singular values mix units. Every measure therefore works on the scaled
Jacobian ``Ĵ = diag(I₃/L, I₃) · J · diag(L^{T_i})``, with L a characteristic length:
the linear rows are divided by L and the column of each translational joint is
multiplied by L (its variable is counted in units of L). Every entry of Ĵ is then
dimensionless, and the measures do not change when the machine's length unit does
(with L in that unit). ``length=None`` takes :func:`characteristic_length`; pass
``length=1`` to use J as it is.

Single poses ``q`` of shape ``(n,)`` give floats; batches ``Q`` of shape ``(N, n)``
give arrays of shape ``(N,)``. The Jacobian of one pose is the numeric reference
(:func:`reconkin.jacobian.numeric_jacobian`, vector method, base frame): nothing is
generated and SymPy is not imported. A batch's Jacobians come from the batch kernels
(:func:`reconkin.kernels.jacobian_batch`, generated on first use); both give the same
measures to rounding.

``task=`` (``"pose"``, ``"position"``, ``"tool-axis"``, :mod:`reconkin.tasks`) measures
the task Jacobian of the tool point instead (world frame,
:meth:`reconkin.Machine.jacobian` with ``task=``; its linear rows divided by L, the
tool-axis rows dimensionless like ω). Without ``task`` it is the pose Jacobian of the
tool point: the last DH frame's origin when the machine has no ``[base]`` or ``[tool]``.
"""

from __future__ import annotations

import numpy as np

from ..support import memory
from ..errors import MachineError
from ..jacobian import numeric_jacobian
from ..kernels import jacobian_batch
from ..compiled_state import compiled
from ..model import MAX_LENGTH, MachineModel as Machine, real_numbers
from ..options import check_option, short_repr

__all__ = ["characteristic_length", "check_length", "scaled_jacobian", "singular_values",
           "manipulability", "condition_number", "sigma_min", "MEASURES", "measure",
           "fast_measures"]


_METRE = {"m": 1.0, "dm": 10.0, "cm": 100.0, "mm": 1000.0, "um": 1e6, "µm": 1e6,
          "in": 1000 / 25.4, "inch": 1000 / 25.4, "ft": 1000 / 304.8}
"""One metre in each length unit :func:`characteristic_length` knows."""


def characteristic_length(machine: Machine) -> float:
    """A length scale of the machine, in its length unit.

    1. ``Σ|a_i| + Σ|d_i|`` over the rotational joints' d (the lengths that make the
       arm). The d of a translational joint is an offset of its variable, not a link
       length, and is left out here;
    2. when that sum is 0 (a gantry: translational joints and a wrist without
       offsets), ``Σ|d_i|`` of the translational joints: their offsets, the size of
       the machine's frame;
    3. when that is 0 too, one metre in the machine's length unit (1000 for ``"mm"``;
       m, dm, cm, mm, um, in, ft are known), or 1 when the unit is none of these.

    Examples
    --------
    >>> import reconkin
    >>> characteristic_length(reconkin.load("pa10-6c"))
    1317.0
    """
    total = sum(abs(j.a) for j in machine.joints) + sum(
        abs(j.d) for j in machine.joints if j.is_rotational)
    if total > 0:
        return float(total)
    offsets = sum(abs(j.d) for j in machine.joints if not j.is_rotational)
    if offsets > 0:
        return float(offsets)
    return float(_METRE.get((machine.length_unit or "").strip().lower(), 1.0))


def check_length(machine: Machine, length: float | None) -> float:
    """``length`` as a float, or the machine's characteristic length when it is None.

    Raises
    ------
    MachineError
        ``length`` is not a number within ``[1/MAX_LENGTH, MAX_LENGTH]`` (a smaller or
        larger one makes the scaled Jacobian overflow).

    Examples
    --------
    >>> import reconkin
    >>> check_length(reconkin.load("pa10-6c"), None), check_length(None, 500)
    (1317.0, 500.0)
    """
    if length is None:
        return characteristic_length(machine)
    if (isinstance(length, bool) or not isinstance(length, (int, float, np.integer,
                                                                np.floating))
            or not 1 / MAX_LENGTH <= length <= MAX_LENGTH):
        raise MachineError(f"length (the characteristic length) must be a positive "
                           f"number from {1 / MAX_LENGTH:g} to {MAX_LENGTH:g}, got "
                           f"{short_repr(length)}")
    return float(length)


#: Most characteristic lengths whose scales a machine's compiled state keeps.
_SCALES_KEPT = 16


def _scale(machine: Machine, length: float | None) -> np.ndarray:
    """The entrywise scale of the Jacobian, shape ``(6, n)``: ``1/L`` on the linear
    rows, times ``L`` on the columns of T joints; kept in the machine's compiled
    state (:func:`reconkin.compiled`) for each ``length`` asked for."""
    kept = compiled(machine).part("scales", dict)
    key = (type(length), length)
    scale = kept.get(key)
    if scale is not None:
        return scale
    L = check_length(machine, length)
    rows = np.array([[1.0 / L]] * 3 + [[1.0]] * 3)
    scale = rows * np.array([1.0 if row.rot else L for row in machine.dh])
    scale.flags.writeable = False
    if len(kept) < _SCALES_KEPT:
        kept[key] = scale
    return scale


def fast_measures(machine: Machine) -> "tuple | None":
    """``(extension, L, rtol)``: the compiled extension with the one-pose measures
    (``manip``, ``cond``) once the machine's compiled kernels are loaded (kept in its
    compiled state), the characteristic length and the singular threshold of the
    condition number; ``()`` for a machine with a base or tool (measured at the tool
    point: the checked path); else None, after counting the call towards the
    kernels' build (:mod:`reconkin.kernels`)."""
    state = compiled(machine)
    fast = state.fast_measures
    if fast is not None:
        return fast
    if machine.has_frames:
        state.install_measures(())
        return ()
    from .. import kernels, native
    if kernels.auto_kernel(machine, "vector", "base") is None:
        return None
    lib = native.loaded(machine)
    if lib is None or lib.extension is None:
        return None
    state.install_measures((lib.extension, float(characteristic_length(machine)),
                            SINGULAR_RTOL))
    return state.fast_measures


def scaled_jacobian(machine: Machine, J: np.ndarray, length: float | None = None
                    ) -> np.ndarray:
    """``diag(I/L, I) · J · diag(L for T columns, 1 for R)``, for J of shape ``(..., 6, n)``."""
    return np.asarray(J, dtype=float) * _scale(machine, length)


def _check_Q(machine: Machine, q) -> tuple[np.ndarray, bool]:
    """``(Q of shape (N, n), single)`` from one pose ``(n,)`` or a batch ``(N, n)``."""
    arr = real_numbers(q, f"{machine.name}: q").astype(float, copy=False)
    single = arr.ndim == 1
    Q = arr[None, :] if single else arr
    if Q.ndim != 2 or Q.shape[1] != machine.n:
        raise MachineError(f"{machine.name}: q: expected joint values of shape "
                           f"({machine.n},) or (N, {machine.n}), got {arr.shape}")
    if not np.isfinite(Q).all():
        raise MachineError(f"{machine.name}: q: joint values must be finite")
    return Q, single


def _task_scale(machine: Machine, task: str, length: float | None) -> np.ndarray:
    """The entrywise scale of the task Jacobian, shape ``(rows, n)``: ``1/L`` on its 3
    linear rows, times ``L`` on the columns of T joints (row selection commutes with
    this scaling: the tool-axis rows are combinations of the ω rows)."""
    from ..tasks import task_rows
    base = _scale(machine, length)
    rows = task_rows(task)
    if rows == 6 or rows == 3:
        return base[:rows]
    return np.vstack([base[:3], base[3:5]])


def scaled_task_jacobians(machine: Machine, Q: np.ndarray, task: str,
                          length: float | None = None, backend: str = "auto") -> np.ndarray:
    """The scaled task Jacobians Ĵ of the tool point at the rows of ``Q`` (N, n):
    shape (N, rows, n), what every measure of this module is of (module docstring)."""
    return machine.jacobian_batch(Q, task=task, backend=backend) * _task_scale(
        machine, task, length)


#: Peak bytes of a measure of a batch per pose and joint (at least 6 joints counted):
#: measured for the PA10-6C and the iiwa14, about 110 B at 10^6 poses, with a margin.
MEASURE_BYTES = 170


def _singular_values(machine: Machine, q, length: float | None, task: str | None = None,
                     backend: str = "auto") -> tuple[np.ndarray, bool]:
    """``(s of shape (N, min(rows, n)), single)``: the singular values of the scaled
    (task) Jacobian, descending, at one pose (numeric Jacobian) or a batch (kernels).
    A batch that cannot fit in memory is refused before anything is allocated."""
    count = memory.rows(q, 2)
    memory.require(count * max(machine.n, 6) * MEASURE_BYTES,
                   f"{machine.name}: a measure of {count:,} poses", "give fewer poses at a time")
    Q, single = _check_Q(machine, q)
    if task is not None or machine.has_frames:          # the tool point's task Jacobian
        from ..tasks import check_task
        task = check_task("pose" if task is None else task)
        scale = _task_scale(machine, task, length)
        if single:
            J = machine.jacobian(Q[0], task=task, backend="reference")[None] * scale
        else:
            J = scaled_task_jacobians(machine, Q, task, length, backend)
        return np.linalg.svd(J, compute_uv=False), single
    if single:      # eq. 14-17 at one pose: no generated code, no SymPy
        J = numeric_jacobian(machine, Q[0], method="vector", frame="base")[None]
    else:
        J = jacobian_batch(machine, Q, backend=backend)  # (N, 6, n), base frame, (v, ω)
    return np.linalg.svd(scaled_jacobian(machine, J, length), compute_uv=False), single


def singular_values(machine: Machine, q, *, length: float | None = None,
                    task: str | None = None, backend: str = "auto") -> np.ndarray:
    """Singular values of the scaled Jacobian (module docstring), descending:
    shape ``(min(6, n),)`` for one pose, ``(N, min(6, n))`` for a batch (``rows``
    instead of 6 for ``task``). ``backend``: of the batch Jacobians
    (:func:`reconkin.kernels.jacobian_batch`; ``"reference"`` generates no code).

    Examples
    --------
    >>> import reconkin
    >>> singular_values(reconkin.load("cnc-fig1b"), [0.0] * 6).round(3)
    array([1.414, 1.049, 1.   , 1.   , 0.953, 0.   ])
    """
    from ..options import SINGLE_BACKENDS, check_backend
    s, single = _singular_values(machine, q, length, task,
                                 check_backend(backend, SINGLE_BACKENDS))
    return s[0] if single else s


def _out(x: np.ndarray, single: bool):
    return float(x[0]) if single else x


def manipulability(machine: Machine, q, *, length: float | None = None,
                   task: str | None = None):
    """Yoshikawa's manipulability ``w = sqrt(det(Ĵ Ĵᵀ))`` (n ≥ rows) or
    ``sqrt(det(ĴᵀĴ))`` (n < rows): the product of the singular values of the scaled
    (task) Jacobian Ĵ.

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,) or (N, n)
    length : float, optional
        Characteristic length L (module docstring); default
        :func:`characteristic_length`.
    task : {"pose", "position", "tool-axis"}, optional
        Measure the task Jacobian of the tool point (module docstring); default the
        6-row Jacobian of the last DH frame's origin.

    Returns
    -------
    float or ndarray of shape (N,)

    Examples
    --------
    >>> import reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> manipulability(m, [0.3, 0.5, 0.0, 0.2, 0.7, 0.1])   # q3 = 0: elbow singular
    0.0
    >>> hh = reconkin.load("five-axis-head-head")           # A = 0: tool along C
    >>> manipulability(hh, [0, 0, -100, 0.4, 0.0], task="tool-axis")
    0.0
    """
    s, single = _singular_values(machine, q, length, task)
    return _out(np.prod(s, axis=1), single)


def sigma_min(machine: Machine, q, *, length: float | None = None,
              task: str | None = None):
    """Smallest singular value of the scaled Jacobian; 0 at a singular pose.
    Shapes, ``length`` and ``task`` as for :func:`manipulability`."""
    s, single = _singular_values(machine, q, length, task)
    return _out(s[:, -1], single)


#: ``σ_min ≤ SINGULAR_RTOL · σ_max`` counts as singular in :func:`condition_number`
#: (about the rounding level of an SVD in double precision).
SINGULAR_RTOL = 1e-15


def condition_number(machine: Machine, q, *, length: float | None = None,
                     singular_rtol: float = SINGULAR_RTOL, task: str | None = None):
    """``σ_max / σ_min`` of the scaled Jacobian, ≥ 1, ``inf`` at a singular pose.

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,) or (N, n)
        One pose or a batch.
    length : float, optional
        Characteristic length L, as for :func:`manipulability`.
    singular_rtol : float, default 1e-15
        A pose counts as singular (result ``inf``) when ``σ_min ≤ singular_rtol · σ_max``
        (about the rounding level of the SVD in double precision); must be ≥ 0.
    task : {"pose", "position", "tool-axis"}, optional
        As for :func:`manipulability`.

    Returns
    -------
    float or ndarray of shape (N,)

    Examples
    --------
    >>> import reconkin
    >>> m = reconkin.load("cnc-fig1b")
    >>> condition_number(m, [0, 0, 0, 0, 0, 0])   # sin q5 = 0: wrist singular
    inf
    >>> condition_number(m, [0, 0, 0, 0, 1e-9, 0], singular_rtol=1e-6)
    inf
    """
    if (isinstance(singular_rtol, bool) or not np.isfinite(singular_rtol)
            or singular_rtol < 0):
        raise MachineError(f"singular_rtol must be a finite number >= 0, got "
                           f"{singular_rtol!r}")
    s, single = _singular_values(machine, q, length, task)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(s[:, -1] > s[:, 0] * singular_rtol, s[:, 0] / s[:, -1], np.inf)
    return _out(k, single)


def _inverse_condition(machine: Machine, q, *, length: float | None = None,
                       task: str | None = None):
    s, single = _singular_values(machine, q, length, task)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(s[:, 0] > 0, s[:, -1] / s[:, 0], 0.0)
    return _out(r, single)


MEASURES = {
    "manipulability": manipulability,
    "sigma-min": sigma_min,
    "inverse-condition": _inverse_condition,
    "condition": condition_number,
}
"""Measures by name (``inverse-condition`` is ``σ_min/σ_max`` ∈ [0, 1])."""


def measure(name: str, machine: Machine, q, *, length: float | None = None,
            task: str | None = None):
    """The measure ``name`` of :data:`MEASURES` at ``q`` (one pose or a batch), of the
    task Jacobian for ``task`` (see :func:`manipulability`)."""
    check_option("measure", name, tuple(MEASURES))
    if task is None:
        return MEASURES[name](machine, q, length=length)
    return MEASURES[name](machine, q, length=length, task=task)
