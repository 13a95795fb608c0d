"""Every public call gives the serial result from any number of threads on one machine.

Eight threads call the same entry point of the same (fresh) Machine object at once,
released together by a barrier so that they overlap, and every result is compared
bit for bit with the results of the same calls made one after another on another
object of the same machine.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

import reconkin
from reconkin.ik import compiled
from reconkin.path import follow

THREADS = 8
NAME = "pa10-6c"


def _in_threads(call, work: list) -> list:
    """``[[call(x) for x in part] for part in work]``, one thread per part, started
    together; an exception in a thread is raised here."""
    barrier = threading.Barrier(len(work))
    results: list = [None] * len(work)
    errors: list = []

    def run(k):
        try:
            barrier.wait()
            results[k] = [call(x) for x in work[k]]
        except BaseException as exc:                       # pragma: no cover
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(work))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return results


def _flat(value) -> list:
    """The arrays and numbers of a result, in order (for an exact comparison)."""
    if isinstance(value, (tuple, list)):
        return [x for v in value for x in _flat(v)]
    if hasattr(value, "__dataclass_fields__"):
        return _flat([getattr(value, f) for f in value.__dataclass_fields__])
    return [np.asarray(value)]


def _differences(make_call, work: list, rtol: float = 0.0) -> list:
    """The threaded results of ``make_call(machine)`` over ``work`` against the
    serial ones, each call on its own fresh machine object: equal, or within
    ``rtol`` of the largest entry (the kernels of ``backend="auto"`` are compiled in
    the background, so a later call may be served by C where an earlier one was by
    NumPy: the same to rounding). Returns the (thread, call) of every result that
    differs, with both values."""
    serial_call = make_call(reconkin.load(NAME))
    serial = [[serial_call(x) for x in part] for part in work]
    threaded = _in_threads(make_call(reconkin.load(NAME)), work)
    assert len(threaded) == len(serial) == THREADS
    return [(k, i, a, b) for k, (got, want) in enumerate(zip(threaded, serial))
            for i, (g, w) in enumerate(zip(got, want, strict=True))
            for a, b in zip(_flat(g), _flat(w), strict=True) if not _same(a, b, rtol)]


def _same(a: np.ndarray, b: np.ndarray, rtol: float) -> bool:
    """Equal (NaN equal to NaN), or within ``rtol`` of the largest finite entry."""
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if rtol and a.dtype.kind == "f":
        scale = np.abs(b[np.isfinite(b)]).max(initial=1.0)
        return bool(np.allclose(a, b, rtol=0, atol=rtol * scale, equal_nan=True))
    return bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))


def _joint_values(count: int, seed: int) -> np.ndarray:
    m = reconkin.load(NAME)
    lim = np.where(np.isfinite(m.limits), m.limits, np.pi * np.sign(m.limits))
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], (count, m.n))


def _targets(count: int, seed: int) -> np.ndarray:
    """Reachable targets, and every fourth one out of reach (restarts)."""
    Ts = reconkin.load(NAME).fkine_batch(_joint_values(count, seed))
    Ts[::4, :3, 3] *= 3.0
    return Ts


def _parts(items, per: int) -> list:
    return [items[k * per:(k + 1) * per] for k in range(THREADS)]


BACKENDS = ["c", "reference"] if compiled.available() else ["reference"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_ikine_from_threads_equals_serial(backend):
    per = 40 if backend == "c" else 4
    assert _differences(lambda m: (lambda T: m.ikine(T, backend=backend)),
                        _parts(_targets(THREADS * per, 1), per)) == []


@pytest.mark.parametrize("backend", BACKENDS)
def test_ikine_batch_from_threads_equals_serial(backend):
    per, rows = (3, 40) if backend == "c" else (1, 8)
    Ts = _targets(THREADS * per * rows, 2).reshape(THREADS * per, rows, 4, 4)
    assert _differences(lambda m: (lambda T: m.ikine_batch(T, backend=backend)),
                        _parts(Ts, per)) == []


@pytest.mark.parametrize("backend", BACKENDS)
def test_follow_from_threads_equals_serial(backend):
    poses = 200 if backend == "c" else 5
    Q = np.linspace(_joint_values(1, 3)[0], _joint_values(1, 4)[0], poses * THREADS)
    paths = reconkin.load(NAME).fkine_batch(Q).reshape(THREADS, 1, poses, 4, 4)
    assert _differences(lambda m: (lambda P: follow(m, P, backend=backend)),
                        [list(p) for p in paths]) == []


@pytest.mark.parametrize("name", ["fkine", "jacobian", "manipulability",
                                  "condition_number", "sigma_min", "singular_values"])
def test_one_pose_calls_from_threads_equal_serial(name):
    per = 50
    assert _differences(lambda m: getattr(m, name),
                        _parts(_joint_values(THREADS * per, 5), per), rtol=1e-12) == []


@pytest.mark.parametrize("name", ["fkine_batch", "jacobian_batch", "manipulability",
                                  "condition_number"])
def test_batches_from_threads_equal_serial(name):
    per, rows = 4, 50
    Q = _joint_values(THREADS * per * rows, 6).reshape(THREADS * per, rows, -1)
    assert _differences(lambda m: getattr(m, name), _parts(Q, per), rtol=1e-12) == []


def test_large_batches_from_threads_never_share_an_output():
    """Batches of 8 MB and more recycle the memory of a freed result: eight threads
    making and dropping them at once, each result its own until it is dropped (a
    copy is taken while it is alive)."""
    per, rows = 3, 30000                          # 30000 * 6 * 6 * 8 bytes = 8.6 MB
    Q = _joint_values(THREADS * per * rows, 7).reshape(THREADS * per, rows, -1)
    assert _differences(lambda m: (lambda x: m.jacobian_batch(x).copy()), _parts(Q, per),
                        rtol=1e-12) == []


@pytest.mark.parametrize("backend", BACKENDS)
def test_machine_pickles_and_copies_after_calls(backend):
    """A machine that has solved (its compiled solver loaded, its placements kept)
    still pickles and deep-copies, and the copy gives the original's answers."""
    import copy
    import pickle

    m = reconkin.load(NAME)
    targets = _targets(3, seed=5)
    want = [m.ikine(T, backend=backend) for T in targets]
    m.manipulability(np.zeros(m.n))
    for other in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m)):
        assert other == m
        got = [other.ikine(T, backend=backend) for T in targets]
        for g, w in zip(got, want):
            assert np.array_equal(g.q, w.q) and g.success == w.success
