"""The compiled closed-form solve: :func:`reconkin.ik.closed_form.solve` in C.

One shared library (:mod:`reconkin.ik.closed_csource`) serves every machine: what a
machine's solve needs is packed into a *block* of doubles (:func:`block`, made once
per machine and task, kept with its closed form), read by the library. The library
is compiled once and kept on disk (:mod:`reconkin.native.kernel_cache`), then
loaded in every later process; without a C compiler (or when the build fails: one
warning line per process) the NumPy solve is used.
"""

from __future__ import annotations

import ctypes
import threading
import warnings

import numpy as np

from ..compiled_state import compiled, on_forget
from ..errors import BuildError, MachineError
from ..model import MachineModel as Machine
from ..support.display import one_line
from .closed_csource import BLOCK, SLOTS, SOURCE

__all__ = ["library", "block", "solve", "nearest"]

_KINDS = {"arm": 0, "position": 1, "five-axis": 2}
_CASES = {"RR": 0, "RT": 1, "TR": 2, "TT": 3}
_SUBS = {"full": 0, "a0": 1, "s0": 2, "c0": 3}
_LOCK = threading.Lock()
_STATE: dict = {}


def library() -> ctypes.CDLL:
    """The compiled closed form, built on first use (cached on disk), loaded once
    per process.

    Raises
    ------
    BuildError
        No C compiler, or the build failed.
    """
    with _LOCK:
        if "lib" not in _STATE:
            from ..native.kernel_cache import find_compiler, opened_library
            with opened_library(SOURCE, find_compiler(),
                                extra_flags=("-fno-math-errno",)) as opened:
                lib = opened.cdll("rk_closed", "rk_closed_nearest")
            p = ctypes.c_void_p
            lib.rk_closed.argtypes = [p, ctypes.c_long, p, p, p, p, p, p]
            lib.rk_closed.restype = None
            d = ctypes.c_double
            lib.rk_closed_nearest.argtypes = [p, p, p, p, p, p, d, d, d, p, p]
            lib.rk_closed_nearest.restype = ctypes.c_int
            _STATE["lib"] = lib
        return _STATE["lib"]


def _forget() -> None:
    with _LOCK:
        _STATE.pop("failed", None)


on_forget(_forget)


def _rows34(T: "np.ndarray | None") -> np.ndarray:
    return np.eye(4)[:3].ravel() if T is None else np.asarray(T)[:3].ravel()


def block(machine: Machine, cf) -> np.ndarray:
    """The doubles the library reads for ``machine`` solved by ``cf``
    (:data:`reconkin.ik.closed_csource.BLOCK` gives the offsets), read-only."""
    b = np.zeros(BLOCK["size"])
    b[BLOCK["kind"]] = _KINDS[cf.kind]
    b[BLOCK["n"]] = machine.n
    pos = cf.positioner
    if pos is not None:
        b[BLOCK["case"]], b[BLOCK["sub"]] = _CASES[pos.case], _SUBS[pos.sub]
        b[BLOCK["degree"]], b[BLOCK["L"]] = pos.degree, pos.L
        b[BLOCK["lo"]], b[BLOCK["hi"]] = pos.span
        b[BLOCK["c3"]:BLOCK["c3"] + 3] = pos.c3
    for i, r in enumerate(machine.dh[:6]):
        k = BLOCK["rows"] + 6 * i
        b[k:k + 6] = (float(r.rot), r.theta, r.d, r.a, r.ca, r.sa)
    base, tool = compiled(machine).frames
    for key, T in (("base", base), ("tool", tool),
                   ("base_inv", None if base is None else np.linalg.inv(base)),
                   ("tool_inv", None if tool is None else np.linalg.inv(tool))):
        b[BLOCK[key]:BLOCK[key] + 12] = _rows34(T)
    if cf.kind == "five-axis":
        P0, P1, P2 = cf.axes
        b[BLOCK["a"]], b[BLOCK["b"]] = cf.rot
        b[BLOCK["P0"]:BLOCK["P0"] + 9] = P0
        b[BLOCK["P1"]:BLOCK["P1"] + 9] = P1
        b[BLOCK["u"]:BLOCK["u"] + 3] = np.reshape(P2, (3, 3))[:, 2]
    b.flags.writeable = False
    return b


def _usable(required: bool) -> bool:
    """Whether the library can be had: with ``required``, BuildError when not;
    else False (one warning line the first time in the process)."""
    from ..native.compiler import available
    if required:
        library()
        return True
    if not available() or "failed" in _STATE:
        return False
    try:
        library()
    except (BuildError, MachineError) as exc:
        with _LOCK:
            if "failed" not in _STATE:
                _STATE["failed"] = True
                warnings.warn(f"reconkin: no compiled closed form "
                              f"({one_line(str(exc), 200)}); the NumPy solve runs instead",
                              RuntimeWarning, stacklevel=4)
        return False
    return True


def _block(machine: Machine, cf) -> np.ndarray:
    """The block of ``machine`` and ``cf``, made once and kept with its closed form."""
    state = compiled(machine).part("closed", dict)
    key = ("block", cf.task)
    blk = state.get(key)
    return blk if blk is not None else state.setdefault(key, block(machine, cf))


def nearest(machine: Machine, cf, T: np.ndarray, q0, ctx, slack: float, tol_p: float,
            tol_a: float) -> "tuple | None | bool":
    """The solution of ``T`` (4×4) within the limits nearest to ``q0`` in one call
    of the library (:func:`reconkin.ik.branches.nearest_closed`): ``(q, (position,
    angle))``, None when there is none, False when the library cannot be had."""
    if not _usable(False):
        return False
    blk = _block(machine, cf)
    Tc = np.ascontiguousarray(T, dtype=float)
    c = None if q0 is None else np.ascontiguousarray(q0, dtype=float)
    q, res = np.empty(machine.n), np.empty(2)
    if not library().rk_closed_nearest(blk.ctypes.data, Tc.ctypes.data,
                                       None if c is None else c.ctypes.data,
                                       ctx.lo.ctypes.data, ctx.hi.ctypes.data,
                                       ctx.col_scale.ctypes.data, slack, tol_p, tol_a,
                                       q.ctypes.data, res.ctypes.data):
        return None
    return q, (float(res[0]), float(res[1]))


def solve(machine: Machine, cf, Tt: np.ndarray, hint=None, required: bool = False,
          residuals: bool = False):
    """:func:`reconkin.ik.closed_form.solve` by the library: ``(Q, ok, free)`` (with
    ``residuals``, also the (N, K, 2) position and angle residuals of each candidate
    by the library's forward kinematics, ∞ for none), or None when the library
    cannot be had and ``required`` is False."""
    if not _usable(required):
        return None
    blk = _block(machine, cf)
    T = np.ascontiguousarray(Tt, dtype=float)
    N, n, S = len(T), machine.n, SLOTS[_KINDS[cf.kind]]
    H = None if hint is None else np.ascontiguousarray(hint, dtype=float)
    Q = np.zeros((N, S, n))
    ok = np.zeros((N, S), dtype=np.uint8)
    free = np.zeros(N, dtype=np.uint8)
    res = np.empty((N, S, 2))
    library().rk_closed(blk.ctypes.data, N, T.ctypes.data,
                        None if H is None else H.ctypes.data, Q.ctypes.data,
                        ok.ctypes.data, free.ctypes.data, res.ctypes.data)
    out = Q, ok.astype(bool), free.astype(bool)
    return (*out, res) if residuals else out
