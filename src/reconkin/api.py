"""The methods of :class:`reconkin.Machine`: the library's algorithms, one call each.

:mod:`reconkin.model` holds a machine's data; the algorithms are functions of a
machine in the modules above it (:mod:`reconkin.transforms`, :mod:`reconkin.kernels`,
:mod:`reconkin.jacobian`, :mod:`reconkin.singularity.measures`). This module gathers
the ones users call as methods and attaches them to :class:`~reconkin.model.Machine`
when :mod:`reconkin` is imported; every function here is also callable as
``api.jacobian(m, q)``. Nothing below imports this module, so there is no import
cycle; the modules used are imported on first call (the numeric ones do not import
SymPy, the symbolic ones do).

Examples
--------
>>> import reconkin
>>> m = reconkin.load("pa10-6c")
>>> m.fkine([0, 0, 0, 0, 0, 0])[:3, 3].round(6)
array([   0.,    0., 1317.])
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .model import Machine
from .errors import MachineError
from .options import Backend, Frame, Geometry, Method, check_frame

if TYPE_CHECKING:  # pragma: no cover
    import sympy

__all__ = ["fkine", "fkine_all", "jacobian", "jacobian_batch", "fkine_batch",
           "manipulability", "condition_number", "sigma_min", "singular_values",
           "symbolic_fkine", "symbolic_jacobian", "ikine", "ikine_batch", "plot", "METHOD_NAMES"]

_MODULES: dict[str, ModuleType] = {}


def _module(name: str) -> ModuleType:
    """The submodule ``reconkin.<name>``, imported on first use and then kept (a
    dictionary lookup costs less than an import statement in every call)."""
    module = _MODULES.get(name)
    if module is None:
        module = _MODULES[name] = importlib.import_module(f"{__package__}.{name}")
    return module


# --- base and tool frames ------------------------------------------------------------

_FRAMES_KEY = "_reconkin_frames"
#: The keys of :mod:`reconkin.kernels` for the compiled single-call functions.
_FAST_JACOBIAN, _FAST_FKINE = "_reconkin_fast_jacobian", "_reconkin_fast_fkine"
_FAST_MEASURES = "_reconkin_fast_measures"


def _frames(machine: Machine) -> "tuple[np.ndarray | None, np.ndarray | None]":
    """``(base, tool)`` as 4×4 arrays, None for an absent or identity placement;
    computed once per machine object (kept in its ``__dict__``, as ``dh`` is)."""
    cached = machine.__dict__.get(_FRAMES_KEY)
    if cached is None:
        frames = _module("frames")
        out = []
        for placement in (machine.base, machine.tool):
            if placement is None or placement.is_identity:
                out.append(None)
            else:
                T = frames.placement_matrix(placement.xyz,
                                            placement.rpy_rad(machine.angle_unit))
                T.flags.writeable = False
                out.append(T)
        cached = machine.__dict__[_FRAMES_KEY] = tuple(out)
    return cached


def _place(machine: Machine, T: np.ndarray) -> np.ndarray:
    """``base · T · tool`` for ``T`` of shape ``(..., 4, 4)`` (``^0T_n``)."""
    base, tool = _frames(machine)
    if base is not None:
        T = base @ T
    if tool is not None:
        T = T @ tool
    return T


def _tool_point(machine: Machine, J0: np.ndarray, T0n: np.ndarray, frame: str
                ) -> tuple[np.ndarray, np.ndarray]:
    """The 6-row geometric Jacobian of the tool point from ``J0`` (of frame n's
    origin, frame 0 coordinates) and ``T0n`` (``^0T_n``), stacks allowed; returns
    ``(J, R_wt)``: J in the world frame (``frame="base"``) or the tool frame
    (``"end-effector"``), and the world rotation of the tool frame.

    ``J_world = diag(R_b, R_b) · [[I, −[r]×], [0, I]] · J0`` with ``r = ⁰Rₙ · p_tool``;
    ``J_tool = diag(R_wtᵀ, R_wtᵀ) · J_world``.
    """
    frames = _module("frames")
    base, tool = _frames(machine)
    R = T0n[..., :3, :3]
    if tool is not None:
        J0 = frames.move_jacobian(J0, R @ tool[:3, 3])
        R = R @ tool[:3, :3]                           # ⁰R_tool
    R_wt = R if base is None else base[:3, :3] @ R
    if frame == "base":
        J = J0 if base is None else frames.rotate_jacobian(J0, base[:3, :3])
    else:
        J = frames.rotate_jacobian(J0, R, transpose=True)
    return J, R_wt


# --- poses ------------------------------------------------------------------------

def fkine(machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pose of the tool in the world frame, ``base · ^0T_n · tool``, shape ``(4, 4)``.

    ``^0T_n`` is the product of the paper's eq. 1 (standard DH); ``base`` and
    ``tool`` are the machine's placements (identity when absent, so a machine
    without them gives ``^0T_n``).

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
        Joint variables (radians for R joints, length unit for T joints).

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("cnc-fig1b").fkine([0] * 6).shape
    (4, 4)
    """
    fast = machine.__dict__.get(_FAST_FKINE)
    if fast is not None:                      # the compiled kernel (no base or tool)
        T = fast(q)
        if T is not None:
            return T
    kernel = _module("kernels").auto_fkine(machine)
    T = (kernel.single(machine, q) if kernel is not None else
         _module("transforms").fkine_all(machine, machine.check_q(q))[-1])
    if machine.base is None and machine.tool is None:
        return T
    return _place(machine, T)


def fkine_all(machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Every frame ``^0T_i`` of the DH chain for i = 0..n, shape ``(n + 1, 4, 4)``;
    index 0 is identity. In frame 0's coordinates: the base and tool placements are
    not applied (see :func:`fkine` for the tool pose in the world).

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
    """
    return _module("transforms").fkine_all(machine, machine.check_q(q))


def fkine_batch(machine: Machine, Q: Sequence[Sequence[float]] | np.ndarray,
                backend: Backend = "auto", *, out: np.ndarray | None = None,
                dtype=np.float64) -> np.ndarray:
    """Tool poses ``base · ^0T_n · tool`` at N poses, shape ``(N, 4, 4)``, for ``Q``
    of shape ``(N, n)`` (as :func:`fkine` at each row).

    ``backend`` as for :func:`jacobian_batch` (see :mod:`reconkin.kernels`); the
    placements are applied to the kernel's result. ``out`` and ``dtype`` as for
    :func:`jacobian_batch`.
    """
    def compute(Qc, into):
        if machine.base is None and machine.tool is None:
            return _module("kernels").fkine_batch(machine, Qc, backend=backend, out=into)
        return _place(machine, _module("kernels").fkine_batch(machine, Qc, backend=backend))
    return _batched(machine, Q, compute, (4, 4), out, dtype)


#: Rows computed in float64 at a time when a batch is returned in float32.
_F32_CHUNK = 65536


def _batched(machine: Machine, Q, compute, tail: tuple, out, dtype) -> np.ndarray:
    """``compute(Q, into)`` (``into``: a float64 output it may write, or None) for a
    whole batch, into ``out`` and in ``dtype`` (float64, or float32: computed in
    float64 a chunk of :data:`_F32_CHUNK` rows at a time, then rounded)."""
    try:
        dtype = np.dtype(dtype)
    except TypeError:
        raise MachineError(f"dtype must be float64 or float32, got {dtype!r}") from None
    if dtype not in (np.float64, np.float32):
        raise MachineError(f"dtype must be float64 or float32, got {dtype}")
    if dtype == np.float64 and out is None:
        return compute(Q, None)
    if out is None:                            # float32: an idle kept memory freed first
        _module("outputs").expect()
    Qa = _module("poses").check_batch(machine, Q, out_per_row=0)
    shape = (len(Qa), *tail)
    if out is not None:
        _module("poses").check_out(out, shape, dtype, Q=Qa)
    if dtype == np.float64:
        r = compute(Qa, out)
        if r is not out:
            out[...] = r
        return out
    if out is None:
        out = np.empty(shape, dtype=np.float32)
    for start in range(0, len(Qa), _F32_CHUNK):
        out[start:start + _F32_CHUNK] = compute(Qa[start:start + _F32_CHUNK], None)
    return out


# --- Jacobians --------------------------------------------------------------------

def jacobian(machine: Machine, q: Sequence[float] | np.ndarray, method: Method = "vector",
             frame: Frame = "base", backend: Backend = "auto", task: str = "pose"
             ) -> np.ndarray:
    """Geometric Jacobian of the tool point at ``q``, shape ``(6, n)``, rows ``(v, ω)``
    (fewer rows for ``task``).

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
        Joint variables (radians for R joints, length unit for T joints).
    method : {"vector", "newton-euler"}
        ``"vector"``: vector cross products in the base frame (paper eq. 14–17).
        ``"newton-euler"``: recursive velocity propagation through the link
        frames (paper eq. 8–11; a translational joint adds no angular velocity).
    frame : {"base", "end-effector"}
        Coordinates of the result: the world frame (the ``[base]`` table's frame;
        frame 0 when there is none) or the tool frame (frame n when there is no
        ``[tool]``); ``J_ee = diag(R_wtᵀ, R_wtᵀ) · J_base`` with R_wt the tool
        frame's world rotation (paper eq. 21 when there are no placements). An
        integer k (0..n): the Jacobian of frame n's origin in DH frame k (Khalil and
        Renaud's intermediate frame, computed in frame k directly; its determinant is
        det J; fewest operations near the middle of the chain), for a machine without
        ``[base]``/``[tool]`` and without ``task``.
    backend : {"auto", "reference", "numpy", "c"}
        ``"auto"``: the machine's compiled kernel once it is built (in the
        background, after some work with the reference; a later process loads it
        from disk at its first call), the reference until then: no call waits for a
        compiler.
        ``"c"`` builds it now if needed (once, cached on disk) and uses it; see
        :mod:`reconkin.kernels` for the policy and the backends. The kernel gives
        the Jacobian of frame n's origin; the placements are applied to it.
    task : {"pose", "position", "tool-axis"}
        The rows (:mod:`reconkin.tasks`): ``"pose"`` all 6; ``"position"`` the 3
        linear rows; ``"tool-axis"`` 5 rows, the linear ones and the motion of the
        tool axis without the spin about it: ``(ωx, ωy)`` of the tool frame for
        ``frame="end-effector"``, ``(x_t·ż_t, y_t·ż_t)`` for ``frame="base"``.

    Returns
    -------
    ndarray, shape (rows, n)
        Linear velocity of the tool point (``base · ^0T_n · tool`` 's origin), then
        angular velocity, per unit joint rate. This is the geometric Jacobian, not a
        velocity twist: ``J_world = diag(R_b, R_b) · [[I, −[r]×], [0, I]] · J_0``
        with ``r = ⁰Rₙ · p_tool`` and J_0 that of frame n's origin (eq. 14–17).

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("pa10-6c").jacobian([0.1] * 6).shape
    (6, 6)
    """
    if backend == "auto" and method == "vector" and frame == "base" and task == "pose":
        fast = machine.__dict__.get(_FAST_JACOBIAN)
        if fast is not None:                  # the compiled kernel (no base or tool)
            J = fast(q)
            if J is not None:
                return J
    if task == "pose" and machine.base is None and machine.tool is None:
        return _module("kernels").jacobian(machine, q, method=method, frame=frame,
                                           backend=backend)
    return _task_jacobian(machine, q, method, frame, backend, task, batch=False)


def _task_jacobian(machine: Machine, q, method: str, frame: str, backend: str, task: str,
                   batch: bool) -> np.ndarray:
    """The task Jacobian of one pose (``batch=False``) or of a batch: the kernel's
    Jacobian of frame n's origin, then the placements (:func:`_tool_point`), then the
    rows (:func:`reconkin.tasks.select_rows`)."""
    tasks = _module("tasks")
    task = tasks.check_task(task)
    if check_frame(frame, machine.n) not in ("base", "end-effector"):
        raise MachineError(f"frame={frame}: the Jacobian in a DH frame k is that of "
                           f"frame {machine.n}'s origin, rows (v, ω): it takes no task "
                           f"and no [base] or [tool] frame (use 'base' or "
                           f"'end-effector')")
    kernels = _module("kernels")
    if not machine.has_frames and (task != "tool-axis" or frame == "end-effector"):
        if batch:
            J = kernels.jacobian_batch(machine, q, method=method, frame=frame,
                                       backend=backend)
        else:
            J = kernels.jacobian(machine, q, method=method, frame=frame, backend=backend)
        return tasks.select_rows(J, task, frame)
    if batch:
        J0 = kernels.jacobian_batch(machine, q, method=method, frame="base",
                                    backend=backend)
        T0n = kernels.fkine_batch(machine, q, backend=backend)
    else:
        J0 = kernels.jacobian(machine, q, method=method, frame="base", backend=backend)
        T0n = _module("transforms").fkine_all(machine, machine.check_q(q))[-1]
    J, R_wt = _tool_point(machine, J0, T0n, frame)
    return tasks.select_rows(J, task, frame, R_wt)


def jacobian_batch(machine: Machine, Q: Sequence[Sequence[float]] | np.ndarray,
                   method: Method = "vector", frame: Frame = "base",
                   backend: Backend = "auto", task: str = "pose", *,
                   out: np.ndarray | None = None, dtype=np.float64) -> np.ndarray:
    """Geometric Jacobians of the tool point at N poses, shape ``(N, 6, n)`` (fewer
    rows for ``task``), rows ``(v, ω)``.

    ``Q`` has shape ``(N, n)``; ``method``, ``frame`` and ``task`` as for
    :func:`jacobian` (each row equals the single call). ``backend``: ``"auto"`` (the
    compiled kernels when a C compiler is found, see :mod:`reconkin.kernels`),
    ``"c"``, ``"numpy"`` or ``"reference"``; the placements are applied to the
    kernel's result with vectorised NumPy.

    ``out``: an array to write the result into (and return): C-contiguous, writeable,
    of the result's shape and of ``dtype``; without placements and in float64 the
    kernel writes it directly, so repeated sweeps allocate nothing. Without ``out``,
    a result of 8 MB and more reuses the memory of a freed one of the same size
    (:mod:`reconkin.outputs`). ``dtype``:
    ``numpy.float64`` (default) or ``numpy.float32`` (half the memory; computed in
    float64 and rounded once, a chunk of rows at a time).

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> J = m.jacobian_batch(np.zeros((4, 6)), dtype=np.float32)
    >>> J.dtype, J.shape
    (dtype('float32'), (4, 6, 6))
    """
    def compute(Qc, into):
        if task == "pose" and machine.base is None and machine.tool is None:
            return _module("kernels").jacobian_batch(machine, Qc, method=method,
                                                     frame=frame, backend=backend,
                                                     out=into)
        return _task_jacobian(machine, Qc, method, frame, backend, task, batch=True)
    if out is None and (dtype is np.float64 or dtype == "float64"):
        return compute(Q, None)                    # the common case, no checks twice
    tasks = _module("tasks")
    return _batched(machine, Q, compute, (tasks.task_rows(tasks.check_task(task)),
                                          machine.n), out, dtype)


def _tool_pose_jacobian(machine: Machine, Q: np.ndarray, task: str, backend: str
                        ) -> tuple[np.ndarray, np.ndarray]:
    """``(T, J)`` at N poses for inverse kinematics: the tool poses in the world
    (``base · ^0T_n · tool``, ``(N, 4, 4)``) and the task Jacobians of the tool point
    (world frame, ``(N, rows, n)``), from one fkine and one Jacobian batch kernel
    call (``^0T_n`` serves both)."""
    kernels = _module("kernels")
    T0n = kernels.fkine_batch(machine, Q, backend=backend)
    J0 = kernels.jacobian_batch(machine, Q, backend=backend)
    T = _place(machine, T0n) if machine.has_frames else T0n
    if task == "pose" and not machine.has_frames:
        return T, J0
    J, R_wt = _tool_point(machine, J0, T0n, "base")
    return T, _module("tasks").select_rows(J, task, "base", R_wt)


# --- singularity measures -----------------------------------------------------------

def _measure(name: str, machine: Machine, q, length, task):
    """The measure ``name`` of :mod:`reconkin.singularity.measures` (its one home)."""
    return getattr(_module("singularity.measures"), name)(machine, q, length=length,
                                                         task=task)

def manipulability(machine: Machine, q, *, length: float | None = None,
                   task: str | None = None):
    """Yoshikawa manipulability of the scaled Jacobian at ``q`` (``(n,)`` -> float,
    ``(N, n)`` -> ``(N,)``); ``length`` is the characteristic length L.

    One pose uses the numeric Jacobian, a batch the batch kernels. See
    :func:`reconkin.singularity.measures.manipulability`. ``task`` (``"pose"``,
    ``"position"``, ``"tool-axis"``, :mod:`reconkin.tasks`) takes the task's rows of
    the tool point's Jacobian (world frame, linear rows / L) first; a machine with a
    base or tool is measured at its tool point even without ``task`` (as
    ``"pose"``), one without them at the origin of frame n.

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("pa10-6c").manipulability([0.3, 0.5, 0.0, 0.2, 0.7, 0.1])
    0.0
    """
    if task is None and length is None:
        fast = machine.__dict__.get(_FAST_MEASURES)
        if fast is None:
            fast = _fast_measures(machine)
        if fast:                           # the compiled kernel, one pose
            w = fast[0].manip(q, fast[1])
            if w is not None:
                return w
    return _measure("manipulability", machine, q, length, task)


def _fast_measures(machine: Machine):
    """``(extension, L, rtol)``: the compiled extension with the one-pose measures
    (``manip``, ``cond``) once the machine's compiled kernels are loaded (kept in its
    ``__dict__``), the characteristic length and the singular threshold of the
    condition number; else None, after counting the call
    towards their build (:mod:`reconkin.kernels`). Never for a machine with a base or
    tool (measured at the tool point: the checked path)."""
    if machine.has_frames:
        machine.__dict__[_FAST_MEASURES] = ()
        return None
    kernels = _module("kernels")
    if kernels._auto_kernel(machine, "vector", "base") is None:
        return None
    lib = _module("native").loaded(machine)
    if lib is None or lib.extension is None:
        return None
    measures = _module("singularity.measures")
    L = float(measures.characteristic_length(machine))
    fast = machine.__dict__[_FAST_MEASURES] = (lib.extension, L, measures.SINGULAR_RTOL)
    return fast


def condition_number(machine: Machine, q, *, length: float | None = None,
                     task: str | None = None):
    """``σ_max/σ_min`` of the scaled (task) Jacobian (``inf`` when singular:
    σ_min ≤ 1e-15 σ_max). ``task`` as for :func:`manipulability`; one pose uses the
    compiled kernel when it is built (singular values by Jacobi rotations in C).
    See :func:`reconkin.singularity.measures.condition_number`.

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("cnc-fig1b").condition_number([0, 0, 0, 0, 0, 0])
    inf
    """
    if task is None and length is None:
        fast = machine.__dict__.get(_FAST_MEASURES)
        if fast is None:
            fast = _fast_measures(machine)
        if fast:                           # the compiled kernel, one pose
            k = fast[0].cond(q, fast[1], fast[2])
            if k is not None:
                return k
    return _measure("condition_number", machine, q, length, task)


def sigma_min(machine: Machine, q, *, length: float | None = None,
              task: str | None = None):
    """Smallest singular value of the scaled (task) Jacobian; ``task`` as for
    :func:`manipulability`. See :func:`reconkin.singularity.measures.sigma_min`."""
    return _measure("sigma_min", machine, q, length, task)


def singular_values(machine: Machine, q, *, length: float | None = None,
                    task: str | None = None) -> np.ndarray:
    """Singular values of the scaled (task) Jacobian, descending; ``task`` as for
    :func:`manipulability`. See :func:`reconkin.singularity.measures.singular_values`."""
    return _measure("singular_values", machine, q, length, task)


# --- symbolic ----------------------------------------------------------------------

def symbolic_fkine(machine: Machine, geometry: Geometry = "numeric") -> "list[sympy.Matrix]":
    """Every ``^0T_i`` (i = 0..n) as SymPy 4×4 matrices in the symbols q1..qn.

    See :func:`reconkin.transforms.symbolic_frames` for ``geometry``.
    """
    return _module("transforms").symbolic_frames(machine, geometry=geometry)


def symbolic_jacobian(machine: Machine, method: Method = "vector", frame: Frame = "base",
                      geometry: Geometry = "numeric") -> "sympy.Matrix":
    """The Jacobian as a SymPy ``(6, n)`` Matrix in q1..qn.

    Parameters
    ----------
    machine : Machine
    method, frame
        As for :func:`jacobian`.
    geometry : {"numeric", "symbolic"}
        ``"numeric"``: the table's values, exact (degrees become rational
        multiples of π). ``"symbolic"``: θ, d, a of every row and the twist's
        sine and cosine (``Ks_i``, ``Kc_i``, paper eq. 4–5) become symbols too.

    Examples
    --------
    >>> import reconkin
    >>> J = reconkin.load("cnc-fig1b").symbolic_jacobian()
    >>> J[:, 0].T
    Matrix([[0, 0, 1, 0, 0, 0]])
    """
    return _module("jacobian").symbolic_jacobian(machine, method=method, frame=frame,
                                                 geometry=geometry)


# --- inverse kinematics ------------------------------------------------------------

def ikine(machine: Machine, T, q0=None, task: str = "pose", **options):
    """Joint values that bring the tool to the pose ``T`` (4×4, world frame):
    :func:`reconkin.ik.ikine` (damped least squares; ``task`` ``"pose"``,
    ``"position"`` or ``"tool-axis"``; options ``tol_position``, ``tol_angle``,
    ``max_iterations``, ``restarts``, ``seed``, ``seeds``, ``wrap``). Returns an
    :class:`~reconkin.ik.IKSolution` (``q``, ``success``, ``iterations``,
    ``residual``, ``reason``).

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("five-axis-head-head")
    >>> T = m.fkine([100, -50, -200, 0.5, 0.3])
    >>> sol = m.ikine(T, task="tool-axis")
    >>> F = m.fkine(sol.q)
    >>> bool(sol.success), bool(np.allclose(F[:3, 3], T[:3, 3], atol=1e-3))
    (True, True)
    """
    return _module("ik").ikine(machine, T, q0=q0, task=task, **options)


def ikine_batch(machine: Machine, Ts, q0=None, task: str = "pose", **options):
    """:meth:`ikine` for N targets ``(N, 4, 4)`` at once: :func:`reconkin.ik.ikine_batch`
    (vectorised; ``backend="auto"`` uses the compiled batch kernels when a C compiler
    is found). Returns an :class:`~reconkin.ik.IKBatch` of arrays.

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> Q = np.array([[0.3, 0.5, 1.0, 0.2, 0.7, 0.1], [0.1, 0.4, 1.2, -0.3, 0.6, 0.2]])
    >>> r = m.ikine_batch(m.fkine_batch(Q), backend="numpy")
    >>> r.success.tolist(), bool(np.allclose(m.fkine_batch(r.q), m.fkine_batch(Q), atol=1e-4))
    ([True, True], True)
    """
    return _module("ik").ikine_batch(machine, Ts, q0=q0, task=task, **options)


# --- pictures -------------------------------------------------------------------------

def plot(machine: Machine, q, ax=None, **options):
    """Draw the machine in 3D at ``q`` (matplotlib): :func:`reconkin.drawing.draw`
    (links, R joints as cylinders and T joints as boxes along their axes, the base
    and tool frames, equal axis scales). Returns the 3D axes.

    Examples
    --------
    >>> import reconkin
    >>> ax = reconkin.load("pa10-6c").plot([0, 0.5, 1.0, 0, 0.6, 0])
    >>> ax.name
    '3d'
    """
    return _module("drawing").draw(machine, q, ax=ax, **options)


# --- conventions ----------------------------------------------------------------------

def to_convention(machine: Machine, convention: str) -> Machine:
    """The same machine described in the standard or the modified DH convention:
    :func:`reconkin.convention.to_convention` (the same tool pose and Jacobians).

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("puma560").to_convention("modified").convention
    'modified'
    """
    return _module("convention").to_convention(machine, convention)


#: The functions above that are methods of :class:`~reconkin.model.Machine`.
METHOD_NAMES = ("fkine", "fkine_all", "fkine_batch", "jacobian", "jacobian_batch",
                "manipulability", "condition_number", "sigma_min", "singular_values",
                "symbolic_fkine", "symbolic_jacobian", "ikine", "ikine_batch", "plot",
                "to_convention", "to_urdf", "to_rtb", "to_pinocchio")


# --- interchange -----------------------------------------------------------------------

def to_urdf(machine: Machine) -> str:
    """The machine as URDF text, in SI units: :func:`reconkin.interop.urdf.to_urdf`."""
    return _module("interop.urdf").to_urdf(machine)


def to_rtb(machine: Machine):
    """A Robotics Toolbox ``DHRobot`` of the machine (the ``rtb`` extra):
    :func:`reconkin.interop.rtb.to_rtb`."""
    return _module("interop.rtb").to_rtb(machine)


def to_pinocchio(machine: Machine):
    """A Pinocchio model of the machine and the frame id of its tool (the ``pinocchio``
    extra): :func:`reconkin.interop.pinocchio.to_pinocchio`."""
    return _module("interop.pinocchio").to_pinocchio(machine)


def _attach() -> None:
    """Make each function of :data:`METHOD_NAMES` a method of Machine."""
    for name in METHOD_NAMES:
        function = globals()[name]
        function.__qualname__ = f"Machine.{name}"
        setattr(Machine, name, function)


_attach()
