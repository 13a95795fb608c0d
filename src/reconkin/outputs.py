"""Memory for large batch outputs: a fresh array, or the memory of a freed one.

A batch of 10^6 Jacobians of a 6-joint machine is a 288 MB array. Allocated afresh,
its pages are mapped and zeroed by the operating system as the kernel first writes
them, which costs about as much as computing the Jacobians. So when a batch output
of :data:`RECYCLE_BYTES` or more is freed (the array and every view of it gone), its
memory is kept as the *spare*, and the next batch output of exactly the same size
is made in it: a loop such as ``for Q in sweeps: J = m.jacobian_batch(Q)`` maps its
memory once. The kernels write a recycled output with streaming stores, as they do
a caller's ``out=``.

At most one spare is kept, and it is freed before any allocation of another size,
so a batch never needs more memory than without the spare. While the program is
idle, the spare holds the size of its last large batch output; :func:`release`
returns it to the system. The array returned is an ordinary writeable NumPy array
(its ``base`` is the holder that gives the memory back when the last reference to
it goes).

Examples
--------
>>> import numpy as np
>>> from reconkin import outputs
>>> a, recycled = outputs.empty((2048, 6, 6))      # 576 kB: below RECYCLE_BYTES
>>> a.shape, recycled
((2048, 6, 6), False)
>>> outputs.release()
"""

from __future__ import annotations

import numpy as np

__all__ = ["RECYCLE_BYTES", "empty", "release", "spare_bytes"]

#: Batch outputs of at least this many bytes are recycled (smaller ones are left to
#: the C library's allocator, which reuses small blocks by itself).
RECYCLE_BYTES = 8 << 20

#: nbytes -> the spare's raw memory (at most one entry; ``dict.pop`` hands a spare to
#: one caller only, whatever the threads).
_SPARE: dict[int, np.ndarray] = {}


class _Holder:
    """The base of a recycled output: owns the raw memory and, when the last array
    using it goes, makes it the spare. It cannot be copied or pickled (a copy would
    share or misname the memory); the arrays made from it can."""

    __slots__ = ("_raw", "_shape", "_typestr")

    def __init__(self, raw: np.ndarray, shape: tuple, typestr: str):
        self._raw, self._shape, self._typestr = raw, shape, typestr

    @property
    def __array_interface__(self) -> dict:
        return {"shape": self._shape, "typestr": self._typestr, "version": 3,
                "data": (self._raw.ctypes.data, False)}

    def __reduce__(self):
        raise TypeError("the memory holder of a reconkin batch output cannot be copied "
                        "or pickled; copy or pickle the array itself")

    def __copy__(self):
        self.__reduce__()

    def __deepcopy__(self, memo):
        self.__reduce__()

    def __del__(self):
        raw = getattr(self, "_raw", None)       # None: interrupted in __init__
        if raw is None:
            return
        try:
            _SPARE.clear()
            _SPARE[raw.nbytes] = raw
        except Exception:                  # pragma: no cover - interpreter shutdown
            pass


def empty(shape: tuple, dtype=np.float64) -> tuple[np.ndarray, bool]:
    """An uninitialised C-contiguous array of ``shape`` and ``dtype``, and whether its
    memory is recycled (its pages mapped already: write it with streaming stores).

    Outputs below :data:`RECYCLE_BYTES` are plain :func:`numpy.empty` arrays.
    """
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    if nbytes < RECYCLE_BYTES:
        return np.empty(shape, dtype), False
    raw = _SPARE.pop(nbytes, None)
    recycled = raw is not None
    if not recycled:
        _SPARE.clear()                     # a spare of another size: freed first
        raw = np.empty(nbytes, np.uint8)
    return np.asarray(_Holder(raw, tuple(shape), dtype.str)), recycled


def release() -> None:
    """Free the spare (the memory kept from the last large batch output)."""
    _SPARE.clear()


def spare_bytes() -> int:
    """Bytes held by the spare now (0 when there is none)."""
    return sum(_SPARE)
