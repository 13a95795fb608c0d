"""Compiled kernels of one machine: built, cached on disk, loaded (no SymPy).

One shared library per DH table holds every kernel of the machine: the pose ``^0T_n``
(the product of eq. 1) and the geometric Jacobian of the origin of frame n by either
method (eq. 14–17 or 8–11) in either frame (eq. 21). Its C comes from
:mod:`reconkin.native.source` (the equations of :mod:`reconkin.kinematics` recorded
over C expressions): generating it takes milliseconds and needs no SymPy; compiling
it takes a fraction of a second, once: the library is kept on disk
(:mod:`reconkin.native.kernel_cache`) and loaded by every later process.

Two ways in:

* **batches** call ``rk_<kernel>_split`` through :mod:`ctypes` (which releases the
  GIL); from :data:`THREAD_ROWS` rows on, the C splits them across threads, one per
  core (:func:`reconkin.support.parallel.cores`), and joins them before it returns. A batch computes the sines and cosines of
  :data:`BLOCK_ROWS` rows at once with the branch-free polynomial of
  :func:`reconkin.codegen.sincos.c_sincos_source` (a loop the compiler vectorizes;
  about 1 ulp from the C library), then runs the straight-line kernel on each row;
  a large output whose pages are mapped already (the caller's ``out=``, or recycled
  memory, :mod:`reconkin.support.outputs`) is written with streaming stores;
* **single calls** go through a small CPython extension compiled into the same
  library when the Python and NumPy headers are found (``METH_FASTCALL``, the
  finiteness of q checked in C, a new NumPy array returned): a few hundred
  nanoseconds a call. Without the headers, single calls use ctypes.

Loading from disk at once: :func:`from_disk` finds a library built by an earlier
process without making its source, by a key cheap to compute (:func:`quick_key`: the
DH table, a digest of the code that writes the C, the compiler's file, the flags, the
processor) recorded beside the library when it was built or loaded, and loads it after
the checks of :func:`reconkin.native.kernel_index.indexed_library` (its SHA-256 digest, its
owner): a few milliseconds.

Building in the background: :func:`library` with ``wait=False`` returns the library
when it is loaded or on disk, and otherwise starts its build in a thread (the
compiler runs in a subprocess, so the GIL stays free) and returns None: the caller
answers with the reference meanwhile, so no call waits for a compiler.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.machinery
import importlib.util
import os
import re
import sys
import sysconfig
import threading
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..support.display import one_line
from ..errors import BuildError
from ..model import MachineModel as Machine
from .source import BLOCK_ROWS, KERNELS, source
from ..support.parallel import cores

__all__ = ["KERNELS", "BLOCK_ROWS", "NativeLibrary", "library", "loaded", "source",
           "THREAD_ROWS", "building", "from_disk", "quick_key"]

#: Batches of at least this many rows are split across threads (one per core).
THREAD_ROWS = 20000
#: A reused output of at least this many bytes is written with streaming stores.
STREAM_BYTES = 8 << 20

_lock = threading.RLock()
_LIBRARIES: dict[tuple, "NativeLibrary"] = {}
_BUILDING: dict[tuple, threading.Thread] = {}
_FAILED: dict[tuple, str] = {}
_LOOKED: set = set()                 # tables looked for on disk (from_disk)


def _table(machine: Machine) -> tuple:
    """What a library depends on: each row and its joint type's weights (eq. 3)."""
    return tuple((row, j.kind.weights) for row, j in zip(machine.dh, machine.joints))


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
        Operation counts of each kernel (:func:`reconkin.native.cemit.operation_count`).
    extension : module or None
        The CPython extension (single calls), when the headers were found.
    checked : frozenset of str
        The kernels (names of :data:`~reconkin.native.source.KERNELS`) already
        checked against the reference, by this process or, for this very file (its
        SHA-256 digest verified at the load), by an earlier one
        (:meth:`record_checked`).
    """

    def __init__(self, machine: Machine) -> None:
        from .kernel_cache import find_compiler, opened_library
        from .kernel_index import record, recorded_info
        self.n = machine.n
        text, module, self.counts = source(machine)
        compiler, flags = find_compiler(), _python_flags()
        with opened_library(text, compiler, extra_flags=_extra_flags(flags),
                            default_flags=OPT_FLAGS) as opened:
            self.path = opened.path
            self._load(opened, module, flags)
        self._quick = quick_key(machine, compiler, flags)
        before = recorded_info(self.path, self._quick)
        before = None if before is None else _index_info(before, self.path)
        self.checked = before[2] if before is not None and before[0] == module else frozenset()
        self._info = {"module": module, "counts": self.counts,
                      "checked": sorted(self.checked), "digest": _digest(self.path)}
        record(self.path, self._quick, self._info)

    @classmethod
    def indexed(cls, machine: Machine) -> "NativeLibrary | None":
        """The library of ``machine`` that an earlier :class:`NativeLibrary` built or
        loaded, found by its :func:`quick_key` and loaded (no source made); None when
        there is none.

        Raises
        ------
        BuildError
            No C compiler, or the library is found but cannot be loaded.
        """
        from .kernel_cache import find_compiler
        from .kernel_index import indexed_library
        flags = _python_flags()
        quick = quick_key(machine, find_compiler(), flags)
        with indexed_library(quick) as found:
            info = None if found is None else _index_info(found[1], found[0].path)
            if info is None:
                return None
            self = cls.__new__(cls)
            self.n, self.counts = machine.n, info[1]
            self.path = found[0].path
            self._load(found[0], info[0], flags)
            self.checked = info[2]
            self._quick = quick
            self._info = {"module": info[0], "counts": info[1],
                          "checked": sorted(info[2]), "digest": _digest(self.path)}
        return self

    def record_checked(self, name: str) -> None:
        """Note that kernel ``name`` agreed with the reference, in :attr:`checked` and
        in the library's index record, so that a later process that loads this file
        (the same SHA-256 digest) does not check it again."""
        from .kernel_index import record
        with _lock:
            if name in self.checked:
                return
            self.checked = self.checked | {name}
            self._info = {**self._info, "checked": sorted(self.checked)}
            record(self.path, self._quick, self._info)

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


def _extra_flags(python_flags: "list[str] | None") -> tuple[str, ...]:
    """The flags of a library beyond the optimisation level."""
    return (*MATH_FLAGS, *THREAD_FLAGS, *(python_flags or ()))


#: The modules whose code writes a library's C (their files' digest is part of its
#: :func:`quick_key`): read as files, not imported.
_WRITERS = ("native/__init__.py", "native/source.py", "native/cemit.py", "kinematics.py",
            "algebra.py", "transforms.py", "joint_types.py", "codegen/sincos.py")


@lru_cache(maxsize=1)
def _writers_digest() -> str:
    """SHA-256 of the code that writes a library's C, and of the Python and NumPy
    versions its extension is built for."""
    h = hashlib.sha256(f"{sys.version}\n{np.__version__}\n".encode())
    here = Path(__file__).resolve().parent.parent          # the reconkin package
    for name in _WRITERS:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def quick_key(machine: Machine, compiler: list[str],
              python_flags: "list[str] | None") -> str:
    """The machine's library's key of :func:`reconkin.native.kernel_index.quick_key`: its DH
    table and :func:`_writers_digest`, the compiler and the flags (no source made)."""
    from .kernel_index import quick_key as key
    return key([repr(_table(machine)), _writers_digest()], compiler,
               extra_flags=_extra_flags(python_flags), default_flags=OPT_FLAGS)


_MODULE = re.compile(r"rk_[0-9a-f]{20}")


def _digest(path: Path) -> str:
    """The SHA-256 digest recorded beside the library ``path`` (verified against the
    file when it was opened), "" when it cannot be read."""
    try:
        return (path.parent / f"{path.name}.sha256").read_text("ascii").split()[0]
    except (OSError, ValueError, IndexError):
        return ""


def _index_info(info: dict, path: Path) -> "tuple[str, dict, frozenset] | None":
    """``(module name, operation counts, kernels checked)`` from the info recorded
    with the library ``path``, None unless it is of the form :class:`NativeLibrary`
    records. The kernels checked count only for the file they were checked in (the
    digest recorded with them is that of ``path``)."""
    module, counts = info.get("module"), info.get("counts")
    checked = info.get("checked", [])
    if not (isinstance(checked, list) and all(name in KERNELS for name in checked)):
        return None
    digest = _digest(path)
    if not digest or info.get("digest") != digest:
        checked = []
    if not (isinstance(module, str) and _MODULE.fullmatch(module)
            and isinstance(counts, dict) and set(counts) == set(KERNELS)
            and all(isinstance(c, dict) and all(isinstance(k, str) and type(v) is int
                                                for k, v in c.items())
                    for c in counts.values())):
        return None
    return module, counts, frozenset(checked)


def from_disk(machine: Machine) -> "NativeLibrary | None":
    """The machine's library when it is loaded, or when an earlier process built it
    and it is on disk: loaded now, at once (no source made, no compiler run: a few
    milliseconds; looked for once per table in a process). None otherwise: nothing is
    built (see :func:`library` for that)."""
    key = _key(machine)
    lib = _LIBRARIES.get(key)
    if lib is not None or key in _LOOKED:
        return lib
    with _lock:
        if key in _LOOKED or key in _BUILDING:
            return _LIBRARIES.get(key)
        _LOOKED.add(key)
        try:
            lib = NativeLibrary.indexed(machine)
        except BuildError:              # no compiler, or not loadable: built as if missing
            return None
        if lib is not None:
            _LIBRARIES[key] = lib
        return lib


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
    from .compiler import available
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
        _LOOKED.clear()
