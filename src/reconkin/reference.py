"""The reference: a machine's batch evaluated over NumPy arrays, and the check of a
kernel against it.

The reference is the paper's equations as :mod:`reconkin.kinematics` writes them,
evaluated over arrays of poses (:data:`reconkin.algebra.ARRAY`): no generated code,
no SymPy. Every generated or compiled kernel (:mod:`reconkin.kernels`) is checked
against it before it is used.
"""

from __future__ import annotations

import numpy as np

from .algebra import ARRAY
from .errors import InternalError
from .kernel_types import Kernel
from .kinematics import chain, jacobian_columns
from .model import MachineModel as Machine
from .poses import DEFAULT_CHUNK, relative_error, sample_poses
from .transforms import joint_weights, numeric_links

__all__ = ["reference_batch", "verify_kernel"]


def reference_batch(machine: Machine, Q: np.ndarray, kind: str = "jacobian",
                    method: str = "vector", frame: str = "base",
                    out: np.ndarray | None = None, chunk: int = DEFAULT_CHUNK) -> np.ndarray:
    """The reference implementation at every row of checked ``Q``: shape ``(N, 6, n)``
    for a Jacobian, ``(N, 4, 4)`` for a pose (into ``out`` if given).

    The paper's equations as :mod:`reconkin.kinematics` writes them, evaluated over
    NumPy arrays of ``chunk`` poses at a time (:data:`reconkin.algebra.ARRAY`): the
    same code as the single-pose reference, no generated code, no SymPy.
    """
    N = Q.shape[0]
    shape = (N, 6, machine.n) if kind == "jacobian" else (N, 4, 4)
    out = np.empty(shape) if out is None else out
    weights = joint_weights(machine)
    for start in range(0, N, chunk):
        block = out[start:start + chunk]
        links = numeric_links(machine, Q[start:start + chunk].T, ARRAY)   # arrays (chunk,)
        if kind == "jacobian":
            columns, _ = jacobian_columns(links, weights, ARRAY, method, frame)
            for j, column in enumerate(columns):
                for r, x in enumerate(column):
                    block[:, r, j] = x
        else:
            for k, x in enumerate(chain(links, ARRAY)[-1]):
                block[:, k // 4, k % 4] = x
            block[:, 3, :] = (0.0, 0.0, 0.0, 1.0)
    return out



def verify_kernel(kernel: Kernel, machine: Machine, poses: int = 5, rtol: float = 1e-12,
                  seed: int = 0) -> float:
    """Check ``kernel`` against the reference at ``poses`` random poses and q = 0.

    Parameters
    ----------
    kernel : Kernel
    machine : Machine
        The machine the kernel was generated for.
    poses : int, default 5
    rtol : float, default 1e-12
        Largest accepted :func:`relative_error`.
    seed : int, default 0

    Returns
    -------
    float
        The relative error found.

    Raises
    ------
    InternalError
        The kernel disagrees with the reference (a bug in the code generator, not
        bad input: never a MachineError).
    """
    Q = np.vstack([np.zeros((1, machine.n)), sample_poses(machine, poses, seed)])
    got = np.empty((Q.shape[0], *kernel.shape))
    kernel.evaluate(Q, got)
    err = relative_error(got, reference_batch(machine, Q, kernel.kind,
                                              kernel.method or "vector",
                                              kernel.frame or "base"))
    if not err <= rtol:
        raise InternalError(f"reconkin.codegen: the {kernel.backend} kernel {kernel!r} for "
                           f"{machine.name} differs from the reference by {err:.1e} "
                           f"(relative, limit {rtol:.0e})")
    return err
