"""Memory for large batch outputs: a fresh array, or the memory of a freed one.

A batch of 10^6 Jacobians of a 6-joint machine is a 288 MB array. Allocated afresh,
its pages are mapped and zeroed by the operating system as the kernel first writes
them, which costs about as much as computing the Jacobians. So the memory of the
last batch output of :data:`RECYCLE_BYTES` or more is kept, and once that output is
freed (the array, every view of it and its ``base`` gone) the next batch output of
exactly the same size is made in it: a loop such as
``for Q in sweeps: J = m.jacobian_batch(Q)`` maps its memory once. The kernels write
a recycled output with streaming stores, as they do a caller's ``out=``.

Whether the memory is free is read from its reference count: every array that
shows it, and every object exporting it (a view, a ``memoryview``, ``J.base``),
holds a reference to it; no code runs when an output is freed. At most one such
memory is kept; an idle one is freed before an output of another size is allocated
(:func:`expect`), and before the memory check refuses a batch. While the program is
idle it holds the size of its last large batch output (:func:`spare_bytes`);
:func:`release` returns it to the system.

A large result is an ordinary writeable NumPy array whose memory is ``J.base`` (a
``uint8`` array); like any view, it cannot be resized in place (``J.resize``), which
:func:`numpy.resize` or a copy does instead.

Examples
--------
>>> import numpy as np
>>> from reconkin.support import outputs
>>> a, recycled = outputs.empty((2048, 6, 6))      # 576 kB: below RECYCLE_BYTES
>>> a.shape, recycled
((2048, 6, 6), False)
>>> outputs.release()
"""

from __future__ import annotations

import sys

import numpy as np

__all__ = ["RECYCLE_BYTES", "empty", "expect", "release", "spare_bytes"]

#: Batch outputs of at least this many bytes are recycled (smaller ones are left to
#: the C library's allocator, which reuses small blocks by itself).
RECYCLE_BYTES = 8 << 20

#: nbytes -> the memory of the last large batch output (at most one entry), in use
#: or idle.
_KEPT: dict[int, np.ndarray] = {}


def _references_when_idle() -> int:
    """What :func:`sys.getrefcount` reports for a kept memory that no array uses, read
    in code of the same shape as :func:`empty` and :func:`_idle` (the dictionary's
    reference, the local name's and the argument's, as far as this interpreter
    counts them)."""
    kept = {0: np.empty(1, np.uint8)}
    raw = kept.get(0)
    return sys.getrefcount(raw)


_IDLE_REFS = _references_when_idle()
#: Recycling relies on reference counts that tell every user; an interpreter
#: without the GIL (free-threaded CPython) allocates every output afresh.
_RECYCLE = getattr(sys, "_is_gil_enabled", lambda: True)()


def _idle(nbytes: int) -> bool:
    raw = _KEPT.get(nbytes)
    return raw is not None and sys.getrefcount(raw) <= _IDLE_REFS


def empty(shape: tuple, dtype=np.float64) -> tuple[np.ndarray, bool]:
    """An uninitialised batch output, in recycled memory where there is some.

    Parameters
    ----------
    shape : tuple of int
        The output's shape, e.g. ``(N, 6, n)`` for N Jacobians.
    dtype : numpy dtype, default float64

    Returns
    -------
    out : ndarray of ``shape`` and ``dtype``, C-contiguous
        A plain :func:`numpy.empty` array below :data:`RECYCLE_BYTES`; else a view of
        the kept memory (its ``base``).
    recycled : bool
        Whether the memory was an earlier output's (its pages are mapped already:
        write it with streaming stores).
    """
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    if nbytes < RECYCLE_BYTES or not _RECYCLE:
        return np.empty(shape, dtype), False
    raw = _KEPT.get(nbytes)
    # in use unless only the dictionary, ``raw`` here and the argument refer to it;
    # another thread checking meanwhile sees this ``raw`` too, and allocates
    if raw is not None and sys.getrefcount(raw) <= _IDLE_REFS:
        return raw.view(dtype).reshape(shape), True
    raw = None                         # not counted as a user by expect()
    expect(nbytes)
    raw = np.empty(nbytes, np.uint8)
    _KEPT.clear()                      # one in use stays with its arrays
    _KEPT[nbytes] = raw
    return raw.view(dtype).reshape(shape), False


def expect(nbytes: int | None = None) -> None:
    """Free the kept memory now if no array uses it and it is not of ``nbytes``.

    Called before a batch's first allocation (the conversion of its joint values), so
    that the kept memory never adds to a batch's peak.

    Parameters
    ----------
    nbytes : int, optional
        The size of the output about to be made in :func:`empty`; None: an output
        made elsewhere (a float32 result), so an idle kept memory of any size is freed.
    """
    for size in list(_KEPT):
        if size != nbytes and _idle(size):
            _KEPT.pop(size, None)


def release() -> None:
    """Stop keeping the memory of the last large batch output (freed if idle)."""
    _KEPT.clear()


def spare_bytes() -> int:
    """Bytes kept now that no array uses (0 when there are none)."""
    return sum(size for size in list(_KEPT) if _idle(size))
