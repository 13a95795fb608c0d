"""Compiled kernels of one machine: built, cached on disk, loaded (no SymPy).

One shared library per DH table holds every kernel of the machine: the pose ``^0T_n``
(the product of eq. 1) and the geometric Jacobian of the origin of frame n by either
method (eq. 14–17 or 8–11) in either frame (eq. 21). Its C comes from
:mod:`reconkin.native_source` (the equations of :mod:`reconkin.kinematics` recorded
over C expressions): generating it takes milliseconds and needs no SymPy; compiling
it takes a fraction of a second, once: the library is kept on disk
(:mod:`reconkin.kernel_cache`) and loaded by every later process.

Two ways in:

* **batches** call ``rk_<kernel>_split`` through :mod:`ctypes` (which releases the
  GIL); from :data:`THREAD_ROWS` rows on, the C splits them across threads, one per
  core (:func:`reconkin.parallel.cores`), and joins them before it returns. A batch computes the sines and cosines of
  :data:`BLOCK_ROWS` rows at once with the branch-free polynomial of
  :func:`reconkin.codegen.sincos.c_sincos_source` (a loop the compiler vectorizes;
  about 1 ulp from the C library), then runs the straight-line kernel on each row;
  a large output whose pages are mapped already (the caller's ``out=``, or recycled
  memory, :mod:`reconkin.outputs`) is written with streaming stores;
* **single calls** go through a small CPython extension compiled into the same
  library when the Python and NumPy headers are found (``METH_FASTCALL``, the
  finiteness of q checked in C, a new NumPy array returned): a few hundred
  nanoseconds a call. Without the headers, single calls use ctypes.

Building in the background: :func:`library` with ``wait=False`` returns the library
when it is loaded or on disk, and otherwise starts its build in a thread (the
compiler runs in a subprocess, so the GIL stays free) and returns None: the caller
answers with the reference meanwhile, so no call waits for a compiler.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
import os
import sys
import sysconfig
import threading
import warnings

import numpy as np

from .display import one_line
from .errors import BuildError
from .model import Machine
from .native_source import BLOCK_ROWS, KERNELS, source
from .parallel import cores

__all__ = ["KERNELS", "BLOCK_ROWS", "NativeLibrary", "library", "loaded", "source",
           "THREAD_ROWS", "building"]

#: Batches of at least this many rows are split across threads (one per core).
THREAD_ROWS = 20000
#: A reused output of at least this many bytes is written with streaming stores.
STREAM_BYTES = 8 << 20

_lock = threading.RLock()
_LIBRARIES: dict[tuple, "NativeLibrary"] = {}
_BUILDING: dict[tuple, threading.Thread] = {}
_FAILED: dict[tuple, str] = {}


def _table(machine: Machine) -> tuple:
    return tuple(machine.dh)


#: The kernels never read ``errno``: without it, gcc may drop the sine and cosine of an
#: angle whose values are not used and pair the others into one ``sincos`` call.
#: Products are never fused into one rounding (``-ffp-contract=off``), so the
#: arithmetic is that of the reference (no fast-math).
MATH_FLAGS = ("-fno-math-errno", "-ffp-contract=off")
#: The optimisation level unless ``RECONKIN_CFLAGS`` says otherwise: ``-O3``
#: vectorizes the batches' sine and cosine loops.
OPT_FLAGS = ("-O3",)
#: POSIX threads for the split batches.
THREAD_FLAGS = () if sys.platform == "win32" else ("-pthread",)


def _python_flags() -> list[str] | None:
    """Compiler flags of the CPython extension, or None when the Python or NumPy
    headers are missing."""
    include = sysconfig.get_paths().get("include")
    if not include or not os.path.isfile(os.path.join(include, "Python.h")):
        return None
    numpy_include = np.get_include()
    if not os.path.isfile(os.path.join(numpy_include, "numpy", "arrayobject.h")):
        return None
    return ["-DRK_PYTHON", f"-I{include}", f"-I{numpy_include}"]


class NativeLibrary:
    """The compiled kernels of one DH table, loaded.

    Attributes
    ----------
    path : Path
        The shared library.
    counts : dict
        Operation counts of each kernel (:func:`reconkin.cemit.operation_count`).
    extension : module or None
        The CPython extension (single calls), when the headers were found.
    """

    def __init__(self, machine: Machine) -> None:
        from .kernel_cache import find_compiler, opened_library
        self.n = machine.n
        text, module, self.counts = source(machine)
        flags = _python_flags()
        extra = (*MATH_FLAGS, *THREAD_FLAGS, *(flags or ()))
        with opened_library(text, find_compiler(), extra_flags=extra,
                            default_flags=OPT_FLAGS) as opened:
            self.path = opened.path
            self._load(opened, module, flags)

    def _load(self, opened, module: str, flags) -> None:
        lib = opened.cdll(*(f"rk_{k}_{kind}" for k in KERNELS for kind in ("split", "one")))
        self.batch, self.one = {}, {}
        for k in KERNELS:
            f = getattr(lib, f"rk_{k}_split")
            f.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                          ctypes.c_int]
            f.restype = None
            g = getattr(lib, f"rk_{k}_one")
            g.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            g.restype = ctypes.c_int
            self.batch[k], self.one[k] = f, g
        self.lib = lib
        self.extension = None
        if flags is not None:
            loader = importlib.machinery.ExtensionFileLoader(module, str(opened.path))
            spec = importlib.util.spec_from_file_location(module, str(opened.path),
                                                          loader=loader)
            try:
                ext = importlib.util.module_from_spec(spec)
                loader.exec_module(ext)
            except ImportError as exc:
                raise BuildError(f"backend 'c': cannot load the kernel {self.path}: "
                                   f"{one_line(exc, 200)}") from None
            self.extension = ext

    def evaluate(self, name: str, Q: np.ndarray, out: np.ndarray, stream: bool = False
                 ) -> None:
        """Kernel ``name`` at every row of checked ``Q`` (N, n) into ``out``; large
        batches split across the cores (in C). ``stream``: write an output of
        :data:`STREAM_BYTES` and more with streaming stores (best where ``out``'s
        pages are mapped already: a reused or recycled buffer)."""
        N = Q.shape[0]
        if not N:
            return
        f, s = self.batch[name], int(bool(stream) and out.nbytes >= STREAM_BYTES)
        f(N, Q.ctypes.data, out.ctypes.data, s, cores() if N >= THREAD_ROWS else 1)


def _key(machine: Machine) -> tuple:
    return (_table(machine), sys.version_info[:2])


def library(machine: Machine, wait: bool = True) -> "NativeLibrary | None":
    """The machine's compiled kernels, loaded once per DH table in a process.

    With ``wait=False``: the library when it is loaded, else None, after starting its
    build (or load from the disk cache) in a background thread; a later call returns
    it once ready. A build that failed is not retried in the background (``wait=True``
    tries again and raises).

    Raises
    ------
    BuildError
        (``wait=True``) No C compiler, or the build failed.
    """
    key = _key(machine)
    lib = _LIBRARIES.get(key)
    if lib is not None or (not wait and (key in _BUILDING or key in _FAILED)):
        return lib
    if wait:
        thread = _BUILDING.get(key)
        if thread is not None:
            thread.join()
            lib = _LIBRARIES.get(key)
            if lib is not None:
                return lib
        lib = NativeLibrary(machine)         # built outside the lock: others go on
        with _lock:
            lib = _LIBRARIES.setdefault(key, lib)
            _FAILED.pop(key, None)
        return lib
    from .ik.compiled import available
    if not available():
        _FAILED[key] = "no C compiler"
        return None

    def build() -> None:
        try:
            lib = NativeLibrary(machine)
            with _lock:
                _LIBRARIES.setdefault(key, lib)
        except Exception as exc:          # noqa: BLE001 - said once, then the reference
            _failed(machine, key, exc)
        finally:
            _BUILDING.pop(key, None)

    with _lock:
        if key in _LIBRARIES or key in _BUILDING:
            return _LIBRARIES.get(key)
        thread = _BUILDING[key] = threading.Thread(target=build, daemon=True,
                                                   name="reconkin-kernel-build")
        thread.start()
    return None


def _failed(machine: Machine, key, exc: Exception) -> None:
    """Remember that the build of ``key`` failed, and say so in one warning line."""
    _FAILED[key] = str(exc)
    warnings.warn(f"reconkin: the compiled kernels of {one_line(machine.name, 80)} "
                  f"could not be built ({one_line(str(exc), 200)}); the reference "
                  f"answers instead", RuntimeWarning, stacklevel=1)


def waited(machine: Machine) -> "NativeLibrary | None":
    """The machine's compiled kernels, waiting for their build (or load) now; None when
    they cannot be built (after one warning line; not tried again in this process,
    as for a background build that failed)."""
    key = _key(machine)
    if key in _FAILED:
        return _LIBRARIES.get(key)
    try:
        return library(machine, wait=True)
    except BuildError as exc:
        _failed(machine, key, exc)
        return None


def loaded(machine: Machine) -> "NativeLibrary | None":
    """The machine's library if this process has loaded it, else None (no build)."""
    return _LIBRARIES.get(_key(machine))


def building() -> list:
    """The background builds running now (their threads)."""
    return list(_BUILDING.values())


def clear() -> None:
    """Forget the loaded libraries (the files on disk stay)."""
    with _lock:
        _LIBRARIES.clear()
        _FAILED.clear()
