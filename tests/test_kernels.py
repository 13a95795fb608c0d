"""Generated kernels (reconkin.kernels) against the reference implementation.

Every backend must equal the core's scalar reference (jacobian/vector.py,
jacobian/newton_euler.py, transforms.fkine_all) at 1e-12 relative, on the paper's
machines, on random machines mixing R and T joints, and near singular poses; plus an
independent check by finite differences, the batch API's input checks, the single-call
policy, chunking, memory and the on-disk cache of compiled kernels.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import shutil
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import reconkin
from reconkin import BuildError, InternalError, MachineError, codegen, kernels
from reconkin.native import compiler
from reconkin.jacobian import numeric_jacobian
from strategies import machine_and_q, machines

HAVE_CC = bool(shutil.which("cc") or shutil.which("gcc"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler (cc or gcc) on PATH: "
                              "the 'c' backend cannot be built here")
RTOL = 1e-12
COMBOS = [(m, f) for m in ("vector", "newton-euler") for f in ("base", "end-effector")]
BACKENDS = ["numpy", pytest.param("c", marks=needs_cc)]


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    """Compiled kernels go to a temporary cache; no kernel outlives this module."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RECONKIN_CACHE_DIR", str(tmp_path_factory.mktemp("kernel-cache")))
        mp.delenv("CC", raising=False)
        mp.delenv("RECONKIN_CFLAGS", raising=False)
        kernels.clear_cache()
        yield
        kernels.clear_cache()


@pytest.fixture(scope="module")
def pa10():
    return reconkin.load("pa10-6c")


@pytest.fixture(scope="module")
def cnc():
    return reconkin.load("cnc-fig1b")


# --- equality with the reference ---------------------------------------------------------

@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b"])
def test_builtin_machines_every_method_and_frame(name, backend):
    m = reconkin.load(name)
    Q = kernels.sample_poses(m, 200, seed=3)
    for method, frame in COMBOS:
        ref = kernels.reference_batch(m, Q, "jacobian", method, frame)
        got = m.jacobian_batch(Q, method=method, frame=frame, backend=backend)
        assert got.shape == (200, 6, 6)
        assert kernels.relative_error(got, ref) < RTOL, (method, frame)
        one = m.jacobian(Q[0], method=method, frame=frame, backend=backend)
        assert kernels.relative_error(one[None], ref[:1]) < RTOL
    T = m.fkine_batch(Q, backend=backend)
    assert kernels.relative_error(T, kernels.reference_batch(m, Q, "fkine")) < RTOL


def _random_case(data, max_joints):
    m = data.draw(machines(max_joints=max_joints), label="machine")
    method, frame = data.draw(st.sampled_from(COMBOS), label="method, frame")
    seed = data.draw(st.integers(0, 2 ** 16), label="seed")
    return m, method, frame, kernels.sample_poses(m, 40, seed=seed)


@settings(max_examples=12)
@given(st.data())
def test_random_machines_numpy(data):
    m, method, frame, Q = _random_case(data, max_joints=6)
    ref = kernels.reference_batch(m, Q, "jacobian", method, frame)
    got = m.jacobian_batch(Q, method=method, frame=frame, backend="numpy")
    assert kernels.relative_error(got, ref) < RTOL


@needs_cc
@settings(max_examples=6)
@given(st.data())
def test_random_machines_c(data):
    m, method, frame, Q = _random_case(data, max_joints=5)
    ref = kernels.reference_batch(m, Q, "jacobian", method, frame)
    got = m.jacobian_batch(Q, method=method, frame=frame, backend="c")
    assert kernels.relative_error(got, ref) < RTOL
    assert kernels.relative_error(m.fkine_batch(Q, backend="c"),
                                  kernels.reference_batch(m, Q, "fkine")) < RTOL


def _pa10_singular_poses() -> np.ndarray:
    """Near the PA10-6C's three singularities (DESIGN.md: det J = -450·480 sin q3 sin q5
    (450 sin q2 + 480 sin(q2 + q3))): wrist q5 -> 0, elbow q3 -> 0, shoulder (wrist
    centre on axis 1), and exactly on each."""
    rng = np.random.default_rng(11)
    poses = []
    for eps in (0.0, 1e-12, 1e-9, -1e-6):
        q = rng.uniform(-np.pi, np.pi, 6)
        q[4] = eps
        poses.append(q)
        q = rng.uniform(-np.pi, np.pi, 6)
        q[2] = eps
        poses.append(q)
        q = rng.uniform(-np.pi, np.pi, 6)
        # 450 sin q2 + 480 sin(q2 + q3) = 0  <=>  tan q2 = -480 sin q3 / (450 + 480 cos q3)
        q[1] = math.atan2(-480 * math.sin(q[2]), 450 + 480 * math.cos(q[2])) + eps
        poses.append(q)
    return np.array(poses)


@pytest.mark.parametrize("backend", BACKENDS)
def test_near_singular_poses(pa10, cnc, backend):
    Q = _pa10_singular_poses()
    det = np.linalg.det(kernels.reference_batch(pa10, Q))
    assert np.abs(det).min() < 1e-3 * 450 * 480 * 450     # the poses are (near) singular
    for method, frame in COMBOS:
        ref = kernels.reference_batch(pa10, Q, "jacobian", method, frame)
        got = pa10.jacobian_batch(Q, method=method, frame=frame, backend=backend)
        assert kernels.relative_error(got, ref) < RTOL
    Qc = kernels.sample_poses(cnc, 6, seed=5)
    Qc[:, 4] = [0.0, 1e-12, -1e-9, 1e-6, np.pi, np.pi + 1e-9]     # det J = ± sin q5
    for method, frame in COMBOS:
        ref = kernels.reference_batch(cnc, Qc, "jacobian", method, frame)
        got = cnc.jacobian_batch(Qc, method=method, frame=frame, backend=backend)
        assert kernels.relative_error(got, ref) < RTOL


@pytest.mark.parametrize("backend", BACKENDS)
def test_large_angles_and_no_angles(pa10, backend):
    """Angles beyond the C kernel's fast sine/cosine range (codegen.TRIG_FAST_LIMIT)
    go to the C library, inside a block of poses or alone; a chain of T joints has no
    angle at all."""
    Q = kernels.sample_poses(pa10, 70, seed=12)
    limit = codegen.TRIG_FAST_LIMIT
    # joints 1, 4, 5 have no θ offset: with one, the reference rounds q + θ at large q
    # while the symbolic form may fold it exactly (cos(q2 - π/2) = sin q2)
    Q[5, 0], Q[40, 3], Q[69, 4] = 3.3e5, -limit * (1 + 1e-15), 1e12      # block, block, tail
    Q[6, 0], Q[7, 4] = limit, -limit
    for method, frame in COMBOS:
        ref = kernels.reference_batch(pa10, Q, "jacobian", method, frame)
        assert kernels.relative_error(
            pa10.jacobian_batch(Q, method=method, frame=frame, backend=backend), ref) < RTOL
    cartesian = reconkin.Machine("gantry", tuple(
        reconkin.Joint("T", theta=th, d=10.0, a=a, alpha=al, angle_unit="deg")
        for th, a, al in ((0, 5, 90), (90, 0, 90), (0, 0, 0))), angle_unit="deg")
    Qg = kernels.sample_poses(cartesian, 40, seed=1)
    assert kernels.relative_error(cartesian.jacobian_batch(Qg, backend=backend),
                                  kernels.reference_batch(cartesian, Qg)) < RTOL
    assert kernels.relative_error(cartesian.fkine_batch(Qg, backend=backend),
                                  kernels.reference_batch(cartesian, Qg, "fkine")) < RTOL


@pytest.mark.parametrize("backend", BACKENDS)
def test_against_finite_differences_of_the_pose_kernel(pa10, cnc, backend):
    """Independent of the reference: the Jacobian kernel against central differences
    of the (separately generated) pose kernel."""
    h = 1e-6
    for m in (pa10, cnc):
        Q = kernels.sample_poses(m, 4, seed=2)
        J = m.jacobian_batch(Q, backend=backend)
        for i in range(m.n):
            dQ = np.zeros_like(Q)
            dQ[:, i] = h
            Tp, Tm = m.fkine_batch(Q + dQ, backend=backend), m.fkine_batch(Q - dQ, backend=backend)
            T = m.fkine_batch(Q, backend=backend)
            v = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
            W = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h) @ np.swapaxes(T[:, :3, :3], 1, 2)
            w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
            fd = np.concatenate([v, w], axis=1)
            scale = np.abs(J).max()
            assert np.abs(J[:, :, i] - fd).max() < 1e-6 * scale, (m.name, i)


# --- batch API -------------------------------------------------------------------------

def test_chunking_does_not_change_the_result(pa10):
    Q = kernels.sample_poses(pa10, 1001, seed=4)
    whole = kernels.jacobian_batch(pa10, Q, chunk=4096)
    pieces = kernels.jacobian_batch(pa10, Q, chunk=7)
    assert np.array_equal(whole, pieces)
    assert np.array_equal(kernels.fkine_batch(pa10, Q, chunk=10),
                          kernels.fkine_batch(pa10, Q, chunk=2000))


@pytest.mark.parametrize("backend", BACKENDS + ["reference"])
def test_empty_batch(pa10, backend):
    assert pa10.jacobian_batch(np.empty((0, 6)), backend=backend).shape == (0, 6, 6)
    assert pa10.fkine_batch(np.empty((0, 6)), backend=backend).shape == (0, 4, 4)


@pytest.mark.parametrize("backend", BACKENDS)
def test_dtypes_and_layouts(cnc, backend):
    Q = kernels.sample_poses(cnc, 30, seed=8).round(0)
    expected = cnc.jacobian_batch(Q, backend=backend)
    for variant in (Q.astype(np.int64), Q.astype(np.float32), np.asfortranarray(Q),
                    np.repeat(Q, 2, axis=0)[::2], Q.tolist()):
        assert np.array_equal(cnc.jacobian_batch(variant, backend=backend), expected)


def test_out_argument(pa10):
    Q = kernels.sample_poses(pa10, 10, seed=1)
    out = np.full((10, 6, 6), np.nan)
    got = kernels.jacobian_batch(pa10, Q, out=out)
    assert got is out and np.array_equal(out, pa10.jacobian_batch(Q))
    with pytest.raises(MachineError, match=r"out must be .* shape \(10, 6, 6\)"):
        kernels.jacobian_batch(pa10, Q, out=np.empty((10, 6, 5)))
    with pytest.raises(MachineError, match="out must be"):
        kernels.jacobian_batch(pa10, Q, out=np.empty((10, 6, 6), dtype=np.float32))


@pytest.mark.parametrize("Q, message", [
    (np.zeros(6), r"shape \(N, 6\).*got shape \(6,\)"),
    (np.zeros((3, 5)), r"shape \(N, 6\).*got shape \(3, 5\)"),
    (np.zeros((3, 6, 1)), r"got shape \(3, 6, 1\)"),
    (np.zeros((3, 6), dtype=complex), "real numbers.*complex128"),
    (np.zeros((3, 6), dtype=bool), "real numbers.*bool"),
    (np.array([["a"] * 6]), "real numbers"),
    ([[0, 0, 0], [0, 0]], r"Q: joint values must be real numbers.*\[\[0, 0, 0\], \[0, 0\]\]"),
])
def test_bad_shape_or_dtype(pa10, Q, message):
    with pytest.raises(MachineError, match=message):
        pa10.jacobian_batch(Q)
    with pytest.raises(MachineError, match=message):
        pa10.fkine_batch(Q)


@pytest.mark.parametrize("backend", ["numpy", "reference", pytest.param("c", marks=needs_cc)])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_rows_are_named(pa10, backend, bad):
    Q = np.zeros((9000, 6))
    Q[8765, 3] = bad
    with pytest.raises(MachineError, match="Q row 8765 is not finite"):
        pa10.jacobian_batch(Q, backend=backend)


def test_unknown_options(pa10):
    Q = np.zeros((2, 6))
    with pytest.raises(MachineError, match="unknown backend 'numba': expected one of auto, numpy, c"):
        pa10.jacobian_batch(Q, backend="numba")
    with pytest.raises(MachineError, match="unknown backend 'fast'"):
        pa10.jacobian(Q[0], backend="fast")
    with pytest.raises(MachineError, match="unknown method"):
        pa10.jacobian_batch(Q, method="lagrange")
    with pytest.raises(MachineError, match="unknown frame"):
        pa10.jacobian_batch(Q, frame="tool")
    with pytest.raises(MachineError, match="unknown method"):
        pa10.jacobian(Q[0], method="lagrange", backend="numpy")
    with pytest.raises(MachineError, match="chunk must be a positive integer"):
        kernels.jacobian_batch(pa10, Q, chunk=0)
    with pytest.raises(MachineError, match="backend 'reference'"):
        kernels.get_kernel(pa10, backend="reference")
    with pytest.raises(MachineError, match="unknown kind"):
        kernels.get_kernel(pa10, kind="hessian")


def test_missing_compiler_is_an_error_not_a_fallback(monkeypatch, pa10):
    """A missing compiler is the environment's failure (BuildError), not bad input."""
    kernels.clear_cache()
    monkeypatch.setenv("CC", "/nonexistent/gcc-13")
    with pytest.raises(BuildError, match="needs a C compiler: CC='/nonexistent/gcc-13'"):
        pa10.jacobian_batch(np.zeros((2, 6)), backend="c")
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", "")
    with pytest.raises(BuildError, match="gcc .* not found on PATH") as got:
        pa10.jacobian(np.zeros(6), backend="c")
    assert not isinstance(got.value, MachineError)
    assert kernels.single_call_backend(pa10) == "reference"
    # the NumPy backend needs no compiler
    assert pa10.jacobian_batch(np.zeros((2, 6))).shape == (2, 6, 6)


@needs_cc
def test_compiler_failure_is_reported(monkeypatch, cnc):
    kernels.clear_cache()
    monkeypatch.setenv("RECONKIN_CFLAGS", "-fno-such-option-reconkin")
    with pytest.raises(BuildError, match="failed with status"):
        cnc.jacobian_batch(np.zeros((1, 6)), backend="c")


@needs_cc
def test_reconkin_cflags_replace_the_optimisation_level(monkeypatch, tmp_path):
    """The machine kernels' default -O3 is replaced by RECONKIN_CFLAGS, not followed
    by it (a later -O3 would win); the rounding flags stay."""
    from reconkin import native
    commands = []
    real_run = compiler.run

    def run(cmd, *args, **kwargs):
        commands.append(cmd)
        return real_run(cmd, *args, **kwargs)
    monkeypatch.setattr(compiler, "run", run)
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(tmp_path))
    for env, level in ((None, "-O3"), ("-O1", "-O1")):
        if env is None:
            monkeypatch.delenv("RECONKIN_CFLAGS", raising=False)
        else:
            monkeypatch.setenv("RECONKIN_CFLAGS", env)
        commands.clear()
        native.NativeLibrary(reconkin.load("cnc-fig1b"))
        cmd = next(c for c in commands if "-o" in c)
        levels = [f for f in cmd if f.startswith("-O")]
        assert levels == [level] and "-ffp-contract=off" in cmd


# --- single calls and the auto policy ------------------------------------------------------

def _wait_for_builds():
    from reconkin import native
    for thread in native.building():
        thread.join()


@needs_cc
def test_auto_policy(pa10, tmp_path, monkeypatch):
    """auto answers with the reference while the machine's compiled kernels are built
    in the background, then with them; a machine of the same table shares them; a
    later process (simulated: the process cache cleared) loads them from disk at its
    first call, however little the machine has been used."""
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(tmp_path))       # nothing on disk
    kernels.clear_cache()
    q = kernels.sample_poses(pa10, 1, seed=9)[0]
    for _ in range(10):                            # a machine used a little: no build
        pa10.jacobian(q)
    from reconkin import native
    assert not native.building() and native.loaded(pa10) is None
    monkeypatch.setattr(kernels, "HOT_WORK", 0)                  # now hot
    assert kernels.single_call_backend(pa10) == "reference"       # the build starts
    assert np.array_equal(pa10.jacobian(q), numeric_jacobian(pa10, q))    # the reference
    _wait_for_builds()
    twin = reconkin.load("pa10-6c")                                        # same table
    for m in (pa10, twin):
        assert kernels.single_call_backend(m) == "c"
        assert kernels.single_call_backend(m, "newton-euler") == "c"     # one library
        J = m.jacobian(q)
        assert kernels.relative_error(J[None], numeric_jacobian(m, q)[None]) < RTOL
        assert kernels.relative_error(m.fkine(q)[None], reconkin.transforms.fkine_all(
            m, q)[-1][None]) < RTOL
    first, second = pa10.jacobian(q), pa10.jacobian(q)
    first[0, 0] = 1e9
    assert second[0, 0] != 1e9                                             # fresh arrays
    assert kernels.batch_backend(pa10) == "c"
    kernels.clear_cache()
    monkeypatch.setattr(kernels, "HOT_WORK", 10 ** 9)           # cold again
    assert kernels.single_call_backend(pa10) == "c"               # loaded from disk now
    assert not native.building()
    assert list(tmp_path.glob("rk_*.so"))


@needs_cc
def test_compiled_fast_path_checks_its_input(cnc, monkeypatch):
    """The façade's compiled path (the CPython extension) refuses or hands back what
    it cannot read; the answers and errors are those of the checked path."""
    monkeypatch.setattr(kernels, "HOT_WORK", 0)
    kernels.single_call_backend(cnc)
    _wait_for_builds()
    assert kernels.single_call_backend(cnc) == "c"
    q = [0.1, 20, -3, 0.4, 0.5, 0.6]
    ref = numeric_jacobian(cnc, np.array(q))
    for good in (q, tuple(q), np.array(q), np.array(q, dtype=np.float32).astype(float),
                 np.array([0, 20, -3, 0, 0, 1]), [np.float64(x) for x in q]):
        J = cnc.jacobian(good)
        assert J.shape == (6, 6)
        assert kernels.relative_error(J[None], numeric_jacobian(
            cnc, np.asarray(good, dtype=float))[None]) < RTOL
    assert kernels.relative_error(cnc.jacobian(q)[None], ref[None]) < RTOL
    for bad, message in (([0.0] * 5, "expected 6 joint values"),
                         ([0, 0, 0, float("nan"), 0, 0.0], "must be finite"),
                         ([0, 0, 0, float("inf"), 0, 0.0], "must be finite"),
                         ([True] * 6, "must be real numbers"),
                         (["a"] * 6, "must be real numbers"),
                         ([10 ** 400] + [0] * 5, "must be real numbers")):
        with pytest.raises(MachineError, match=message):
            cnc.jacobian(bad)
        with pytest.raises(MachineError, match=message):
            cnc.fkine(bad)


@pytest.mark.parametrize("backend", ["auto", "reference", "numpy", pytest.param("c", marks=needs_cc)])
def test_single_call_input_checks(cnc, backend):
    q = [0.1, 20, -3, 0.4, 0.5, 0.6]
    J = cnc.jacobian(q, backend=backend)
    assert J.shape == (6, 6)
    assert kernels.relative_error(J[None], numeric_jacobian(cnc, np.array(q))[None]) < RTOL
    with pytest.raises(MachineError, match="expected 6 joint values"):
        cnc.jacobian([0.0] * 5, backend=backend)
    with pytest.raises(MachineError, match="must be finite"):
        cnc.jacobian(np.array([0, 0, 0, np.nan, 0, 0.0]), backend=backend)
    with pytest.raises(MachineError, match="must be real numbers"):
        cnc.jacobian(["a"] * 6, backend=backend)


def test_verify_kernel_detects_a_wrong_kernel(pa10):
    kernel = kernels.get_kernel(pa10)
    assert kernels.verify_kernel(kernel, pa10) < RTOL
    joints = list(pa10.joints)
    joints[3] = reconkin.Joint("R", theta=0, d=480.001, a=0, alpha=-90, angle_unit="deg")
    other = reconkin.Machine("PA10 with d4 + 1 µm", tuple(joints), angle_unit="deg")
    with pytest.raises(InternalError, match="differs from the reference") as caught:
        kernels.verify_kernel(kernel, other)
    assert not isinstance(caught.value, MachineError)     # a bug, not bad input


# --- memory and the disk cache -------------------------------------------------------------

@pytest.mark.parametrize("backend, limit", [("numpy", 2.0), pytest.param("c", 1.05, marks=needs_cc)])
def test_peak_memory_at_most_twice_the_output(pa10, backend, limit):
    Q = kernels.sample_poses(pa10, 20000, seed=6)
    pa10.jacobian_batch(Q[:10], backend=backend)              # kernel built outside
    tracemalloc.start()
    try:
        J = pa10.jacobian_batch(Q, backend=backend)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert J.nbytes <= peak <= limit * J.nbytes


@needs_cc
def test_compiled_kernel_is_cached_on_disk(monkeypatch, cnc):
    kernels.clear_cache()
    cnc.jacobian_batch(np.zeros((1, 6)), method="newton-euler", backend="c")
    folder = kernels.cache_dir()
    libraries = sorted(folder.glob("rk_*.so"))
    assert libraries and sorted(folder.glob("rk_*.c")) and sorted(folder.glob("rk_*.sha256"))
    assert not list(folder.glob(".build-*"))                 # no leftovers
    kernels.clear_cache()

    def no_compiling(command, *args, **kwargs):
        if "--version" not in command:
            raise AssertionError(f"compiled again: {command}")
        return subprocess.CompletedProcess(command, 0, stdout="cc (test) 1.0\n", stderr="")

    monkeypatch.setattr(compiler, "_COMPILER_IDS", dict(compiler._COMPILER_IDS))
    monkeypatch.setattr(compiler, "run", no_compiling)
    J = cnc.jacobian_batch(np.zeros((1, 6)), method="newton-euler", backend="c")
    assert kernels.relative_error(J, kernels.reference_batch(
        cnc, np.zeros((1, 6)), "jacobian", "newton-euler")) < RTOL
    assert sorted(folder.glob("rk_*.so")) == libraries


def test_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(tmp_path / "a"))
    assert kernels.cache_dir() == tmp_path / "a"
    monkeypatch.delenv("RECONKIN_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernels.cache_dir() == tmp_path / "xdg" / "reconkin"


# --- the C sine/cosine ----------------------------------------------------------------------

@needs_cc
def test_c_sincos_accuracy(tmp_path):
    src = ("#include <math.h>\n#include <stdint.h>\n#include <string.h>\n"
           + codegen.c_sincos_source()
           + "void batch(long n, const double *x, double *s, double *c)\n"
             "{ for (long i = 0; i < n; i++) rk_sincos(x[i], s + i, c + i); }\n")
    (tmp_path / "t.c").write_text(src)
    cc = kernels.find_compiler()
    subprocess.run([*cc, "-O2", "-shared", "-fPIC", "-o", str(tmp_path / "t.so"),
                    str(tmp_path / "t.c"), "-lm"], check=True)
    lib = ctypes.CDLL(str(tmp_path / "t.so"))
    assert "rk_sincos_fast" in src      # the fast path is what rk_sincos uses in range
    lib.batch.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 3
    rng = np.random.default_rng(0)
    k = np.arange(-2000, 2001)
    x = np.concatenate([
        np.linspace(-20, 20, 400001), rng.uniform(-1e5, 1e5, 200000),
        k * np.pi / 2, np.nextafter(k * np.pi / 2, np.inf), k * np.pi / 4,
        [0.0, -0.0, 5e-324, 1e-300, 1e-9, -1e-9, codegen.TRIG_FAST_LIMIT,
         -codegen.TRIG_FAST_LIMIT, np.nextafter(codegen.TRIG_FAST_LIMIT, np.inf), 1e6, 1e15,
         -1e300]])
    s, c = np.empty_like(x), np.empty_like(x)
    lib.batch(x.size, x.ctypes.data, s.ctypes.data, c.ctypes.data)
    assert np.abs(s - np.sin(x)).max() <= 4.5e-16
    assert np.abs(c - np.cos(x)).max() <= 4.5e-16
    small = np.abs(x) < 1e-3                     # relative accuracy near zero too
    assert np.all(np.abs(s[small] - np.sin(x[small])) <= 2.3e-16 * np.abs(np.sin(x[small])))


@given(machine_and_q())
def test_reference_batch_over_arrays_equals_the_scalar_reference(mq):
    """The equations over NumPy arrays (a batch at once) equal them over floats."""
    from reconkin.jacobian import numeric_jacobian
    from reconkin.kernels import reference_batch
    from reconkin.transforms import fkine_all
    m, q = mq
    Q = np.stack([q, q * 0.5 + 0.1, -q])
    for method in ("vector", "newton-euler"):
        for frame in ("base", "end-effector"):
            got = reference_batch(m, Q, "jacobian", method, frame, chunk=2)
            want = np.stack([numeric_jacobian(m, x, method, frame) for x in Q])
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    poses = reference_batch(m, Q, "fkine", chunk=2)
    np.testing.assert_allclose(poses, np.stack([fkine_all(m, x)[-1] for x in Q]),
                               rtol=1e-12, atol=1e-9)


def _compiled_measures(name: str, measure: str, monkeypatch):
    """The built-in ``name`` once ``measure`` at one pose goes through the compiled
    extension (its kernels built at the first call)."""
    monkeypatch.setattr(kernels, "HOT_WORK", 0)
    m = reconkin.load(name)
    getattr(m, measure)(np.zeros(m.n))
    _wait_for_builds()
    getattr(m, measure)(np.zeros(m.n))
    assert reconkin.compiled(m).fast_measures
    return m


@needs_cc
@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b", "iiwa14"])
def test_compiled_manipulability(name, monkeypatch):
    """One-pose manipulability through the compiled kernel (a determinant of the
    scaled Jacobian, or of its Gram matrix for n != 6) equals the product of the
    singular values of the checked path; bad input still gets its one-line error."""
    from reconkin.singularity import measures
    m = _compiled_measures(name, "manipulability", monkeypatch)
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(-2, 2, m.n)
        ref = measures.manipulability(m, q)
        assert m.manipulability(q) == pytest.approx(ref, rel=1e-9, abs=1e-12)
    with pytest.raises(MachineError, match="must be finite"):
        m.manipulability([float("nan")] * m.n)
    with pytest.raises(MachineError, match=f"expected joint values of shape \\({m.n},\\)"):
        m.manipulability([0.0] * (m.n + 1))


@needs_cc
@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b", "iiwa14", "cobra600", "stanford"])
def test_compiled_condition_number(name, monkeypatch):
    """One-pose condition number through the compiled kernel (Jacobi rotations in C)
    equals the SVD of the checked path at random poses, near singular ones (where
    the ratio is large) and at singular ones (inf); bad input: the one-line error.
    Near a singularity both agree to the rounding of J itself, about 1e-16 times the
    ratio, relative."""
    from reconkin.singularity import measures
    m = _compiled_measures(name, "condition_number", monkeypatch)
    rng = np.random.default_rng(5)
    poses = list(rng.uniform(-2, 2, (60, m.n)))
    if name == "cnc-fig1b":          # sin q5 = 0 is the wrist singularity
        poses += [np.array([1.0, 2.0, 3.0, 0.4, eps, 0.3]) for eps in (1e-3, 1e-6, 1e-9)]
        assert m.condition_number([1.0, 2.0, 3.0, 0.4, 0.0, 0.3]) == np.inf
    if name == "pa10-6c":            # q5 = 0: wrist singular
        poses += [np.array([0.3, 0.5, 0.2, 0.1, eps, 0.0]) for eps in (1e-4, 1e-7)]
        assert m.condition_number([0.3, 0.5, 0.2, 0.1, 0.0, 0.0]) == np.inf
    for q in poses:
        ref = measures.condition_number(m, q)
        got = m.condition_number(q)
        assert type(got) is float
        assert got == pytest.approx(ref, rel=max(1e-9, 1e-14 * ref)), q
    with pytest.raises(MachineError, match="must be finite"):
        m.condition_number([float("inf")] * m.n)
    with pytest.raises(MachineError, match=f"expected joint values of shape \\({m.n},\\)"):
        m.condition_number([0.0] * (m.n - 1))


@pytest.mark.parametrize("name,task", [("pa10-6c", "pose"), ("five-axis-head-head", "tool-axis")])
def test_batch_out_and_float32(name, task):
    """out= is written and returned (no allocation of the result), float32 halves the
    memory and is the float64 result rounded once; bad out or dtype: one line."""
    m = reconkin.load(name)
    Q = kernels.sample_poses(m, 300, seed=4)
    J = m.jacobian_batch(Q, task=task)
    out = np.full_like(J, np.nan)
    assert m.jacobian_batch(Q, task=task, out=out) is out and np.array_equal(out, J)
    J32 = m.jacobian_batch(Q, task=task, dtype=np.float32)
    assert J32.dtype == np.float32 and np.array_equal(J32, J.astype(np.float32))
    T = m.fkine_batch(Q)
    T32 = m.fkine_batch(Q, dtype="float32")
    assert T32.dtype == np.float32 and np.array_equal(T32, T.astype(np.float32))
    out32 = np.empty(T.shape, dtype=np.float32)
    assert m.fkine_batch(Q, out=out32, dtype=np.float32) is out32
    with pytest.raises(MachineError, match="out must be a writeable C-contiguous float64"):
        m.jacobian_batch(Q, task=task, out=np.empty((2, 6, m.n)))
    with pytest.raises(MachineError, match="out must be"):
        m.fkine_batch(Q, out=out32)                          # float32 out, float64 asked
    with pytest.raises(MachineError, match="dtype must be float64 or float32"):
        m.jacobian_batch(Q, dtype=np.float16)


@pytest.mark.parametrize("backend", ["c", "reference", "auto"])
def test_an_output_sharing_memory_with_q_is_refused(backend):
    """out= over the joint values themselves: the rows would be read after being
    overwritten, so the answer would depend on the order of the work: refused."""
    m = reconkin.load("pa10-6c")
    out = np.zeros((200, 6, 6))
    Q = out.reshape(-1)[:1200].reshape(200, 6)
    Q[:] = np.random.default_rng(0).uniform(-3, 3, (200, 6))
    with pytest.raises(reconkin.MachineError, match="shares memory with the joint values"):
        m.jacobian_batch(Q, out=out, backend=backend)
    with pytest.raises(reconkin.MachineError, match="shares memory"):
        m.fkine_batch(out.reshape(-1)[:1200].reshape(200, 6), out=out.reshape(-1)[:3200]
                      .reshape(200, 4, 4), backend=backend)


def test_without_a_compiler_auto_batches_are_the_array_reference_without_sympy(tmp_path):
    """No C compiler: fkine_batch, jacobian_batch and ikine_batch with their default
    backend answer right (against single calls of the reference and finite
    differences of fkine) and never import SymPy (the generated NumPy kernels would)."""
    code = """if True:
        import json, sys
        import numpy as np, reconkin
        from reconkin.jacobian import numeric_jacobian
        out = {}
        for name in ("pa10-6c", "five-axis-head-head"):
            m = reconkin.load(name)
            lim = np.clip(m.limits, -3, 3)          # within the limits: reachable
            Q = np.random.default_rng(5).uniform(lim[:, 0], lim[:, 1], (40, m.n))
            T, J = m.fkine_batch(Q), m.jacobian_batch(Q)
            h = 1e-6
            fd = np.stack([np.stack([(m.fkine(q + h * e)[:3, 3] - m.fkine(q - h * e)[:3, 3])
                                     / (2 * h) for e in np.eye(m.n)], axis=1) for q in Q])
            r = m.ikine_batch(T, task="pose" if m.n == 6 else "tool-axis")
            F = m.fkine_batch(r.q)
            out[name] = {
                "fkine": float(max(abs(T[i] - m.fkine(q)).max() for i, q in enumerate(Q))),
                "jacobian_fd": float(abs(J[:, :3] - fd).max() / (1 + abs(fd).max())),
                "solved": bool(r.success.all()),
                "ik_position": float(abs(F[:, :3, 3] - T[:, :3, 3]).max()
                                     / abs(T[:, :3, 3]).max()),
                "ik_axis": float(abs(F[:, :3, 2] - T[:, :3, 2]).max())}
            if not m.has_frames:
                out[name]["jacobian_ref"] = float(max(
                    abs(J[i] - numeric_jacobian(m, q)).max() for i, q in enumerate(Q)))
        out["sympy"] = "sympy" in sys.modules
        print(json.dumps(out))
    """
    env = {k: v for k, v in os.environ.items() if k != "CC"}
    env.update(PATH=str(tmp_path), RECONKIN_CACHE_DIR=str(tmp_path / "cache"))  # no cc
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""                       # no warning: nothing fell back
    got = json.loads(run.stdout)
    assert got.pop("sympy") is False
    for name, r in got.items():
        assert r["fkine"] <= 1e-9 and r["jacobian_fd"] <= 1e-6, (name, r)
        assert r.get("jacobian_ref", 0.0) <= 1e-9, (name, r)
        assert r["solved"] and r["ik_position"] <= 1e-5 and r["ik_axis"] <= 1e-5, (name, r)
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())


def test_a_cc_that_is_not_found_is_said_in_one_line(tmp_path):
    """CC set to a program that does not exist: the user asked for a compiler, so the
    answer without compiled code comes with one warning line naming it."""
    code = ("import numpy as np, reconkin\n"
            "m = reconkin.load('pa10-6c')\n"
            "Q = np.full((3, 6), 0.2)\n"
            "print(float(abs(m.jacobian_batch(Q) - m.jacobian_batch(Q, backend='reference'))"
            ".max()))\n")
    env = dict(os.environ, CC=str(tmp_path / "no-such-cc"),
               RECONKIN_CACHE_DIR=str(tmp_path / "cache"))
    run = subprocess.run([sys.executable, "-W", "always", "-c", code], capture_output=True,
                         text=True, env=env, timeout=300)
    assert run.returncode == 0 and float(run.stdout) == 0.0, run.stderr
    said = [line for line in run.stderr.splitlines() if "RuntimeWarning" in line]
    assert len(said) == 1 and "no-such-cc" in said[0] and "is not found" in said[0], \
        run.stderr
