"""Fast numeric Jacobians and poses: kernels generated per machine, run one pose or N.

A kernel is the straight-line code of :func:`reconkin.codegen.cse_form` (the symbolic
Jacobian of the paper's eq. 14–17 or 8–11, eq. 21 for the frame, or the pose ``^0T_n``
of eq. 1, common subexpressions shared), run by one of the backends:

``"numpy"`` (default for batches)
    The generated Python source, vectorized over the poses with NumPy, evaluated in
    chunks of ``chunk`` poses so that its temporaries stay small.
``"c"``
    The generated C source compiled with the machine's C compiler (``$CC``, else ``cc``
    or ``gcc``; flags ``-O2`` or ``$RECONKIN_CFLAGS``, plus ``-shared -fPIC``) and loaded
    with :mod:`ctypes`. The library is cached on disk, keyed by a hash of the source,
    the compiler, the flags and the processor, in ``$RECONKIN_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/reconkin``, else ``~/.cache/reconkin``. No compiler: MachineError;
    never a silent fallback.
``"reference"``
    The core's scalar implementation (:mod:`reconkin.jacobian`,
    :mod:`reconkin.transforms`), one pose at a time; every kernel is checked against it.

Each kernel is generated once per machine table, kind, method and frame in a process
(kept in a process-wide cache; :func:`clear_cache` empties it), and checked against the
reference at a few random poses before it is used (:func:`verify_kernel`).

Single calls (:func:`jacobian`, which :meth:`reconkin.Machine.jacobian` calls) take
``backend="auto"`` by default. The policy: **auto uses a compiled ("c") kernel if one
for that machine table, method and frame already exists in this process, and the
scalar reference otherwise**. It never generates or compiles anything itself, so the
first call is as fast as the reference and nothing depends on a compiler being there.
Build the compiled kernel once, explicitly, with ``m.jacobian(q, backend="c")``,
``m.jacobian_batch(Q, backend="c")`` or ``get_kernel(m, backend="c")``; from then on
auto uses it. :func:`single_call_backend` tells which one auto would use.

Every backend equals the reference to 1e-12 relative (:func:`relative_error`) for joint
angles of ordinary size; at |q| of 10^4 rad and more the two can differ by the rounding
of q itself, because the generated code may fold a table offset that is a multiple of
π/2 exactly (``cos(q − π/2) = sin q``) where the reference rounds ``q + θ``.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import threading
import weakref
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .errors import MachineError
from .jacobian import check_frame, check_method, numeric_jacobian
from .model import Machine
from .transforms import fkine_all

if TYPE_CHECKING:  # pragma: no cover
    from .codegen import CSEForm

__all__ = [
    "BACKENDS", "SINGLE_BACKENDS", "DEFAULT_CHUNK", "DEFAULT_CFLAGS", "Kernel",
    "NumpyKernel", "CKernel", "get_kernel", "jacobian", "jacobian_batch", "fkine_batch",
    "check_batch", "reference_batch", "relative_error", "sample_poses", "verify_kernel",
    "single_call_backend", "cache_dir", "find_compiler", "compiler_flags", "clear_cache",
    "available_memory", "check_memory", "MEMORY_CHECK_BYTES",
]

BACKENDS = ("numpy", "c", "reference")
SINGLE_BACKENDS = ("auto",) + BACKENDS
#: Poses per chunk: the NumPy backend's temporaries are ``steps × chunk`` doubles.
DEFAULT_CHUNK = 4096
DEFAULT_CFLAGS = ("-O2",)
_LINK_FLAGS = ("-shared", "-fPIC")

_lock = threading.RLock()
_KERNELS: dict[tuple, "Kernel"] = {}         # (joints, kind, method, frame, backend)
_generation = 0                             # bumped when a compiled kernel is added
_BY_ID: dict[int, tuple] = {}               # id(machine) -> (weakref, {key: kernel or slot})
_COMPILER_IDS: dict[tuple, str] = {}


# --- kernels -----------------------------------------------------------------------

class Kernel:
    """A generated kernel for one machine: a Jacobian ``(6, n)`` or pose ``(4, 4)`` per pose.

    Attributes
    ----------
    kind : {"jacobian", "fkine"}
    method, frame : str or None
    backend : {"numpy", "c"}
    n : int
        Joints per pose.
    shape : tuple of int
        Output per pose, ``(6, n)`` or ``(4, 4)``.
    source : str
        The generated source that runs.
    """

    backend = ""

    def __init__(self, form: "CSEForm", source: str) -> None:
        self.kind, self.method, self.frame = form.kind, form.method, form.frame
        self.n, self.shape = form.n, form.shape
        self.operations = form.operation_count()
        self.source = source

    def evaluate(self, Q: np.ndarray, out: np.ndarray, chunk: int = DEFAULT_CHUNK) -> None:
        """Write the result for every row of checked ``Q``, shape ``(N, n)`` float64
        C-contiguous, into ``out``, shape ``(N, *shape)`` float64 C-contiguous."""
        raise NotImplementedError

    def single(self, machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """The result at one pose ``q``, shape ``(n,)``, checked here; shape ``self.shape``."""
        raise NotImplementedError

    def __repr__(self) -> str:
        what = self.kind if self.kind == "fkine" else f"{self.kind}, {self.method}, {self.frame}"
        return f"<{type(self).__name__} {what}, n={self.n}, {self.operations} operations>"


class NumpyKernel(Kernel):
    """The generated Python source, vectorized over poses with NumPy."""

    backend = "numpy"

    def __init__(self, form: "CSEForm") -> None:
        from .codegen import python_source
        super().__init__(form, python_source(form, name="rk_kernel"))
        namespace: dict = {}
        exec(compile(self.source, f"<reconkin {self!r}>", "exec"), namespace)
        self._into = namespace["rk_kernel_into"]

    def evaluate(self, Q: np.ndarray, out: np.ndarray, chunk: int = DEFAULT_CHUNK) -> None:
        for start in range(0, Q.shape[0], chunk):
            self._into(Q[start:start + chunk], out[start:start + chunk])

    def single(self, machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
        return self._into(machine.check_q(q), np.empty(self.shape))


class CKernel(Kernel):
    """The generated C source, compiled (cached on disk) and called through ctypes."""

    backend = "c"

    def __init__(self, form: "CSEForm", compiler: list[str]) -> None:
        from .codegen import c_source
        super().__init__(form, c_source(form, name="rk_kernel"))
        self.library_path = _build_library(self.source, compiler)
        try:
            lib = ctypes.CDLL(str(self.library_path))
        except OSError as exc:
            raise MachineError(f"backend 'c': cannot load the cached kernel "
                               f"{self.library_path}: {exc}; delete it to rebuild") from None
        self._lib = lib
        self._batch = lib.rk_kernel_batch
        self._batch.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
        self._batch.restype = None
        self._args = lib.rk_kernel_args
        self._args.argtypes = [ctypes.c_double] * self.n + [ctypes.c_void_p]
        self._args.restype = ctypes.c_int
        self._buffer = ctypes.c_double * (self.shape[0] * self.shape[1])

    def evaluate(self, Q: np.ndarray, out: np.ndarray, chunk: int = DEFAULT_CHUNK) -> None:
        if Q.shape[0]:
            self._batch(Q.shape[0], Q.ctypes.data, out.ctypes.data)

    def single(self, machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
        if type(q) is not np.ndarray or q.dtype != np.float64 or q.shape != (self.n,):
            q = machine.check_q(q)
        buffer = self._buffer()
        if self._args(*q.tolist(), buffer):
            machine.check_q(q)      # raises the MachineError naming the non-finite value
        return np.ndarray(self.shape, np.float64, buffer)


# --- the compiler and the disk cache -------------------------------------------------

def cache_dir() -> Path:
    """Directory of compiled kernels: ``$RECONKIN_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/reconkin``, else ``~/.cache/reconkin``."""
    env = os.environ.get("RECONKIN_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "reconkin"


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else ``cc``, else ``gcc`` from PATH.

    Raises
    ------
    MachineError
        No such compiler; the message names what was looked for.
    """
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise MachineError(f"backend 'c' needs a C compiler: CC={env!r} is not found "
                               f"on PATH")
        return command
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return [path]
    raise MachineError("backend 'c' needs a C compiler: gcc (or cc) is not found on PATH; "
                       "install gcc or set CC, or use backend 'numpy'")


def compiler_flags() -> list[str]:
    """Compiler flags: ``$RECONKIN_CFLAGS`` (split like a shell) or ``-O2``, then
    ``-shared -fPIC``."""
    env = os.environ.get("RECONKIN_CFLAGS")
    return [*(shlex.split(env) if env is not None else DEFAULT_CFLAGS), *_LINK_FLAGS]


def _compiler_id(compiler: list[str]) -> str:
    """The compiler's path and first line of ``--version`` (part of the cache key)."""
    key = tuple(compiler)
    if key not in _COMPILER_IDS:
        try:
            run = subprocess.run([*compiler, "--version"], capture_output=True, text=True,
                                 timeout=60)
            version = (run.stdout or run.stderr).splitlines()[0] if run.returncode == 0 else ""
        except (OSError, subprocess.SubprocessError, IndexError) as exc:
            raise MachineError(f"backend 'c': cannot run {compiler[0]}: {exc}") from None
        _COMPILER_IDS[key] = f"{shutil.which(compiler[0])} {' '.join(compiler[1:])}: {version}"
    return _COMPILER_IDS[key]


@lru_cache(maxsize=1)
def _cpu_id() -> str:
    """The processor (architecture, model and feature flags), part of the cache key so
    that a library built with ``-march=native`` is never loaded on another CPU."""
    parts = [platform.machine(), platform.processor()]
    try:
        info = Path("/proc/cpuinfo").read_text(errors="replace").splitlines()
        parts += [next((line for line in info if line.startswith(key)), "")
                  for key in ("model name", "flags", "Features", "CPU part")]
    except OSError:
        pass
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def _build_library(source: str, compiler: list[str]) -> Path:
    """Path of the shared library compiled from ``source``, compiling it if it is not
    in the cache. Written to a temporary name and renamed: never half written."""
    flags = compiler_flags()
    key = hashlib.sha256("\n".join([_compiler_id(compiler), " ".join(flags), _cpu_id(),
                                    source]).encode()).hexdigest()[:32]
    folder = cache_dir()
    target = folder / f"rk_{key}.so"
    if target.exists():
        return target
    try:
        folder.mkdir(parents=True, exist_ok=True)
        build = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    except OSError as exc:
        raise MachineError(f"backend 'c': cannot write the kernel cache {folder}: "
                           f"{exc.strerror or exc}; set RECONKIN_CACHE_DIR") from None
    try:
        c_file, so_file = build / f"rk_{key}.c", build / f"rk_{key}.so"
        c_file.write_text(source, encoding="utf-8")
        try:
            run = subprocess.run([*compiler, *flags, "-o", str(so_file), str(c_file), "-lm"],
                                 capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise MachineError(f"backend 'c': cannot run {compiler[0]}: {exc}") from None
        if run.returncode != 0:
            first = (run.stderr.strip().splitlines() or ["no message"])[0]
            raise MachineError(f"backend 'c': {' '.join(compiler)} failed with status "
                               f"{run.returncode}: {first}")
        os.replace(c_file, folder / c_file.name)     # the source, for inspection
        os.replace(so_file, target)
    finally:
        shutil.rmtree(build, ignore_errors=True)
    return target


# --- the process cache ---------------------------------------------------------------

def _check_backend(backend: str, allowed: Sequence[str]) -> None:
    if backend not in allowed:
        raise MachineError(f"unknown backend {backend!r}: expected one of {', '.join(allowed)}")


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
    <NumpyKernel jacobian, vector, base, n=6, 19 operations>
    """
    local = _per_machine(machine)
    kernel = local.get((kind, method, frame, backend))
    if kernel is not None:
        return kernel
    key = (machine.joints, kind, method, frame, backend)
    kernel = _KERNELS.get(key)
    if kernel is not None:
        local[(kind, method, frame, backend)] = kernel
        return kernel
    _check_backend(backend, ("numpy", "c"))
    with _lock:
        kernel = _KERNELS.get(key)
        if kernel is None:
            from .codegen import cse_form
            compiler = find_compiler() if backend == "c" else None   # fail before any work
            form = cse_form(machine, kind=kind, method=method, frame=frame)
            kernel = NumpyKernel(form) if backend == "numpy" else CKernel(form, compiler)
            verify_kernel(kernel, machine)
            _KERNELS[key] = kernel
            if backend == "c":
                global _generation
                _generation += 1
    local[(kind, method, frame, backend)] = kernel
    return kernel


def clear_cache() -> None:
    """Forget every kernel of this process (the compiled libraries on disk stay)."""
    global _generation
    with _lock:
        _KERNELS.clear()
        _BY_ID.clear()
        _generation += 1


def _per_machine(machine: Machine) -> dict:
    """This machine object's own view of the cache, found by ``id`` (fast: no hashing
    of the table) and dropped when the object is."""
    entry = _BY_ID.get(id(machine))
    if entry is None or entry[0]() is not machine:
        key = id(machine)
        entry = (weakref.ref(machine, lambda _ref, key=key: _BY_ID.pop(key, None)), {})
        _BY_ID[key] = entry
    return entry[1]


def _auto_kernel(machine: Machine, method: str, frame: str) -> Kernel | None:
    """The compiled kernel auto would use for ``machine``, or None (reference).

    The answer is remembered per machine object until a compiled kernel is added
    (or the cache cleared) anywhere in the process."""
    local = _per_machine(machine)
    slot = local.get(("auto", method, frame))
    if slot is None or slot[0] != _generation:
        slot = (_generation, _KERNELS.get((machine.joints, "jacobian", method, frame, "c")))
        local[("auto", method, frame)] = slot
    return slot[1]


def single_call_backend(machine: Machine, method: str = "vector", frame: str = "base") -> str:
    """The backend ``backend="auto"`` uses now for one Jacobian: ``"c"`` or ``"reference"``.

    Examples
    --------
    >>> import reconkin
    >>> clear_cache()
    >>> single_call_backend(reconkin.load("pa10-6c"))
    'reference'
    """
    return "reference" if _auto_kernel(machine, method, frame) is None else "c"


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
    if backend == "auto":
        kernel = _auto_kernel(machine, method, frame)
        if kernel is None:
            return numeric_jacobian(machine, machine.check_q(q), method=method, frame=frame)
        return kernel.single(machine, q)
    if backend == "reference":
        return numeric_jacobian(machine, machine.check_q(q), method=method, frame=frame)
    kernel = _per_machine(machine).get(("jacobian", method, frame, backend))
    if kernel is None:
        _check_backend(backend, SINGLE_BACKENDS)
        check_method(method)
        check_frame(frame)
        kernel = get_kernel(machine, "jacobian", method, frame, backend)
    return kernel.single(machine, q)


#: Allocations below this many bytes are made without asking how much memory is free.
MEMORY_CHECK_BYTES = 1 << 26


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation now: ``MemAvailable`` of
    ``/proc/meminfo`` (Linux), else the free physical pages; None when unknown."""
    try:
        with open("/proc/meminfo", "rb") as f:
            for line in f:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def check_memory(nbytes: int, what: str) -> None:
    """Raise MachineError, before anything is allocated, if ``what`` needs ``nbytes``
    bytes and fewer are available (:func:`available_memory`); small needs (below
    :data:`MEMORY_CHECK_BYTES`) are not checked."""
    if nbytes < MEMORY_CHECK_BYTES:
        return
    free = available_memory()
    if free is not None and nbytes > free:
        raise MachineError(f"{what} needs {nbytes / 2**30:.3g} GiB of memory and "
                           f"{free / 2**30:.3g} GiB are available: give fewer poses at a "
                           f"time")


def check_batch(machine: Machine, Q, chunk: int = DEFAULT_CHUNK,
                out_per_row: int = 0) -> np.ndarray:
    """``Q`` as a C-contiguous float64 array of shape ``(N, n)``, or MachineError.

    Integer and floating dtypes are accepted (converted to float64); anything else,
    any other shape, and a non-finite value (the message names its row) are refused.
    Finiteness is checked ``chunk`` rows at a time. The memory of the copy of ``Q``
    (if one is needed) and of ``out_per_row`` output doubles per pose is checked
    against the memory available before anything is allocated (:func:`check_memory`).
    """
    n = machine.n
    expected = f"an array of shape (N, {n}): one row of {n} joint values per pose"
    try:
        arr = Q if isinstance(Q, np.ndarray) else np.asarray(Q)
    except (TypeError, ValueError):
        raise MachineError(f"{machine.name}: Q must be {expected}") from None
    if arr.dtype.kind not in "iuf":
        raise MachineError(f"{machine.name}: Q must hold real numbers (an integer or float "
                           f"dtype), got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != n:
        raise MachineError(f"{machine.name}: Q must be {expected}, got shape {arr.shape}")
    copy = not (arr.dtype == np.float64 and arr.flags.c_contiguous)
    check_memory(arr.shape[0] * (n * copy + out_per_row) * 8,
                 f"{machine.name}: a batch of {arr.shape[0]} poses")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    for start in range(0, arr.shape[0], chunk):
        if not np.isfinite(arr[start:start + chunk]).all():
            row = start + int(np.argmin(np.isfinite(arr[start:start + chunk]).all(axis=1)))
            raise MachineError(f"{machine.name}: Q row {row} is not finite: "
                               f"{arr[row].tolist()}")
    return arr


def _check_out(out, shape: tuple) -> np.ndarray:
    """``out`` if it is a writeable C-contiguous float64 array of ``shape``."""
    if not isinstance(out, np.ndarray) or out.dtype != np.float64 or out.shape != shape \
            or not out.flags.c_contiguous or not out.flags.writeable:
        got = (f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray)
               else type(out).__name__)
        raise MachineError(f"out must be a writeable C-contiguous float64 array of shape "
                           f"{shape}, got {got}")
    return out


def _check_chunk(chunk: int) -> int:
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise MachineError(f"chunk must be a positive integer, got {chunk!r}")
    return int(chunk)


def reference_batch(machine: Machine, Q: np.ndarray, kind: str = "jacobian",
                    method: str = "vector", frame: str = "base",
                    out: np.ndarray | None = None) -> np.ndarray:
    """The reference implementation at every row of checked ``Q`` (a Python loop):
    shape ``(N, 6, n)`` for a Jacobian, ``(N, 4, 4)`` for a pose (into ``out`` if given)."""
    if kind == "jacobian":
        out = np.empty((Q.shape[0], 6, machine.n)) if out is None else out
        for i, q in enumerate(Q):
            out[i] = numeric_jacobian(machine, q, method=method, frame=frame)
    else:
        out = np.empty((Q.shape[0], 4, 4)) if out is None else out
        for i, q in enumerate(Q):
            out[i] = fkine_all(machine, q)[-1]
    return out


def _batch(machine: Machine, Q, kind: str, method: str, frame: str, backend: str,
           chunk: int, out: np.ndarray | None) -> np.ndarray:
    _check_backend(backend, BACKENDS)
    check_method(method)
    check_frame(frame)
    chunk = _check_chunk(chunk)
    per_row = 0 if out is not None else (6 * machine.n if kind == "jacobian" else 16)
    Q = check_batch(machine, Q, chunk, out_per_row=per_row)
    shape = (Q.shape[0], 6, machine.n) if kind == "jacobian" else (Q.shape[0], 4, 4)
    if out is not None:
        _check_out(out, shape)
    if backend == "reference":
        return reference_batch(machine, Q, kind, method, frame, out=out)
    kernel = get_kernel(machine, kind, method, frame, backend)
    out = np.empty(shape) if out is None else out
    kernel.evaluate(Q, out, chunk)
    return out


def jacobian_batch(machine: Machine, Q, method: str = "vector", frame: str = "base",
                   backend: str = "numpy", chunk: int = DEFAULT_CHUNK,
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
    backend : {"numpy", "c", "reference"}
        See the module docstring.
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


def fkine_batch(machine: Machine, Q, backend: str = "numpy", chunk: int = DEFAULT_CHUNK,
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


# --- checks ------------------------------------------------------------------------------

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


def sample_poses(machine: Machine, count: int, seed: int = 0) -> np.ndarray:
    """``count`` random poses, shape ``(count, n)``: R joints uniform in [−π, π], T joints
    uniform within ± the table's largest length (at least 1)."""
    rng = np.random.default_rng(seed)
    reach = max([1.0] + [abs(v) for j in machine.joints for v in (j.d, j.a)])
    rot = np.array([j.is_rotational for j in machine.joints])
    return np.where(rot, rng.uniform(-np.pi, np.pi, (count, machine.n)),
                    rng.uniform(-reach, reach, (count, machine.n)))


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
    RuntimeError
        The kernel disagrees with the reference (a bug in the code generator).
    """
    Q = np.vstack([np.zeros((1, machine.n)), sample_poses(machine, poses, seed)])
    got = np.empty((Q.shape[0], *kernel.shape))
    kernel.evaluate(Q, got)
    err = relative_error(got, reference_batch(machine, Q, kernel.kind,
                                              kernel.method or "vector",
                                              kernel.frame or "base"))
    if not err <= rtol:
        raise RuntimeError(f"reconkin.codegen: the {kernel.backend} kernel {kernel!r} for "
                           f"{machine.name} differs from the reference by {err:.1e} "
                           f"(relative, limit {rtol:.0e})")
    return err
