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
from .options import Backend, Frame, Geometry, Method

if TYPE_CHECKING:  # pragma: no cover
    import sympy

__all__ = ["fkine", "fkine_all", "jacobian", "jacobian_batch", "fkine_batch",
           "manipulability", "condition_number", "sigma_min", "singular_values",
           "symbolic_fkine", "symbolic_jacobian", "METHOD_NAMES"]

_MODULES: dict[str, ModuleType] = {}


def _module(name: str) -> ModuleType:
    """The submodule ``reconkin.<name>``, imported on first use and then kept (a
    dictionary lookup costs less than an import statement in every call)."""
    module = _MODULES.get(name)
    if module is None:
        module = _MODULES[name] = importlib.import_module(f"{__package__}.{name}")
    return module


# --- poses ------------------------------------------------------------------------

def fkine(machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pose of the last frame in the base frame, ``^0T_n`` (product of eq. 1), ``(4, 4)``.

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
    return _module("transforms").fkine_all(machine, machine.check_q(q))[-1]


def fkine_all(machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Every frame ``^0T_i`` for i = 0..n, shape ``(n + 1, 4, 4)``; index 0 is identity.

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
    """
    return _module("transforms").fkine_all(machine, machine.check_q(q))


def fkine_batch(machine: Machine, Q: Sequence[Sequence[float]] | np.ndarray,
                backend: Backend = "numpy") -> np.ndarray:
    """Poses ``^0T_n`` at N poses, shape ``(N, 4, 4)``, for ``Q`` of shape ``(N, n)``.

    The ``"numpy"`` and ``"c"`` backends generate a kernel (with SymPy) on first use;
    ``"reference"`` loops over the scalar implementation. See
    :func:`reconkin.kernels.fkine_batch`.
    """
    return _module("kernels").fkine_batch(machine, Q, backend=backend)


# --- Jacobians --------------------------------------------------------------------

def jacobian(machine: Machine, q: Sequence[float] | np.ndarray, method: Method = "vector",
             frame: Frame = "base", backend: Backend = "auto") -> np.ndarray:
    """Geometric Jacobian at ``q``, shape ``(6, n)``, rows ``(v, ω)``.

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
        Joint variables (radians for R joints, length unit for T joints).
    method : {"vector", "newton-euler"}
        ``"vector"``: vector cross products in the base frame (paper eq. 14–17).
        ``"newton-euler"``: recursive velocity propagation through the link
        frames (paper eq. 8–11, corrected as in DESIGN.md).
    frame : {"base", "end-effector"}
        Coordinates of the result; the two are related by
        ``J_base = diag(⁰R_n, ⁰R_n) · J_ee`` (paper eq. 21).
    backend : {"auto", "reference", "numpy", "c"}
        ``"auto"``: a compiled kernel if this process already has one for this
        table, method and frame, else the scalar reference; it never compiles.
        ``"c"`` compiles (once, cached on disk) and uses the generated C kernel;
        see :mod:`reconkin.kernels` for the policy and the backends.

    Returns
    -------
    ndarray, shape (6, n)
        Linear velocity of the last frame's origin, then angular velocity, per
        unit joint rate. This is the geometric Jacobian, not a velocity twist.

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("pa10-6c").jacobian([0.1] * 6).shape
    (6, 6)
    """
    return _module("kernels").jacobian(machine, q, method=method, frame=frame,
                                       backend=backend)


def jacobian_batch(machine: Machine, Q: Sequence[Sequence[float]] | np.ndarray,
                   method: Method = "vector", frame: Frame = "base",
                   backend: Backend = "numpy") -> np.ndarray:
    """Geometric Jacobians at N poses, shape ``(N, 6, n)``, rows ``(v, ω)``.

    ``Q`` has shape ``(N, n)``; ``method`` and ``frame`` as for :func:`jacobian`;
    ``backend`` one of ``"numpy"``, ``"c"``, ``"reference"``. The ``"numpy"`` and
    ``"c"`` backends generate a kernel (with SymPy) on first use. See
    :func:`reconkin.kernels.jacobian_batch`.
    """
    return _module("kernels").jacobian_batch(machine, Q, method=method, frame=frame,
                                             backend=backend)


# --- singularity measures -----------------------------------------------------------

def manipulability(machine: Machine, q, *, length: float | None = None):
    """Yoshikawa manipulability of the scaled Jacobian at ``q`` (``(n,)`` -> float,
    ``(N, n)`` -> ``(N,)``); ``length`` is the characteristic length L.

    One pose uses the numeric Jacobian, a batch the batch kernels. See
    :func:`reconkin.singularity.measures.manipulability`.

    Examples
    --------
    >>> import reconkin
    >>> reconkin.load("pa10-6c").manipulability([0.3, 0.5, 0.0, 0.2, 0.7, 0.1])
    0.0
    """
    return _module("singularity.measures").manipulability(machine, q, length=length)


def condition_number(machine: Machine, q, *, length: float | None = None):
    """``σ_max/σ_min`` of the scaled Jacobian (``inf`` when singular).
    See :func:`reconkin.singularity.measures.condition_number`."""
    return _module("singularity.measures").condition_number(machine, q, length=length)


def sigma_min(machine: Machine, q, *, length: float | None = None):
    """Smallest singular value of the scaled Jacobian.
    See :func:`reconkin.singularity.measures.sigma_min`."""
    return _module("singularity.measures").sigma_min(machine, q, length=length)


def singular_values(machine: Machine, q, *, length: float | None = None) -> np.ndarray:
    """Singular values of the scaled Jacobian, descending.
    See :func:`reconkin.singularity.measures.singular_values`."""
    return _module("singularity.measures").singular_values(machine, q, length=length)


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


#: The functions above that are methods of :class:`~reconkin.model.Machine`.
METHOD_NAMES = ("fkine", "fkine_all", "fkine_batch", "jacobian", "jacobian_batch",
                "manipulability", "condition_number", "sigma_min", "singular_values",
                "symbolic_fkine", "symbolic_jacobian")


def _attach() -> None:
    """Make each function of :data:`METHOD_NAMES` a method of Machine."""
    for name in METHOD_NAMES:
        function = globals()[name]
        function.__qualname__ = f"Machine.{name}"
        setattr(Machine, name, function)


_attach()
