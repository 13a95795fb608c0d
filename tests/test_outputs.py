"""Recycled batch outputs (reconkin.support.outputs) and batches split across cores."""

import shutil
import signal

import numpy as np
import pytest

import reconkin
from reconkin import kernels
from reconkin.support import outputs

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
        return (1 << 30 if not outputs.spare_bytes() else 1 << 20), "MemAvailable"
    monkeypatch.setattr("reconkin.support.memory.available", available)
    monkeypatch.setattr("reconkin.support.memory.MEMORY_CHECK_BYTES", 1)
    J = pa10.jacobian_batch(kernels.sample_poses(pa10, N, seed=8), backend="numpy")
    assert J.shape == (N, 6, 6) and calls[0] == spare and 0 in calls


def test_copies_of_the_memory_are_independent(pa10):
    """``J.base`` copied or pickled is a copy: the next batch does not change it."""
    import copy
    import pickle
    N = big_rows(pa10)
    J = pa10.jacobian_batch(kernels.sample_poses(pa10, N, seed=10), backend="numpy")
    first = J.copy()
    copies = [pickle.loads(pickle.dumps(J.base)), copy.copy(J.base), copy.deepcopy(J.base),
              pickle.loads(pickle.dumps(J)), copy.deepcopy(J)]
    del J
    J2 = pa10.jacobian_batch(kernels.sample_poses(pa10, N, seed=11), backend="numpy")
    assert outputs.spare_bytes() == 0 and not np.array_equal(J2, first)
    for c in copies:
        assert np.array_equal(np.asarray(c).view(np.float64).reshape(first.shape), first)


def test_a_large_result_is_an_ordinary_array_over_its_base(pa10):
    """No code runs when a result is freed (a Ctrl-C there is never swallowed): the
    memory is the result's ``base``, whose references say whether it is in use."""
    N = big_rows(pa10)
    J = pa10.fkine_batch(kernels.sample_poses(pa10, 3 * N, seed=12), backend="numpy")
    assert J.base.dtype == np.uint8 and J.base.flags.owndata and J.base.nbytes == J.nbytes
    assert not hasattr(type(J.base), "__del__")
    assert np.resize(J, (2, 4, 4)).shape == (2, 4, 4)


def test_an_idle_memory_of_another_size_is_freed_before_the_batch_allocates(pa10,
                                                                             monkeypatch):
    """The kept memory is freed before a batch of another size converts its input or
    allocates a float32 result: the peak is that of a batch without it."""
    from reconkin import poses
    N = big_rows(pa10)
    seen = []
    real = poses.check_batch

    def check_batch(*args, **kwargs):           # where the input is converted
        seen.append(outputs.spare_bytes())
        return real(*args, **kwargs)
    monkeypatch.setattr(poses, "check_batch", check_batch)
    monkeypatch.setattr(kernels, "check_batch", check_batch)
    Q32 = kernels.sample_poses(pa10, N, seed=14).astype(np.float32)
    for call in (lambda: pa10.fkine_batch(Q32, backend="numpy"),
                 lambda: pa10.jacobian_batch(Q32, backend="numpy", dtype=np.float32)):
        J = pa10.jacobian_batch(kernels.sample_poses(pa10, 3 * N, seed=13), backend="numpy")
        del J
        assert outputs.spare_bytes()
        seen.clear()
        call()
        assert seen and seen[0] == 0


# --- the split across cores -----------------------------------------------------------------

INTERRUPTS = r"""
import signal, random, sys, numpy as np, reconkin
from reconkin import kernels, native
signal.signal(signal.SIGALRM, signal.default_int_handler)   # a Ctrl-C at any bytecode
m = reconkin.load(sys.argv[1])
N = native.THREAD_ROWS * 4
Q = kernels.sample_poses(m, N, seed=1)
ref = m.jacobian_batch(Q[::997], backend="reference")
m.jacobian_batch(Q, backend="c")
random.seed(3)
interrupted = 0
for trial in range(int(sys.argv[2])):
    try:
        signal.setitimer(signal.ITIMER_REAL, random.uniform(1e-5, 2e-3))
        J = m.jacobian_batch(Q, backend="c")
        signal.setitimer(signal.ITIMER_REAL, 0)     # disarmed, or it has fired
    except KeyboardInterrupt:
        interrupted += 1
    J = None
J = m.jacobian_batch(Q, backend="c")
assert kernels.relative_error(J[::997], ref) < 1e-12
print(interrupted)
"""


@needs_cc
@pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="needs setitimer")
def test_interrupts_at_any_point_of_split_batches_are_harmless():
    """A Ctrl-C landing anywhere in a batch split across threads (here an interval
    timer raising KeyboardInterrupt, hundreds of times) neither crashes, hangs, nor
    spoils a later batch: the threads live inside the C call."""
    import subprocess
    import sys
    run = subprocess.run([sys.executable, "-c", INTERRUPTS, "pa10-6c", "300"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert int(run.stdout) > 10                      # the interrupts did land


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_split_batch_equals_the_single_calls(pa10, backend):
    from reconkin import native
    N = native.THREAD_ROWS + 11
    Q = kernels.sample_poses(pa10, N, seed=9)
    J = pa10.jacobian_batch(Q, backend=backend)
    rows = [0, N // 2 - 1, N // 2, N // 2 + 1, N - 1]
    ref = np.array([pa10.jacobian(Q[i], backend="reference") for i in rows])
    assert kernels.relative_error(J[rows], ref) < 1e-12
