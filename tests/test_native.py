"""The compiled kernels' bad days: no headers, a damaged cache, an unwritable cache, no
HOME. Each is the documented fallback or one line, never a traceback or a wrong kernel."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import reconkin
from reconkin.native import kernel_cache
from reconkin import kernels, native
from reconkin.errors import MachineError
from reconkin.ik.compiled import available
from reconkin.jacobian import numeric_jacobian

pytestmark = pytest.mark.skipif(not available(), reason="no C compiler")


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(tmp_path / "cache"))
    kernels.clear_cache()
    yield tmp_path
    kernels.clear_cache()


def _close(a, b):
    return kernels.relative_error(np.asarray(a)[None], np.asarray(b)[None]) < 1e-12


def _python(code: str) -> subprocess.CompletedProcess:
    """``code`` run by a new interpreter in this environment, which must succeed."""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env=dict(os.environ))
    assert run.returncode == 0, run.stderr
    return run


def test_without_python_headers_single_calls_use_ctypes(fresh, monkeypatch):
    monkeypatch.setattr(native, "_python_flags", lambda: None)
    m = reconkin.load("pa10-6c")
    lib = native.library(m)
    assert lib.extension is None
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert _close(m.jacobian(q, backend="c"), numeric_jacobian(m, q))
    with pytest.raises(MachineError, match="must be finite"):
        m.jacobian([0, 0, np.inf, 0, 0, 0], backend="c")


def test_a_damaged_library_is_rebuilt_with_one_warning(fresh):
    """A later process finds the cached library damaged: one warning line, rebuilt,
    the right numbers."""
    m = reconkin.load("cnc-fig1b")
    path = native.library(m).path
    damaged = path.with_name("damaged")
    damaged.write_bytes(b"not a shared library")
    os.replace(damaged, path)         # a new file (the loaded one stays mapped, intact)
    code = ("import numpy as np, reconkin\n"
            "from reconkin import native\n"
            "m = reconkin.load('cnc-fig1b')\n"
            "lib = native.library(m)\n"
            "q = np.array([10.0, 20.0, 30.0, 0.4, 0.5, 0.6])\n"
            "J = m.jacobian(q, backend='c')\n"
            "print(float(abs(J - m.jacobian(q, backend='reference')).max()))\n")
    run = _python(code)
    assert float(run.stdout) <= 1e-9
    said = [line for line in run.stderr.splitlines() if "RuntimeWarning" in line]
    assert len(said) == 1 and "is damaged" in said[0] and "rebuilding" in said[0]
    assert path.read_bytes()[:4] == b"\x7fELF"


def test_an_unwritable_cache(fresh, monkeypatch):
    """A cache path below a file: one warning line, the kernels built in a private
    folder, the right numbers."""
    blocker = fresh / "file"
    blocker.write_text("")
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(blocker / "cache"))
    kernel_cache.forget_warnings()
    m = reconkin.load("pa10-6c")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        J = m.jacobian_batch(np.full((3, 6), 0.3), backend="c")
    assert _close(J[0], numeric_jacobian(m, np.full(6, 0.3)))
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and "cannot be made" in said[0] and "using" in said[0]


def test_a_failed_build_lets_the_reference_answer(fresh, tmp_path, monkeypatch):
    """auto warns once and the reference answers."""
    cc = tmp_path / "failing-cc"
    cc.write_text("#!/bin/sh\n[ \"$1\" = --version ] && echo fake && exit 0\nexit 1\n")
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setattr(kernels, "HOT_WORK", 0)
    m = reconkin.load("pa10-6c")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kernels.single_call_backend(m)
        for thread in native.building():
            thread.join()
        assert kernels.single_call_backend(m) == "reference"
        J = m.jacobian(np.full(6, 0.3))
    assert _close(J, numeric_jacobian(m, np.full(6, 0.3)))
    said = [w for w in caught if "could not be built" in str(w.message)]
    assert len(said) == 1 and "failed with status 1" in str(said[0].message)


def test_no_home(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("HOME", "RECONKIN_CACHE_DIR", "XDG_CACHE_HOME")}
    code = ("import numpy as np, reconkin; m = reconkin.load('cnc-fig1b'); "
            "print(m.jacobian_batch(np.zeros((2, 6)), backend='c').shape)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=300)
    assert run.returncode == 0 and "(2, 6, 6)" in run.stdout, run.stderr


@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b", "stanford", "iiwa14"])
def test_batches_equal_single_calls_to_the_sine_and_cosine_rounding(name):
    """A batch's sines and cosines come from the vectorized polynomial, a single call's
    from the C library: every kernel, every row, equal to a few ulps of the scale —
    for a block’s tail (N not a multiple of the block), angles beyond the polynomial's
    range (the C library then), an output that is not 16-byte aligned (copied) and one
    large enough to be streamed."""
    m = reconkin.load(name)
    lib = native.library(m)
    length = sum(abs(row.d) + abs(row.a) for row in m.dh)
    rng = np.random.default_rng(4)
    for N in (1, native.BLOCK_ROWS + 3, 70000):
        Q = rng.uniform(-3, 3, (N, m.n))
        Q[N // 2, :] *= 1e6                               # beyond the polynomial's range
        for k, (kind, _, _) in native.KERNELS.items():
            size = 16 if kind == "fkine" else 6 * m.n
            out = np.empty((N, size))
            lib.evaluate(k, Q, out, stream=True)       # streamed when large enough
            rows = range(N) if N < 100 else rng.integers(0, N, 300).tolist() + [N // 2]
            for i in rows:
                one = np.empty(size)
                assert lib.one[k](Q[i].ctypes.data, one.ctypes.data) == 0
                # the scale of the lengths the entries are sums of (a T joint adds q)
                scale = 1.0 + max(np.abs(one).max(), length + np.abs(Q[i]).max())
                assert np.abs(out[i] - one).max() <= 2e-15 * scale, (k, i)
    # an output that starts 8 bytes past a 16-byte boundary: the same rows, copied
    rows = native.STREAM_BYTES // (8 * 6 * m.n) + 5
    Q = rng.uniform(-3, 3, (rows, m.n))
    raw = np.empty(rows * 6 * m.n + 1)
    shifted = raw[1:] if raw.ctypes.data % 16 == 0 else raw[:-1]
    aligned = np.empty(rows * 6 * m.n)
    lib.evaluate("jvb", Q, shifted, stream=True)
    lib.evaluate("jvb", Q, aligned, stream=True)
    fresh = np.empty(rows * 6 * m.n)
    lib.evaluate("jvb", Q, fresh)
    assert shifted.ctypes.data % 16 == 8 and np.array_equal(shifted, aligned)
    assert np.array_equal(fresh, aligned)


def test_a_library_on_disk_serves_the_first_call_of_a_new_process(fresh):
    """A later process loads the library at its first call (no build, no waiting, no
    SymPy): the first ``m.jacobian(q)`` and ``m.fkine(q)`` come from the compiled
    kernels and equal the reference; a machine without a library on disk is answered
    by the reference and nothing is built for it."""
    native.library(reconkin.load("pa10-6c"))                 # built by an earlier process
    code = ("import sys, numpy as np, reconkin\n"
            "from reconkin import native\n"
            "from reconkin.jacobian import numeric_jacobian\n"
            "m, other = reconkin.load('pa10-6c'), reconkin.load('cnc-fig1b')\n"
            "q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])\n"
            "J = m.jacobian(q)\n"
            "print(native.loaded(m) is not None, not native.building())\n"
            "print(float(abs(J - numeric_jacobian(m, q)).max()))\n"
            "print(float(abs(m.fkine(q) - reconkin.transforms.fkine_all(m, q)[-1]).max()))\n"
            "other.jacobian(q)\n"
            "print(native.loaded(other) is None, not native.building())\n"
            "print('sympy' in sys.modules)\n")
    run = _python(code)
    lines = run.stdout.split("\n")
    assert lines[0] == "True True"
    assert float(lines[1]) <= 1e-9 and float(lines[2]) <= 1e-9
    assert lines[3] == "True True" and lines[4] == "False"
    assert run.stderr == ""


@pytest.mark.parametrize("spoil", ["garbled", "writable by others", "another library",
                                   "a link"])
def test_a_spoiled_index_is_not_followed(fresh, spoil):
    """The record that finds a library without its source is trusted as a library is:
    a garbled one, one that others can write, one naming a file that is not a library
    reconkin recorded, or a link, is not followed (nothing loaded, no traceback); the
    library is then found by its source as before."""
    m = reconkin.load("pa10-6c")
    path = native.library(m).path
    (index,) = path.parent.glob("rk_*.index")
    if spoil == "garbled":
        index.write_text("{not json")
    elif spoil == "writable by others":
        index.chmod(0o666)
    elif spoil == "another library":
        index.write_text('{"library": "rk_%s.so", "info": {}}' % ("0" * 32))
    else:
        target = index.with_name("elsewhere")
        os.replace(index, target)
        index.symlink_to(target)
    kernels.clear_cache()
    assert native.from_disk(m) is None and native.loaded(m) is None
    assert _close(m.jacobian(np.full(6, 0.3), backend="c"), numeric_jacobian(m, np.full(6, 0.3)))


_CHECKED = ("import numpy as np, reconkin; m = reconkin.load('pa10-6c'); "
            "m.jacobian_batch(np.zeros((2, 6)), backend='c'); "
            "k = reconkin.kernels.get_kernel(m, backend='c'); "
            "print(k.checked_before, sorted(reconkin.native.library(m).checked))")


def test_a_library_is_checked_against_the_reference_once(fresh):
    """The first process checks the kernel it uses and records it with the library's
    digest; a later one that loads the same file (its digest verified) does not
    check it again; a record whose digest is not the file's counts for nothing."""
    first = _python(_CHECKED).stdout.split()
    again = _python(_CHECKED).stdout.split()
    assert first[0] == "False" and "'jvb']" in first[-1]
    assert again[0] == "True"
    for index in (fresh / "cache").glob("rk_*.index"):
        text = index.read_text()
        digest = text.split('"digest": "')[1][:64]
        index.write_text(text.replace(digest, "0" * 64))
    assert _python(_CHECKED).stdout.split()[0] == "False"


def test_a_forged_check_record_is_not_followed(fresh):
    """An index whose list of checked kernels names what is not a kernel is ignored
    as a whole (the library is made from its source, and checked)."""
    _python(_CHECKED)
    for index in (fresh / "cache").glob("rk_*.index"):
        index.write_text(index.read_text().replace('"checked": ["jvb"]',
                                                   '"checked": ["jvb", "evil"]'))
    out = _python(_CHECKED).stdout.split()
    assert out[0] == "False"
