"""A machine and its methods: the library's algorithms, one call each.

:class:`Machine` is the data of :class:`~reconkin.model.MachineModel` (a frozen
value: ``==``, ``hash``, :mod:`pickle` and :mod:`copy` work before and after any
call) with the algorithms of the modules below as its methods. What a method makes
from a machine and keeps (placements, compiled kernels, the inverse kinematics
context) lives in the machine's compiled state (:func:`reconkin.compiled`), never in
the machine. One pose's numbers (``fkine``, ``jacobian``, the measures) never import
SymPy; the symbolic methods and generated NumPy kernels do.

Examples
--------
>>> import pickle, reconkin
>>> m = reconkin.load("pa10-6c")
>>> m.fkine([0, 0, 0, 0, 0, 0])[:3, 3].round(6)
array([   0.,    0., 1317.])
>>> pickle.loads(pickle.dumps(m)) == m
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from . import kernels, tasks, transforms
from .compiled_state import _STATE, compiled   # _STATE: the identity fast path
from .errors import MachineError
from .model import Joint, MachineModel, ModifiedTable, Placement
from .options import Backend, Frame, Geometry, Method
from .poses import batched
from .singularity import measures
from .toolpoint import place, task_jacobian

if TYPE_CHECKING:  # pragma: no cover
    import sympy

    from .ik import IKBatch, IKSolution, IKSolutions, IKSolutionsBatch

__all__ = ["Machine", "METHOD_NAMES"]

#: The public methods of :class:`Machine` beyond its data.
METHOD_NAMES = ("fkine", "fkine_all", "fkine_batch", "jacobian", "jacobian_batch",
                "manipulability", "condition_number", "sigma_min", "singular_values",
                "symbolic_fkine", "symbolic_jacobian", "ikine", "ikine_batch", "ikine_all",
                "ikine_all_batch", "plot",
                "to_convention", "to_urdf", "to_rtb", "to_pinocchio")


@dataclass(frozen=True, repr=False)
class Machine(MachineModel):
    """A serial machine: a named chain of :class:`~reconkin.model.Joint` rows of a
    standard DH table, with its base and tool placements, and its kinematics.

    Parameters
    ----------
    name, joints, source, length_unit, angle_unit, base, tool, modified
        As for :class:`~reconkin.model.MachineModel` (the data and its checks).

    Notes
    -----
    Conventions shared by every method: the Jacobian is the geometric Jacobian of
    the tool point (the origin of the last frame when there is no tool), rows
    ``(v, ω)``, columns the joints; a joint's column is ``[z × (p − p_{i−1}); z]``
    for R and ``[z; 0]`` for T, in the world frame (``base · ⁰T_i``). The pose is
    ``base · ⁰Tₙ · tool``; see :mod:`reconkin.frames`. Joint values are radians for
    R joints and the length unit for T joints.

    Examples
    --------
    >>> import copy, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> m.n, m.types
    (6, 'RRRRRR')
    >>> sol = m.ikine(m.fkine([0.1] * 6))
    >>> copy.deepcopy(m) == m, hash(copy.deepcopy(m)) == hash(m)
    (True, True)
    """

    @classmethod
    def from_modified(cls, name: str, rows: Sequence[Joint], *, source: str = "",
                      length_unit: str = "", angle_unit: str = "rad",
                      base: "Placement | None" = None, tool: "Placement | None" = None
                      ) -> "Machine":
        """The machine of a modified DH table (rows as written: see
        :class:`~reconkin.model.ModifiedTable`), with its exact standard equivalent
        (:func:`reconkin.convention.standard_equivalent`) as its ``joints`` and
        ``base`` (the tool is unchanged).

        Raises
        ------
        MachineError
            As :class:`~reconkin.model.MachineModel` for bad values; no rows.

        Examples
        --------
        >>> from reconkin import Joint, Machine
        >>> m = Machine.from_modified("arm", [Joint("R", a=100, alpha=90, angle_unit="deg")],
        ...                           angle_unit="deg", length_unit="mm")
        >>> m.convention, m.base.xyz
        ('modified', (100, 0, 0))
        """
        from .convention import standard_equivalent
        rows = tuple(rows)
        if not rows:
            raise MachineError(f"machine {name!r} has no joints")
        joints, std_base = standard_equivalent(rows, base, angle_unit)
        return cls(name=name, joints=joints, source=source, length_unit=length_unit,
                   angle_unit=angle_unit, base=std_base, tool=tool,
                   modified=ModifiedTable(rows, base))

    # --- poses --------------------------------------------------------------------

    def fkine(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pose of the tool in the world frame, ``base · ^0T_n · tool``, shape ``(4, 4)``.

        ``^0T_n`` is the product of the paper's eq. 1 (standard DH); ``base`` and
        ``tool`` are the machine's placements (identity when absent, so a machine
        without them gives ``^0T_n``).

        Parameters
        ----------
        q : array_like, shape (n,)
            Joint variables (radians for R joints, length unit for T joints).

        Examples
        --------
        >>> import reconkin
        >>> reconkin.load("cnc-fig1b").fkine([0] * 6).shape
        (4, 4)
        """
        try:                                  # the identity fast path of compiled()
            fast = _STATE[id(self)].fast_fkine
        except KeyError:
            fast = compiled(self).fast_fkine
        if fast is not None:                  # the compiled kernel (no base or tool)
            T = fast(q)
            if T is not None:
                return T
        kernel = kernels.auto_fkine(self)
        T = (kernel.single(self, q) if kernel is not None else
             transforms.fkine_all(self, self.check_q(q))[-1])
        if self.base is None and self.tool is None:
            return T
        return place(self, T)

    def fkine_all(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Every frame ``^0T_i`` of the DH chain for i = 0..n, shape ``(n + 1, 4, 4)``;
        index 0 is identity. In frame 0's coordinates: the base and tool placements
        are not applied (see :meth:`fkine` for the tool pose in the world).

        Parameters
        ----------
        q : array_like, shape (n,)
        """
        return transforms.fkine_all(self, self.check_q(q))

    def fkine_batch(self, Q: Sequence[Sequence[float]] | np.ndarray,
                    backend: Backend = "auto", *, out: np.ndarray | None = None,
                    dtype=np.float64) -> np.ndarray:
        """Tool poses ``base · ^0T_n · tool`` at N poses, shape ``(N, 4, 4)``, for
        ``Q`` of shape ``(N, n)`` (as :meth:`fkine` at each row).

        ``backend`` as for :meth:`jacobian_batch` (see :mod:`reconkin.kernels`); the
        placements are applied to the kernel's result. ``out`` and ``dtype`` as for
        :meth:`jacobian_batch`.
        """
        def compute(Qc, into):
            if self.base is None and self.tool is None:
                return kernels.fkine_batch(self, Qc, backend=backend, out=into)
            return place(self, kernels.fkine_batch(self, Qc, backend=backend))
        return batched(self, Q, compute, (4, 4), out, dtype)

    # --- Jacobians ----------------------------------------------------------------

    def jacobian(self, q: Sequence[float] | np.ndarray, method: Method = "vector",
                 frame: Frame = "base", backend: Backend = "auto", task: str = "pose"
                 ) -> np.ndarray:
        """Geometric Jacobian of the tool point at ``q``, shape ``(6, n)``, rows
        ``(v, ω)`` (fewer rows for ``task``).

        Parameters
        ----------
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
            integer k (0..n): the Jacobian of frame n's origin in DH frame k (Khalil
            and Renaud's intermediate frame, computed in frame k directly; its
            determinant is det J; fewest operations near the middle of the chain),
            for a machine without ``[base]``/``[tool]`` and without ``task``.
        backend : {"auto", "reference", "numpy", "c"}
            ``"auto"``: the machine's compiled kernel when it is on disk (loaded at
            the first call) or once it is built (in the background, after some work
            with the reference): no call waits for a compiler. ``"c"`` builds it now
            if needed (once, cached on disk) and uses it; see :mod:`reconkin.kernels`
            for the policy and the backends. The kernel gives the Jacobian of frame
            n's origin; the placements are applied to it.
        task : {"pose", "position", "tool-axis"}
            The rows (:mod:`reconkin.tasks`): ``"pose"`` all 6; ``"position"`` the 3
            linear rows; ``"tool-axis"`` 5 rows, the linear ones and the motion of
            the tool axis without the spin about it: ``(ωx, ωy)`` of the tool frame
            for ``frame="end-effector"``, ``(x_t·ż_t, y_t·ż_t)`` for ``frame="base"``.

        Returns
        -------
        ndarray, shape (rows, n)
            Linear velocity of the tool point (``base · ^0T_n · tool`` 's origin),
            then angular velocity, per unit joint rate. This is the geometric
            Jacobian, not a velocity twist: ``J_world = diag(R_b, R_b) · [[I, −[r]×],
            [0, I]] · J_0`` with ``r = ⁰Rₙ · p_tool`` and J_0 that of frame n's
            origin (eq. 14–17).

        Examples
        --------
        >>> import reconkin
        >>> reconkin.load("pa10-6c").jacobian([0.1] * 6).shape
        (6, 6)
        """
        if backend == "auto" and method == "vector" and frame == "base" and task == "pose":
            try:                              # the identity fast path of compiled()
                fast = _STATE[id(self)].fast_jacobian
            except KeyError:
                fast = compiled(self).fast_jacobian
            if fast is not None:              # the compiled kernel (no base or tool)
                J = fast(q)
                if J is not None:
                    return J
        if task == "pose" and self.base is None and self.tool is None:
            return kernels.jacobian(self, q, method=method, frame=frame, backend=backend)
        return task_jacobian(self, q, method, frame, backend, task, batch=False)

    def jacobian_batch(self, Q: Sequence[Sequence[float]] | np.ndarray,
                       method: Method = "vector", frame: Frame = "base",
                       backend: Backend = "auto", task: str = "pose", *,
                       out: np.ndarray | None = None, dtype=np.float64) -> np.ndarray:
        """Geometric Jacobians of the tool point at N poses, shape ``(N, 6, n)``
        (fewer rows for ``task``), rows ``(v, ω)``.

        ``Q`` has shape ``(N, n)``; ``method``, ``frame`` and ``task`` as for
        :meth:`jacobian` (each row equals the single call). ``backend``: ``"auto"``
        (the compiled kernels when a C compiler is found, the array reference
        otherwise; see :mod:`reconkin.kernels`), ``"c"``, ``"numpy"`` or
        ``"reference"``; the placements are applied to the kernel's result with
        vectorised NumPy.

        ``out``: an array to write the result into (and return): C-contiguous,
        writeable, of the result's shape and of ``dtype``; without placements and in
        float64 the kernel writes it directly, so repeated sweeps allocate nothing.
        Without ``out``, a result of 8 MB and more reuses the memory of a freed one
        of the same size (:mod:`reconkin.support.outputs`). ``dtype``: ``numpy.float64``
        (default) or ``numpy.float32`` (half the memory; computed in float64 and
        rounded once, a chunk of rows at a time).

        Examples
        --------
        >>> import numpy as np, reconkin
        >>> m = reconkin.load("pa10-6c")
        >>> J = m.jacobian_batch(np.zeros((4, 6)), dtype=np.float32)
        >>> J.dtype, J.shape
        (dtype('float32'), (4, 6, 6))
        """
        def compute(Qc, into):
            if task == "pose" and self.base is None and self.tool is None:
                return kernels.jacobian_batch(self, Qc, method=method, frame=frame,
                                              backend=backend, out=into)
            return task_jacobian(self, Qc, method, frame, backend, task, batch=True)
        if out is None and (dtype is np.float64 or dtype == "float64"):
            return compute(Q, None)                # the common case, no checks twice
        return batched(self, Q, compute, (tasks.task_rows(tasks.check_task(task)),
                                          self.n), out, dtype)

    # --- singularity measures -------------------------------------------------------

    def manipulability(self, q, *, length: float | None = None, task: str | None = None):
        """Yoshikawa manipulability of the scaled Jacobian at ``q`` (``(n,)`` ->
        float, ``(N, n)`` -> ``(N,)``); ``length`` is the characteristic length L.

        One pose uses the numeric Jacobian, a batch the batch kernels. See
        :func:`reconkin.singularity.measures.manipulability`. ``task`` (``"pose"``,
        ``"position"``, ``"tool-axis"``, :mod:`reconkin.tasks`) takes the task's rows
        of the tool point's Jacobian (world frame, linear rows / L) first; a machine
        with a base or tool is measured at its tool point even without ``task`` (as
        ``"pose"``), one without them at the origin of frame n.

        Examples
        --------
        >>> import reconkin
        >>> reconkin.load("pa10-6c").manipulability([0.3, 0.5, 0.0, 0.2, 0.7, 0.1])
        0.0
        """
        if task is None and length is None:
            fast = self._fast_measures()
            if fast:                           # the compiled kernel, one pose
                w = fast[0].manip(q, fast[1])
                if w is not None:
                    return w
        return measures.manipulability(self, q, length=length, task=task)

    def condition_number(self, q, *, length: float | None = None,
                         task: str | None = None):
        """``σ_max/σ_min`` of the scaled (task) Jacobian (``inf`` when singular:
        σ_min ≤ 1e-15 σ_max). ``task`` as for :meth:`manipulability`; one pose uses
        the compiled kernel when it is built (singular values by Jacobi rotations in
        C). See :func:`reconkin.singularity.measures.condition_number`.

        Examples
        --------
        >>> import reconkin
        >>> reconkin.load("cnc-fig1b").condition_number([0, 0, 0, 0, 0, 0])
        inf
        """
        if task is None and length is None:
            fast = self._fast_measures()
            if fast:                           # the compiled kernel, one pose
                k = fast[0].cond(q, fast[1], fast[2])
                if k is not None:
                    return k
        return measures.condition_number(self, q, length=length, task=task)

    def _fast_measures(self) -> "tuple | None":
        """:func:`reconkin.singularity.measures.fast_measures`, found by identity
        first (the fast path of :func:`reconkin.compiled`)."""
        try:
            fast = _STATE[id(self)].fast_measures
        except KeyError:
            fast = None
        return fast if fast is not None else measures.fast_measures(self)

    def sigma_min(self, q, *, length: float | None = None, task: str | None = None):
        """Smallest singular value of the scaled (task) Jacobian; ``task`` as for
        :meth:`manipulability`. See :func:`reconkin.singularity.measures.sigma_min`."""
        return measures.sigma_min(self, q, length=length, task=task)

    def singular_values(self, q, *, length: float | None = None,
                        task: str | None = None) -> np.ndarray:
        """Singular values of the scaled (task) Jacobian, descending; ``task`` as for
        :meth:`manipulability`. See
        :func:`reconkin.singularity.measures.singular_values`."""
        return measures.singular_values(self, q, length=length, task=task)

    # --- symbolic -------------------------------------------------------------------

    def symbolic_fkine(self, geometry: Geometry = "numeric") -> "list[sympy.Matrix]":
        """Every ``^0T_i`` (i = 0..n) as SymPy 4×4 matrices in the symbols q1..qn.

        See :func:`reconkin.transforms.symbolic_frames` for ``geometry``.
        """
        return transforms.symbolic_frames(self, geometry=geometry)

    def symbolic_jacobian(self, method: Method = "vector", frame: Frame = "base",
                          geometry: Geometry = "numeric") -> "sympy.Matrix":
        """The Jacobian as a SymPy ``(6, n)`` Matrix in q1..qn.

        Parameters
        ----------
        method, frame
            As for :meth:`jacobian`.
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
        from .jacobian import symbolic_jacobian
        return symbolic_jacobian(self, method=method, frame=frame, geometry=geometry)

    # --- inverse kinematics ---------------------------------------------------------

    def ikine(self, T, q0=None, task: str = "pose", **options) -> "IKSolution":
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
        from .ik import ikine
        return ikine(self, T, q0=q0, task=task, **options)

    def ikine_batch(self, Ts, q0=None, task: str = "pose", **options) -> "IKBatch":
        """:meth:`ikine` for N targets ``(N, 4, 4)`` at once:
        :func:`reconkin.ik.ikine_batch` (vectorised; ``backend="auto"`` uses the
        compiled batch kernels when a C compiler is found). Returns an
        :class:`~reconkin.ik.IKBatch` of arrays.

        Examples
        --------
        >>> import numpy as np, reconkin
        >>> m = reconkin.load("pa10-6c")
        >>> Q = np.array([[0.3, 0.5, 1.0, 0.2, 0.7, 0.1], [0.1, 0.4, 1.2, -0.3, 0.6, 0.2]])
        >>> r = m.ikine_batch(m.fkine_batch(Q), backend="numpy")
        >>> r.success.tolist(), bool(np.allclose(m.fkine_batch(r.q), m.fkine_batch(Q), atol=1e-4))
        ([True, True], True)
        """
        from .ik import ikine_batch
        return ikine_batch(self, Ts, q0=q0, task=task, **options)

    def ikine_all(self, T, task: str = "pose", *, within_limits: bool = True,
                  **options) -> "IKSolutions":
        """Every solution found of ``T`` (4×4): :func:`reconkin.ik.ikine_all`.

        Examples
        --------
        >>> import reconkin; m = reconkin.load("pa10-6c")
        >>> sols = m.ikine_all(m.fkine([0.3, 0.5, 1.0, 0.2, 0.7, 0.1]))
        >>> len(sols.q), sols.method, sorted(sols.branch)[:3]
        (8, 'closed-form', ['LDF', 'LDN', 'LUF'])
        """
        from .ik import ikine_all
        return ikine_all(self, T, task, within_limits=within_limits, **options)

    def ikine_all_batch(self, Ts, task: str = "pose", *, within_limits: bool = True,
                        **options) -> "IKSolutionsBatch":
        """:meth:`ikine_all` of N targets: :func:`reconkin.ik.ikine_all_batch`.

        Examples
        --------
        >>> import reconkin; m = reconkin.load("cnc-fig1b")
        >>> m.ikine_all_batch(m.fkine_batch([[1, 2, 3, 0.1, 0.2, 0.3]] * 2)).count.tolist()
        [2, 2]
        """
        from .ik import ikine_all_batch
        return ikine_all_batch(self, Ts, task, within_limits=within_limits, **options)

    # --- pictures -------------------------------------------------------------------

    def plot(self, q, ax=None, **options):
        """Draw the machine in 3D at ``q`` (matplotlib): :func:`reconkin.pictures.drawing.draw`
        (links, R joints as cylinders and T joints as boxes along their axes, the
        base and tool frames, equal axis scales). Returns the 3D axes.

        Examples
        --------
        >>> import reconkin
        >>> ax = reconkin.load("pa10-6c").plot([0, 0.5, 1.0, 0, 0.6, 0])
        >>> ax.name
        '3d'
        """
        from .pictures.drawing import draw
        return draw(self, q, ax=ax, **options)

    # --- conventions and interchange ------------------------------------------------

    def to_convention(self, convention: str) -> "Machine":
        """The same machine described in the standard or the modified DH convention:
        :func:`reconkin.convention.to_convention` (the same tool pose and Jacobians).

        Examples
        --------
        >>> import reconkin
        >>> reconkin.load("puma560").to_convention("modified").convention
        'modified'
        """
        from .convention import to_convention
        return to_convention(self, convention)

    def to_urdf(self) -> str:
        """The machine as URDF text, in SI units: :func:`reconkin.interop.to_urdf`."""
        from .interop.urdf_write import to_urdf
        return to_urdf(self)

    def to_rtb(self):
        """A Robotics Toolbox ``DHRobot`` of the machine (the ``rtb`` extra):
        :func:`reconkin.interop.rtb.to_rtb`."""
        from .interop.rtb import to_rtb
        return to_rtb(self)

    def to_pinocchio(self):
        """A Pinocchio model of the machine and the frame id of its tool (the
        ``pinocchio`` extra): :func:`reconkin.interop.pinocchio.to_pinocchio`."""
        from .interop.pinocchio import to_pinocchio
        return to_pinocchio(self)

