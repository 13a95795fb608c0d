"""Recycled batch outputs (reconkin.outputs) and the split across cores (reconkin.parallel)."""

import os
import shutil
import signal
import threading
import time

import numpy as np
import pytest

import reconkin
from reconkin import kernels, outputs, parallel

needs_cc = pytest.mark.skipif(not (shutil.which("cc") or shutil.which("gcc")),
                              reason="no C compiler (cc or gcc) on PATH")

BACKENDS = ["numpy", pytest.param("c", marks=needs_cc)]


@pytest.fixture
def pa10():
    outputs.release()
    yield reconkin.load("pa10-6c")
    outputs.release()


def big_rows(m):
    """Rows of a Jacobian batch just above the recycling threshold."""
    return outputs.RECYCLE_BYTES // (8 * 6 * m.n) + 7


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_freed_output_is_recycled_and_the_next_batch_is_right(pa10, backend):
    N = big_rows(pa10)
    Q1, Q2 = kernels.sample_poses(pa10, N, seed=1), kernels.sample_poses(pa10, N, seed=2)
    J = pa10.jacobian_batch(Q1, backend=backend)
    address = J.ctypes.data
    assert J.flags.c_contiguous and J.flags.writeable and J.dtype == np.float64
    del J
    assert outputs.spare_bytes() == N * 6 * pa10.n * 8
    J2 = pa10.jacobian_batch(Q2, backend=backend)
    assert J2.ctypes.data == address and outputs.spare_bytes() == 0
    ref = kernels.jacobian_batch(pa10, Q2[::97], backend="reference")
    assert kernels.relative_error(J2[::97], ref) < 1e-12
    assert np.array_equal(J2[-3:], kernels.jacobian_batch(pa10, Q2[-3:], backend=backend))


def test_a_view_or_the_base_kept_alive_keeps_the_memory(pa10):
    N = big_rows(pa10)
    Q1, Q2 = kernels.sample_poses(pa10, N, seed=3), kernels.sample_poses(pa10, N, seed=4)
    for keep in (lambda J: J[5], lambda J: J.base, lambda J: memoryview(J)):
        J = pa10.jacobian_batch(Q1, backend="numpy")
        kept, first = keep(J), J[5].copy()
        address = J.ctypes.data
        del J
        assert outputs.spare_bytes() == 0
        J2 = pa10.jacobian_batch(Q2, backend="numpy")
        assert J2.ctypes.data != address
        assert np.array_equal(np.asarray(pa10.jacobian_batch(Q1[5:6], backend="numpy"))[0],
                              first)
        if isinstance(kept, np.ndarray) and kept.shape == first.shape:
            assert np.array_equal(kept, first)           # untouched by the second batch
        del kept, J2


def test_another_size_frees_the_spare_first_and_release_frees_it(pa10):
    N = big_rows(pa10)
    del_me = pa10.fkine_batch(kernels.sample_poses(pa10, 3 * N, seed=5), backend="numpy")
    del del_me
    assert outputs.spare_bytes() == 3 * N * 16 * 8
    J = pa10.jacobian_batch(kernels.sample_poses(pa10, N, seed=6), backend="numpy")
    assert outputs.spare_bytes() == 0                     # freed, not kept beside J
    del J
    assert outputs.spare_bytes() > 0
    outputs.release()
    assert outputs.spare_bytes() == 0


def test_small_outputs_are_plain_arrays():
    a, recycled = outputs.empty((10, 6, 6))
    assert not recycled and a.base is None and a.flags.owndata


def test_the_memory_check_frees_the_spare_rather_than_refuse(pa10, monkeypatch):
    N = big_rows(pa10)
    J = pa10.jacobian_batch(kernels.sample_poses(pa10, N, seed=7), backend="numpy")
    del J
    spare = outputs.spare_bytes()
    assert spare
    calls = []

    def available():                          # the spare is all that is left
        calls.append(outputs.spare_bytes())
        return 1 << 30 if not outputs.spare_bytes() else 1 << 20
    monkeypatch.setattr("reconkin.poses.available_memory", available)
    monkeypatch.setattr("reconkin.poses.MEMORY_CHECK_BYTES", 1)
    J = pa10.jacobian_batch(kernels.sample_poses(pa10, N + 1, seed=8), backend="numpy")
    assert J.shape == (N + 1, 6, 6) and calls[0] == spare and 0 in calls


# --- the split across cores -----------------------------------------------------------------

def test_shares_cover_the_rows_once():
    for N in (0, 1, 5, 10, 10 ** 5 + 3):
        for parts in (1, 2, 3, 8):
            got = parallel.shares(N, parts)
            assert sum(r for _s, r in got) == N and len(got) <= parts
            assert all(s == sum(r for _t, r in got[:i]) for i, (s, _r) in enumerate(got))


def test_run_calls_every_share_and_uses_threads():
    seen, names = [], set()

    def work(start, rows):
        seen.append((start, rows))
        names.add(threading.current_thread().name)
    parallel.run(work, 1000, threads=3)
    assert sorted(seen) == parallel.shares(1000, 3) and len(names) >= 2


def test_an_interrupt_waits_for_the_other_shares():
    finished = []

    def work(start, rows):
        if start == 0:
            raise KeyboardInterrupt
        time.sleep(0.3)
        finished.append(start)
    with pytest.raises(KeyboardInterrupt):
        parallel.run(work, 10, threads=2)
    assert finished == [5]                    # the worker was done before the raise


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_gets_new_workers():
    parallel.run(lambda s, r: None, 10, threads=2)        # the parent's pool exists
    pid = os.fork()
    if pid == 0:                                          # pragma: no cover - child
        signal.alarm(20)
        try:
            done = []
            parallel.run(lambda s, r: done.append(s), 10, threads=2)
            os._exit(0 if sorted(done) == [0, 5] else 1)
        except BaseException:
            os._exit(3)
    _pid, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_split_batch_equals_the_single_calls(pa10, backend):
    from reconkin import native
    N = native.THREAD_ROWS + 11
    Q = kernels.sample_poses(pa10, N, seed=9)
    J = pa10.jacobian_batch(Q, backend=backend)
    rows = [0, N // 2 - 1, N // 2, N // 2 + 1, N - 1]
    ref = np.array([pa10.jacobian(Q[i], backend="reference") for i in rows])
    assert kernels.relative_error(J[rows], ref) < 1e-12
