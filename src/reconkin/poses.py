"""Batches of poses: the input check (with its memory check), a random sampler, an error.

Shared by the batch kernels (:mod:`reconkin.kernels`), the measures
(:mod:`reconkin.singularity.measures`) and every cross-check that needs random poses
of a machine (:func:`sample_poses`, scaled to the machine's table). Imports only
NumPy, the data model and :mod:`reconkin.support.memory`.
"""

from __future__ import annotations

import numpy as np

from .support import memory, outputs
from .errors import MachineError
from .model import MachineModel as Machine, real_numbers

__all__ = ["DEFAULT_CHUNK", "check_batch", "check_out", "check_chunk", "relative_error",
           "sample_poses", "batched", "F32_CHUNK"]

#: Poses per chunk: the NumPy backend's temporaries are ``steps × chunk`` doubles.
DEFAULT_CHUNK = 4096


def check_batch(machine: Machine, Q, chunk: int = DEFAULT_CHUNK,
                out_per_row: int = 0) -> np.ndarray:
    """``Q`` as a C-contiguous float64 array of shape ``(N, n)``, or MachineError.

    Integer and floating dtypes are accepted (converted to float64); anything else,
    any other shape, and a non-finite value (the message names its row) are refused.
    Finiteness is checked ``chunk`` rows at a time. The memory of the copy of ``Q``
    (if one is needed) and of ``out_per_row`` output doubles per pose is checked
    against the memory available before anything is allocated
    (:func:`reconkin.support.memory.require`).
    """
    n = machine.n
    expected = f"an array of shape (N, {n}): one row of {n} joint values per pose"
    arr = real_numbers(Q, f"{machine.name}: Q")
    if arr.ndim != 2 or arr.shape[1] != n:
        raise MachineError(f"{machine.name}: Q must be {expected}, got shape {arr.shape}")
    copy = not (arr.dtype == np.float64 and arr.flags.c_contiguous)
    memory.require(arr.shape[0] * (n * copy + out_per_row) * 8,
                   f"{machine.name}: a batch of {arr.shape[0]} poses",
                   "give fewer poses at a time")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    for start in range(0, arr.shape[0], chunk):
        if not np.isfinite(arr[start:start + chunk]).all():
            row = start + int(np.argmin(np.isfinite(arr[start:start + chunk]).all(axis=1)))
            raise MachineError(f"{machine.name}: Q row {row} is not finite: "
                               f"{arr[row].tolist()}")
    return arr


def check_out(out, shape: tuple, dtype=np.float64, Q: np.ndarray | None = None
              ) -> np.ndarray:
    """``out`` if it is a writeable C-contiguous array of ``dtype`` and ``shape`` that
    shares no memory with the joint values ``Q`` (they are read while ``out`` is
    written: an overlap would make the results depend on the order of the work).

    Examples
    --------
    >>> Q = np.zeros((2, 6))
    >>> check_out(Q.reshape(2, 6), (2, 6), Q=Q)
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: out shares memory with the joint values Q: give it an array of its own
    """
    dtype = np.dtype(dtype)
    if not isinstance(out, np.ndarray) or out.dtype != dtype or out.shape != shape \
            or not out.flags.c_contiguous or not out.flags.writeable:
        got = (f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray)
               else type(out).__name__)
        raise MachineError(f"out must be a writeable C-contiguous {dtype} array of shape "
                           f"{shape}, got {got}")
    if Q is not None and np.may_share_memory(out, Q):
        raise MachineError("out shares memory with the joint values Q: give it an array "
                           "of its own")
    return out


#: Rows computed in float64 at a time when a batch is returned in float32.
F32_CHUNK = 65536


def batched(machine: Machine, Q, compute, tail: tuple, out, dtype) -> np.ndarray:
    """``compute(Q, into)`` (``into``: a float64 output it may write, or None) for a
    whole batch, into ``out`` and in ``dtype`` (float64, or float32: computed in
    float64 a chunk of :data:`F32_CHUNK` rows at a time, then rounded); ``tail`` is
    the shape of one row's result.

    Raises
    ------
    MachineError
        ``dtype`` is neither float64 nor float32; ``out`` is not an array of the
        result's shape and ``dtype`` (:func:`check_out`).
    """
    try:
        dtype = np.dtype(dtype)
    except TypeError:
        raise MachineError(f"dtype must be float64 or float32, got {dtype!r}") from None
    if dtype not in (np.float64, np.float32):
        raise MachineError(f"dtype must be float64 or float32, got {dtype}")
    if dtype == np.float64 and out is None:
        return compute(Q, None)
    if out is None:                            # float32: an idle kept memory freed first
        outputs.expect()
    Qa = check_batch(machine, Q, out_per_row=0)
    shape = (len(Qa), *tail)
    if out is not None:
        check_out(out, shape, dtype, Q=Qa)
    if dtype == np.float64:
        r = compute(Qa, out)
        if r is not out:
            out[...] = r
        return out
    if out is None:
        out = np.empty(shape, dtype=np.float32)
    for start in range(0, len(Qa), F32_CHUNK):
        out[start:start + F32_CHUNK] = compute(Qa[start:start + F32_CHUNK], None)
    return out


def check_chunk(chunk: int) -> int:
    """``chunk`` (poses evaluated at a time by a batch) as an int, or MachineError if it
    is not a positive integer.

    Examples
    --------
    >>> check_chunk(4096)
    4096
    """
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise MachineError(f"chunk must be a positive integer, got {chunk!r}")
    return int(chunk)


def relative_error(got: np.ndarray, ref: np.ndarray) -> float:
    """Largest ``max|got − ref| / max|ref|`` over the poses of ``(N, rows, cols)`` arrays.

    The scale is the pose's largest entry (a Jacobian has a unit vector or a unit
    translation column, a pose a rotation, so the scale is at least about 0.58).
    """
    if got.shape != ref.shape:
        raise ValueError(f"shapes differ: {got.shape} and {ref.shape}")
    if got.size == 0:
        return 0.0
    axes = tuple(range(1, ref.ndim))
    scale = np.maximum(np.abs(ref).max(axis=axes), np.finfo(float).tiny)
    return float((np.abs(got - ref).max(axis=axes) / scale).max())


def sample_poses(machine: Machine, count: int, seed: int = 0, *,
                 rng: np.random.Generator | None = None,
                 reach: float | None = None) -> np.ndarray:
    """``count`` random poses of ``machine``, shape ``(count, n)``, scaled to its table.

    R joints are uniform in [−π, π]; T joints uniform within ± the table's largest
    ``|d|`` or ``|a|`` (at least 1), so a test pose of a machine in millimetres moves
    its slides by millimetres, not by fractions of one.

    The one random-pose sampler of the package: the batch kernels' checks
    (:mod:`reconkin.kernels`), the random-point checks of simplified Jacobians
    (:mod:`reconkin.symbolic.simplify`) and of the singular conditions
    (:mod:`reconkin.singularity`) all draw their poses here.

    Parameters
    ----------
    machine : Machine
    count : int
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`: the same seed gives the same poses.
    rng : numpy.random.Generator, optional
        Draw from this generator instead (``seed`` is then not used), so a caller
        drawing several batches continues one stream.
    reach : float, optional
        Half-width of the T joints' range instead of the table's largest length.

    Examples
    --------
    >>> import reconkin
    >>> Q = sample_poses(reconkin.load("cnc-fig1b"), 3)
    >>> Q.shape, bool(abs(Q[:, 3:]).max() <= 3.1416)
    ((3, 6), True)
    """
    if rng is None:
        rng = np.random.default_rng(seed)
    if reach is None:
        reach = max([1.0] + [abs(v) for j in machine.joints for v in (j.d, j.a)])
    rot = np.array([j.is_rotational for j in machine.joints])
    return np.where(rot, rng.uniform(-np.pi, np.pi, (count, machine.n)),
                    rng.uniform(-reach, reach, (count, machine.n)))
