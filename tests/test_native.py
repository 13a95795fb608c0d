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
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env=dict(os.environ))
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) <= 1e-9
    said = [line for line in run.stderr.splitlines() if "could not be loaded" in line]
    assert len(said) == 1 and "rebuilt" in said[0]
    assert path.read_bytes()[:4] == b"\x7fELF"


def test_an_unwritable_cache(fresh, monkeypatch):
    """backend='c' says so in one line; auto warns once and the reference answers."""
    blocker = fresh / "file"
    blocker.write_text("")
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(blocker / "cache"))
    m = reconkin.load("pa10-6c")
    Q = np.zeros((3, 6))
    with pytest.raises(MachineError, match="cannot write the kernel cache") as err:
        m.jacobian_batch(Q, backend="c")
    assert "\n" not in str(err.value)
    monkeypatch.setattr(kernels, "HOT_WORK", 0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kernels.single_call_backend(m)
        for thread in native.building():
            thread.join()
        assert kernels.single_call_backend(m) == "reference"
        J = m.jacobian(np.full(6, 0.3))
    assert _close(J, numeric_jacobian(m, np.full(6, 0.3)))
    said = [w for w in caught if "could not be built" in str(w.message)]
    assert len(said) == 1 and "cannot write the kernel cache" in str(said[0].message)


def test_no_home(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("HOME", "RECONKIN_CACHE_DIR", "XDG_CACHE_HOME")}
    code = ("import numpy as np, reconkin; m = reconkin.load('cnc-fig1b'); "
            "print(m.jacobian_batch(np.zeros((2, 6)), backend='c').shape)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=300)
    assert run.returncode == 0 and "(2, 6, 6)" in run.stdout, run.stderr
