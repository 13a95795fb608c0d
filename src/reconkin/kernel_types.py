"""The kernel objects: one generated or compiled kernel of one machine, run one pose or N.

:class:`Kernel` is what every kernel offers (its kind, method, frame, output shape,
operation count, and ``evaluate``/``single``); :class:`NumpyKernel` runs the
Python/NumPy source generated from the symbolic model (:mod:`reconkin.codegen`),
:class:`CKernel` a compiled kernel of :mod:`reconkin.native`. Which kernel runs, the
process cache and the checks against the reference are in :mod:`reconkin.kernels`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from .model import MachineModel as Machine
from .poses import DEFAULT_CHUNK

if TYPE_CHECKING:  # pragma: no cover
    from .codegen import KernelForm

__all__ = ["Kernel", "NumpyKernel", "CKernel"]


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

    def __init__(self, form: "KernelForm", source: str) -> None:
        self.kind, self.method, self.frame = form.kind, form.method, form.frame
        self.n, self.shape = form.n, form.shape
        self.counts = form.operations()
        self.operations = self.counts.total
        self.source = source

    @classmethod
    def _blank(cls, kind: str, method: str | None, frame: str | None, n: int) -> "Kernel":
        """A kernel object without a symbolic form (the compiled kernels)."""
        self = cls.__new__(cls)
        self.kind, self.method, self.frame, self.n = kind, method, frame, n
        self.shape = (4, 4) if kind == "fkine" else (6, n)
        return self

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

    def __init__(self, form: "KernelForm") -> None:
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
    """A compiled kernel of :mod:`reconkin.native`: C generated from
    :mod:`reconkin.kinematics` (no SymPy), one library per DH table, cached on disk;
    batches through ctypes (threads for large N), single calls through its CPython
    extension when the headers were found."""

    backend = "c"

    @classmethod
    def of(cls, machine: Machine, kind: str, method: str, frame: str,
           library: "object | None" = None) -> "CKernel":
        from . import native
        lib = library if library is not None else native.library(machine)
        name = next(k for k, v in native.KERNELS.items()
                    if v == ((kind, None, None) if kind == "fkine" else (kind, method, frame)))
        self = cls._blank(kind, None if kind == "fkine" else method,
                          None if kind == "fkine" else frame, machine.n)
        self._counts = lib.counts[name]
        self.operations = int(self._counts["total"])
        self.library_path = lib.path
        self.source = lib.path.with_suffix(".c")
        self._lib, self._name = lib, name
        self.checked_before = name in lib.checked
        self._one = lib.one[name]
        self._fast = getattr(lib.extension, name, None) if lib.extension is not None else None
        return self

    @property
    def counts(self):
        """The operation counts of the kernel's C
        (:func:`reconkin.symbolic.opcount.compiled`)."""
        from .symbolic.opcount import compiled
        return compiled(self._counts)

    def record_checked(self) -> None:
        """Note in its library that this kernel agreed with the reference
        (:meth:`reconkin.native.NativeLibrary.record_checked`)."""
        self._lib.record_checked(self._name)

    def evaluate(self, Q: np.ndarray, out: np.ndarray, chunk: int = DEFAULT_CHUNK, *,
                 reused: bool = False) -> None:
        """As :meth:`Kernel.evaluate`; ``reused``: ``out`` is the caller's buffer, whose
        pages are mapped already, so a large output is streamed past the cache (for a
        fresh one, whose pages the system zeroes as they are first written, ordinary
        stores are faster)."""
        self._lib.evaluate(self._name, Q, out, stream=reused)

    def single(self, machine: Machine, q: Sequence[float] | np.ndarray) -> np.ndarray:
        fast = self._fast
        if fast is not None:
            r = fast(q)
            if r is not None:
                return r
        q = machine.check_q(q)                 # names what is wrong, or converts
        out = np.empty(self.shape)
        if self._one(np.ascontiguousarray(q).ctypes.data, out.ctypes.data):
            machine.check_q(q)                 # pragma: no cover - checked above
        return out


