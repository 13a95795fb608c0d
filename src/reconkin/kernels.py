"""Fast numeric Jacobians and poses: kernels per machine, run one pose or N.

Backends:

``"auto"`` (the default)
    ``"c"`` when a C compiler is found (or the machine's kernels are on disk), else
    the reference (no SymPy); see the policy below.
``"c"``
    The compiled kernels of :mod:`reconkin.native`: C generated from
    :mod:`reconkin.kinematics` for the machine's DH table (no SymPy), one library per
    table, compiled once and kept on disk (:mod:`reconkin.native.kernel_cache`: ``$CC``, else
    ``cc`` or ``gcc``; ``-O2`` or ``$RECONKIN_CFLAGS``; keyed by a hash of the source,
    the compiler, the flags and the processor). Batches through ctypes, split across
    threads for large N; single calls through the library's CPython extension when
    the headers were found. No compiler: MachineError; never a silent fallback.
``"numpy"``
    Python/NumPy source generated from the symbolic model (:func:`reconkin.codegen.cse_form`,
    with SymPy), vectorized over the poses, in chunks of ``chunk`` poses.
``"reference"``
    The core's implementation (:mod:`reconkin.kinematics` over floats, or over NumPy
    arrays for a batch); every kernel is checked against it.

Each kernel is made once per machine table, kind, method and frame in a process (kept
in a process-wide cache; :func:`clear_cache` empties it), and checked against the
reference at a few random poses before it is used (:func:`verify_kernel`).

**The auto policy.** The first call loads the machine's compiled kernels when they
are on disk (:func:`reconkin.native.from_disk`: at once, a few milliseconds). When they
are not, once a machine (with every machine equal to it) has done :data:`HOT_WORK`
of reference work (about 4,000 single calls or 50,000 batch rows), ``auto`` starts their build in the background
and answers with the reference until they are loaded; from then on every call of the
process uses them (and a later process loads them from disk at its first call). No call waits for the compiler, except a batch of at least
:data:`WAIT_ROWS` rows, which the reference would take longer to answer.
:func:`single_call_backend` and :func:`batch_backend` tell which backend runs now.

Every backend equals the reference to 1e-12 relative (:func:`relative_error`); the
compiled kernels perform the reference's operations in its order, so on ordinary
tables a single call agrees to the last bit (a batch's sines and cosines come from a
vectorized polynomial, about 1 ulp from the C library's). The NumPy kernels may fold a
table offset that is a multiple of π/2 exactly (``cos(q − π/2) = sin q``) where the
reference rounds ``q + θ``: at |q| of 10^4 rad and more the two differ by the
rounding of q itself.

Importing this module, the reference, the compiled kernels and ``"auto"`` with a
compiler do not import SymPy; the ``"numpy"`` kernels do. The checks of a batch and
the random poses are in :mod:`reconkin.poses`; their public names are importable from
here.
"""

from __future__ import annotations

import threading
from typing import Sequence

import numpy as np

from .support import outputs
from .jacobian import numeric_jacobian
from .native.kernel_cache import (DEFAULT_CFLAGS, cache_dir, compiler_flags,
                                  find_compiler)
from .compiled_state import compiled, forget
from .model import MachineModel as Machine
from .options import BACKENDS, SINGLE_BACKENDS, check_backend, check_frame, check_method
from .poses import (DEFAULT_CHUNK, check_batch, check_chunk, check_out, relative_error,
                    sample_poses)

from .kernel_types import CKernel, Kernel, NumpyKernel
from .reference import reference_batch, verify_kernel

__all__ = [
    "BACKENDS", "SINGLE_BACKENDS", "DEFAULT_CHUNK", "DEFAULT_CFLAGS", "Kernel",
    "NumpyKernel", "CKernel", "get_kernel", "jacobian", "jacobian_batch", "fkine_batch",
    "check_batch", "reference_batch", "relative_error", "sample_poses", "verify_kernel",
    "single_call_backend", "cache_dir", "find_compiler", "compiler_flags", "clear_cache",
    "cached_kernels",
]

_lock = threading.RLock()
_KERNELS: dict[tuple, "Kernel"] = {}         # (joints, kind, method, frame, backend)
_generation = 0                             # bumped when a compiled kernel is added


# --- the process cache ---------------------------------------------------------------

def _table(machine: Machine) -> tuple:
    """What a kernel depends on: each joint's type, θ, d, a, α and angle unit (not its
    limits, nor the machine's name, base or tool)."""
    return tuple((j.type, j.theta, j.d, j.a, j.alpha, j.angle_unit) for j in machine.joints)


def get_kernel(machine: Machine, kind: str = "jacobian", method: str = "vector",
               frame: str = "base", backend: str = "numpy") -> Kernel:
    """The kernel of ``machine`` for ``kind`` ("jacobian" or "fkine"), generated and
    checked on first use, then kept for the process.

    Parameters
    ----------
    machine : Machine
    kind : {"jacobian", "fkine"}
    method : {"vector", "newton-euler"}
    frame : {"base", "end-effector"}
    backend : {"numpy", "c"}

    Raises
    ------
    MachineError
        Unknown kind, method, frame or backend; ``"c"`` without a C compiler.

    Examples
    --------
    >>> import reconkin
    >>> get_kernel(reconkin.load("cnc-fig1b"))
    <NumpyKernel jacobian, vector, base, n=6, 16 operations>
    """
    local = _per_machine(machine)
    kernel = local.get((kind, method, frame, backend))
    if kernel is not None:
        return kernel
    key = (_table(machine), kind, method, frame, backend)
    kernel = _KERNELS.get(key)
    if kernel is not None:
        local[(kind, method, frame, backend)] = kernel
        return kernel
    _check_options(method, frame, backend, ("numpy", "c"))
    with _lock:
        kernel = _KERNELS.get(key)
        if kernel is None:
            if backend == "c":
                kernel = CKernel.of(machine, kind, method, frame)
                if not kernel.checked_before:      # this library file, checked once
                    verify_kernel(kernel, machine)
                    kernel.record_checked()
            else:
                from .codegen import cse_form
                kernel = NumpyKernel(cse_form(machine, kind=kind, method=method,
                                              frame=frame))
                verify_kernel(kernel, machine)
            _KERNELS[key] = kernel
            if backend == "c":
                global _generation
                _generation += 1
    local[(kind, method, frame, backend)] = kernel
    return kernel


def cached_kernels() -> int:
    """How many kernels (generated or compiled) this process holds: each is made on
    first use and kept; :func:`clear_cache` forgets them.

    Examples
    --------
    >>> import reconkin
    >>> m = reconkin.load("cnc-fig1b")
    >>> before = cached_kernels()
    >>> _ = get_kernel(m, "fkine", backend="numpy")
    >>> cached_kernels() >= before
    True
    """
    return len(_KERNELS)


def clear_cache() -> None:
    """Forget every kernel and every machine's compiled state of this process, and
    which warnings about them were given (the compiled libraries on disk stay)."""
    global _generation
    from . import native
    from .native.kernel_cache import forget_warnings
    with _lock:
        forget()                              # every machine's compiled state too
        _KERNELS.clear()
        native.clear()
        forget_warnings()
        _generation += 1


def _per_machine(machine: Machine) -> dict:
    """The machine's own view of the cache, in its compiled state
    (:func:`reconkin.compiled`; found by identity, fast: no hashing of the table):
    the kernels of each option it used, and the reference work it has done."""
    return compiled(machine).part("kernels", dict)


def auto_kernel(machine: Machine, method: str, frame: str) -> Kernel | None:
    """The compiled kernel auto uses for ``machine``, or None (the reference answers).

    The first call starts the build of the machine's compiled kernels in the
    background (or loads them from the disk cache); until they are ready, None."""
    local = _per_machine(machine)
    kernel = local.get(("auto", method, frame))
    if kernel is not None:
        return kernel
    lib = _hot_library(machine, local, SINGLE_WORK)
    if lib is None:
        return None
    kernel = get_kernel(machine, "jacobian", method, frame, "c")
    local[("auto", method, frame)] = kernel
    _install_fast(machine, lib)
    return kernel


#: The reference work (in µs, roughly) a machine is given before ``auto``
#: starts building its compiled kernels: about 4,000 single calls or a batch of
#: 50,000 rows. A machine used a few times (one of many in a loop, a test) never
#: costs a compiler run; one used more gets the compiled path.
HOT_WORK = 50_000
#: The work counted for one single call, and for one row of a batch.
SINGLE_WORK, ROW_WORK = 12, 1


def _hot_library(machine: Machine, local: dict, work: int):
    """The machine's compiled library when it is loaded or on disk (loaded at once:
    :func:`reconkin.native.from_disk`); else None, after adding
    ``work`` to what the machine has done and, past :data:`HOT_WORK`,
    starting the library's build (or load from disk) in the background."""
    from . import native
    lib = native.from_disk(machine)
    if lib is not None:
        return lib
    done = local["work"] = local.get("work", 0) + work
    if done < HOT_WORK:
        return None
    return native.library(machine, wait=False)


def _install_fast(machine: Machine, lib) -> None:
    """Give the machine's compiled state the extension's single-call functions of
    ``lib`` (Jacobian: vector method, base frame; pose) once its kernels have been
    checked against the reference (the methods call them first; a None answer sends
    them down the checked path)."""
    if lib.extension is None or machine.has_frames:
        return
    get_kernel(machine, "jacobian", "vector", "base", "c")
    get_kernel(machine, "fkine", "vector", "base", "c")
    compiled(machine).install_fast(lib.extension.jvb, lib.extension.fk)


def auto_fkine(machine: Machine) -> Kernel | None:
    """The compiled pose kernel ``fkine`` uses, or None (the reference answers) while
    it is built in the background, as :func:`auto_kernel`."""
    local = _per_machine(machine)
    kernel = local.get(("auto", "fkine"))
    if kernel is not None:
        return kernel
    lib = _hot_library(machine, local, SINGLE_WORK)
    if lib is None:
        return None
    kernel = local[("auto", "fkine")] = get_kernel(machine, "fkine", "vector", "base", "c")
    _install_fast(machine, lib)
    return kernel


def single_call_backend(machine: Machine, method: str = "vector", frame: str = "base") -> str:
    """The backend ``backend="auto"`` uses now for one Jacobian: ``"c"`` (the machine's
    library is loaded, or was on disk and is loaded now) or ``"reference"``.

    Examples
    --------
    >>> import reconkin
    >>> single_call_backend(reconkin.load("pa10-6c")) in ("c", "reference")
    True
    """
    return "reference" if auto_kernel(machine, method, frame) is None else "c"


# --- evaluation ------------------------------------------------------------------------

def jacobian(machine: Machine, q: Sequence[float] | np.ndarray, method: str = "vector",
             frame: str = "base", backend: str = "auto") -> np.ndarray:
    """Geometric Jacobian at one pose, shape ``(6, n)``, rows ``(v, ω)``.

    Parameters
    ----------
    machine : Machine
    q : array_like, shape (n,)
        Joint values: rad for R joints, the length unit for T joints.
    method : {"vector", "newton-euler"}
        Paper eq. 14–17 or eq. 8–11.
    frame : {"base", "end-effector"}
        Coordinates (eq. 21 relates them).
    backend : {"auto", "reference", "numpy", "c"}
        ``"auto"``: a compiled kernel if this process has one for the machine's
        table, method and frame, else the reference (see the module's policy).
        ``"c"`` and ``"numpy"`` build their kernel on first use.

    Examples
    --------
    >>> import reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> bool(abs(jacobian(m, [0.1] * 6, backend="numpy") - m.jacobian([0.1] * 6)).max()
    ...      < 1e-12 * 1000)
    True
    """
    if type(frame) is int:            # DH frame k: computed there, by the reference
        check_backend(backend, SINGLE_BACKENDS)
        return numeric_jacobian(machine, machine.check_q(q), method=method, frame=frame)
    try:
        if backend == "auto":
            kernel = auto_kernel(machine, method, frame)
        elif backend == "reference":
            kernel = None
        else:
            kernel = (_per_machine(machine).get(("jacobian", method, frame, backend))
                      or _single_kernel(machine, method, frame, backend))
    except TypeError:       # an unhashable option (a list, say) met a cache lookup
        _check_options(method, frame, backend)
        raise
    if kernel is None:
        return numeric_jacobian(machine, machine.check_q(q), method=method, frame=frame)
    return kernel.single(machine, q)


def _check_options(method: object, frame: object, backend: object,
                   backends: Sequence[str] = SINGLE_BACKENDS) -> None:
    """Raise MachineError for a method, frame or backend that is not a valid name."""
    check_backend(backend, backends)
    check_method(method)
    check_frame(frame)


def _single_kernel(machine: Machine, method: str, frame: str, backend: str) -> Kernel:
    """The ``"numpy"`` or ``"c"`` Jacobian kernel of a single call, options checked."""
    _check_options(method, frame, backend)
    return get_kernel(machine, "jacobian", method, frame, backend)


#: A batch of at least this many rows waits for the machine's compiled kernels to be
#: built (about a second once per table, then on disk) rather than take the
#: reference's microsecond a row.
WAIT_ROWS = 1_000_000


def batch_backend(machine: Machine, rows: int = 0) -> str:
    """The backend ``backend="auto"`` uses now for a batch of ``rows``: ``"c"`` when
    the machine's compiled kernels are loaded (or on disk), ``"reference"`` while
    they are built in the background (started once the machine has done
    :data:`HOT_WORK` of reference work; ``"c"``, after waiting for the build, from
    :data:`WAIT_ROWS` rows), ``"reference"`` without a C compiler (the generated
    ``"numpy"`` kernels only when asked for: they need SymPy). A build that fails
    (the compiler fails or runs out of time) gives ``"reference"`` after one warning
    line."""
    from . import native
    from .native.compiler import available
    if not available():
        return "reference"
    if rows >= WAIT_ROWS:
        return "c" if native.waited(machine) is not None else "reference"
    if _hot_library(machine, _per_machine(machine), rows * ROW_WORK) is not None:
        return "c"
    return "reference"


def _batch(machine: Machine, Q, kind: str, method: str, frame: str, backend: str,
           chunk: int, out: np.ndarray | None) -> np.ndarray:
    if type(frame) is int and kind == "jacobian":     # DH frame k: the reference
        check_method(method)
        check_frame(frame, machine.n)
        check_backend(backend, SINGLE_BACKENDS)
        backend = "reference"
    _check_options(method, frame if type(frame) is not int else "base", backend,
                   SINGLE_BACKENDS)
    if backend == "auto":
        backend = batch_backend(machine, len(Q) if hasattr(Q, "__len__") else 0)
    chunk = check_chunk(chunk)
    per_row = 0 if out is not None else (6 * machine.n if kind == "jacobian" else 16)
    if per_row and hasattr(Q, "__len__"):
        outputs.expect(8 * per_row * len(Q))     # an idle kept memory freed first
    Q = check_batch(machine, Q, chunk, out_per_row=per_row)
    shape = (Q.shape[0], 6, machine.n) if kind == "jacobian" else (Q.shape[0], 4, 4)
    if out is not None:
        check_out(out, shape, Q=Q)
    if backend == "reference":
        return reference_batch(machine, Q, kind, method, frame, out=out, chunk=chunk)
    kernel = get_kernel(machine, kind, method, frame, backend)
    reused = out is not None
    if out is None:
        out, reused = outputs.empty(shape)
    if isinstance(kernel, CKernel):
        kernel.evaluate(Q, out, chunk, reused=reused)
    else:
        kernel.evaluate(Q, out, chunk)
    return out


def jacobian_batch(machine: Machine, Q, method: str = "vector", frame: str = "base",
                   backend: str = "auto", chunk: int = DEFAULT_CHUNK,
                   out: np.ndarray | None = None) -> np.ndarray:
    """Geometric Jacobians at N poses, shape ``(N, 6, n)``, rows ``(v, ω)``.

    Parameters
    ----------
    machine : Machine
    Q : array_like, shape (N, n)
        One pose per row: rad for R joints, the length unit for T joints.
    method : {"vector", "newton-euler"}
        Paper eq. 14–17 or eq. 8–11; the kernel is generated from that method's
        symbolic Jacobian.
    frame : {"base", "end-effector"}
        Coordinates (eq. 21).
    backend : {"auto", "numpy", "c", "reference"}
        See the module docstring (``"auto"``: :func:`batch_backend`).
    chunk : int, default :data:`DEFAULT_CHUNK`
        Rows per step of the input check and of the NumPy evaluation; peak memory is
        the output plus about ``chunk × steps`` doubles.
    out : ndarray, shape (N, 6, n), optional
        A C-contiguous float64 array to write into (and return), for repeated
        sweeps without allocating; the result is written only once ``Q`` is checked.

    Returns
    -------
    ndarray, shape (N, 6, n)

    Raises
    ------
    MachineError
        ``Q`` of the wrong shape or dtype, a non-finite value, an unknown method,
        frame or backend, ``"c"`` without a compiler. Nothing is returned in part.

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("cnc-fig1b")
    >>> J = jacobian_batch(m, np.zeros((3, 6)))
    >>> J.shape, bool(np.allclose(J[1], m.jacobian(np.zeros(6)), rtol=0, atol=1e-9))
    ((3, 6, 6), True)
    """
    return _batch(machine, Q, "jacobian", method, frame, backend, chunk, out)


def fkine_batch(machine: Machine, Q, backend: str = "auto", chunk: int = DEFAULT_CHUNK,
                out: np.ndarray | None = None) -> np.ndarray:
    """Poses ``^0T_n`` (product of the paper's eq. 1) at N poses, shape ``(N, 4, 4)``.

    Parameters as for :func:`jacobian_batch` (``out`` of shape ``(N, 4, 4)``).

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> T = fkine_batch(reconkin.load("pa10-6c"), np.zeros((2, 6)))
    >>> T[0, :3, 3].round(6)
    array([   0.,    0., 1317.])
    """
    return _batch(machine, Q, "fkine", "vector", "base", backend, chunk, out)
