"""Exported source (reconkin codegen): self-contained Python and C, equal to the library.

The Python is imported from the written file, the C compiled with the machine's C
compiler and called through ctypes; both are compared with reconkin at 1e-12
relative (the largest entry of each pose's matrix as the scale).
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import reconkin
from reconkin import MachineError, codegen, kernels
from reconkin.cli import main

HAVE_CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler (cc or gcc) on PATH: "
                              "the exported C cannot be compiled here")
RTOL = 1e-12
CASES = [("pa10-6c", "jacobian", "vector", "base"),
         ("pa10-6c", "jacobian", "newton-euler", "end-effector"),
         ("pa10-6c", "jacobian", "newton-euler", "base"),
         ("cnc-fig1b", "jacobian", "vector", "end-effector"),
         ("cnc-fig1b", "fkine", "vector", "base"),
         ("pa10-6c", "fkine", "vector", "base")]


def reference(m, Q, kind, method, frame):
    return kernels.reference_batch(m, Q, kind, method, frame)


def export(tmp_path, name, lang, kind, method, frame, capsys):
    path = tmp_path / f"exported.{'py' if lang == 'python' else 'c'}"
    argv = ["codegen", name, "--lang", lang, "--kind", kind, "-o", str(path)]
    if kind == "jacobian":
        argv += ["--method", method, "--frame", frame]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().err
    return path


@pytest.mark.parametrize("name, kind, method, frame", CASES)
def test_exported_python_equals_library(tmp_path, capsys, name, kind, method, frame):
    path = export(tmp_path, name, "python", kind, method, frame, capsys)
    text = path.read_text()
    assert "reconkin" not in "\n".join(l for l in text.splitlines() if "import" in l)
    spec = importlib.util.spec_from_file_location("exported_kernel", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    m = reconkin.load(name)
    fn = getattr(module, codegen.default_function_name(m.name, kind))
    Q = kernels.sample_poses(m, 50, seed=1)
    ref = reference(m, Q, kind, method, frame)
    assert kernels.relative_error(fn(Q), ref) < RTOL
    assert kernels.relative_error(fn(Q[3])[None], ref[3:4]) < RTOL          # one pose
    assert kernels.relative_error(fn(Q.tolist()), ref) < RTOL
    with pytest.raises(ValueError, match=r"expected Q of shape \(\.\.\., 6\)"):
        fn(np.zeros((2, 5)))


def compile_c(tmp_path, c_file):
    so = tmp_path / "exported.so"
    cc = kernels.find_compiler()
    run = subprocess.run([*cc, "-std=c99", "-O2", "-Wall", "-shared", "-fPIC", "-o", str(so),
                          str(c_file), "-lm"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return ctypes.CDLL(str(so))


@needs_cc
@pytest.mark.parametrize("name, kind, method, frame", CASES)
def test_exported_c_equals_library(tmp_path, capsys, name, kind, method, frame):
    path = export(tmp_path, name, "c", kind, method, frame, capsys)
    assert "#include" in path.read_text() and "reconkin.h" not in path.read_text()
    lib = compile_c(tmp_path, path)
    m = reconkin.load(name)
    fname = codegen.default_function_name(m.name, kind)
    size = 36 if kind == "jacobian" else 16
    batch = getattr(lib, f"{fname}_batch")
    batch.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
    one = getattr(lib, fname)
    one.argtypes, one.restype = [ctypes.c_void_p, ctypes.c_void_p], ctypes.c_int
    by_value = getattr(lib, f"{fname}_args")
    by_value.argtypes = [ctypes.c_double] * 6 + [ctypes.c_void_p]
    by_value.restype = ctypes.c_int

    Q = kernels.sample_poses(m, 50, seed=2)
    ref = reference(m, Q, kind, method, frame)
    out = np.empty((50, size))
    batch(50, Q.ctypes.data, out.ctypes.data)
    assert kernels.relative_error(out.reshape(ref.shape), ref) < RTOL
    single = np.empty(size)
    assert one(Q[7].ctypes.data, single.ctypes.data) == 0
    assert kernels.relative_error(single.reshape((1, *ref.shape[1:])), ref[7:8]) < RTOL
    assert by_value(*Q[8].tolist(), single.ctypes.data) == 0
    assert kernels.relative_error(single.reshape((1, *ref.shape[1:])), ref[8:9]) < RTOL
    bad = Q[9].copy()
    bad[2] = np.nan
    single[:] = -7.0
    assert one(bad.ctypes.data, single.ctypes.data) == 1      # refused, out untouched
    assert np.all(single == -7.0)


def test_stdout_and_json(capsys):
    assert main(["codegen", "cnc-fig1b", "--lang", "python", "--name", "cnc_j"]) == 0
    text = capsys.readouterr().out
    assert "def cnc_j(Q):" in text and "def cnc_j_into(Q, out):" in text
    assert main(["codegen", "cnc-fig1b", "--lang", "c", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["function"] == "cnc_machine_fig_1b_jacobian"
    assert summary["shape"] == [6, 6] and summary["path"] is None
    assert "void cnc_machine_fig_1b_jacobian_batch" in summary["source"]


@pytest.mark.parametrize("argv, message", [
    (["--lang", "rust"], "invalid choice: 'rust'"),
    (["--lang", "c", "--name", "2fast"], "not a valid C/Python identifier"),
    (["--lang", "c", "--kind", "fkine", "--frame", "end-effector"],
     "--method and --frame go with --kind jacobian"),
    (["--lang", "c", "--method", "lagrange"], "invalid choice: 'lagrange'"),
])
def test_bad_options(capsys, argv, message):
    assert main(["codegen", "pa10-6c", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("reconkin: error:") and message in err


def test_missing_folder_writes_nothing(tmp_path, capsys):
    target = tmp_path / "no" / "such" / "k.c"
    assert main(["codegen", "pa10-6c", "--lang", "c", "-o", str(target)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_failed_write_leaves_old_file_and_no_temporary(tmp_path, capsys, monkeypatch):
    target = tmp_path / "k.py"
    target.write_text("old content\n")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    assert main(["codegen", "pa10-6c", "--lang", "python", "-o", str(target)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert target.read_text() == "old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.py"]


def test_cse_shrinks_the_jacobian():
    """The CSE'd code is much smaller than the expression tree it replaces."""
    m = reconkin.load("pa10-6c")
    form = codegen.cse_form(m)
    raw = sp.count_ops(m.symbolic_jacobian())
    assert form.operation_count() < 300 < raw
    sincos = [s for s in form.steps if s[0] == "sincos"]
    assert len(sincos) == 5                  # q6 cannot move the origin of frame 6
    assert form.used_joints() == [0, 1, 2, 3, 4]
    assert len([s for s in codegen.cse_form(m, "fkine").steps if s[0] == "sincos"]) == 6


def _twisted_pa10(alphas):
    base = reconkin.load("pa10-6c")
    joints = tuple(reconkin.Joint(j.type, theta=j.theta, d=j.d, a=j.a, alpha=al,
                                  angle_unit="deg") for j, al in zip(base.joints, alphas))
    return reconkin.Machine("PA10 with other twists", joints, angle_unit="deg")


def test_a_table_with_a_30_degree_twist_is_simplified_first(monkeypatch):
    """The size bound, not the twists, decides: a twist of 30° gives a Jacobian of a
    few thousand operations, simplified first (fewer after CSE than without), and the
    kernel still equals the reference."""
    from reconkin.codegen import form as form_module
    m = _twisted_pa10([0, -90, 30, 90, -60, 90])
    J = m.symbolic_jacobian(geometry="numeric")
    assert form_module._simplify_first(m, J)
    simplified = codegen.cse_form(m)
    monkeypatch.setattr(form_module, "SIMPLIFY_OPS", 0)
    assert not form_module._simplify_first(m, J)
    raw = codegen.cse_form(m)
    assert simplified.operation_count() < raw.operation_count()
    monkeypatch.undo()
    Q = kernels.sample_poses(m, 8, seed=3)
    got = m.jacobian_batch(Q, backend="numpy")          # made from the simplified form
    assert kernels.relative_error(got, kernels.jacobian_batch(m, Q, backend="reference")) < RTOL


def test_source_is_deterministic():
    m = reconkin.load("pa10-6c")
    assert codegen.source(m, "c") == codegen.source(m, "c")
    script = ("import reconkin, hashlib\nfrom reconkin import codegen\n"
              "print(hashlib.sha256(codegen.source(reconkin.load('pa10-6c'), 'c')"
              ".encode()).hexdigest())")
    digests = {subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              env={**os.environ, "PYTHONHASHSEED": seed}, check=True).stdout
               for seed in ("1", "2")}
    assert len(digests) == 1          # so the on-disk cache of compiled kernels hits


def test_library_errors():
    m = reconkin.load("cnc-fig1b")
    with pytest.raises(MachineError, match="unknown lang 'rust': expected one of python, c"):
        codegen.source(m, "rust")
    with pytest.raises(MachineError, match="kind 'fkine' takes no method or frame"):
        codegen.cse_form(m, "fkine", method="newton-euler")
    with pytest.raises(MachineError, match="unknown kind"):
        codegen.cse_form(m, "hessian")
    assert codegen.default_function_name("9 axis", "fkine") == "m_9_axis_fkine"


def test_a_machine_with_a_tool_frame_is_not_exported_without_it(capsys):
    """Generated code covers the DH chain; a machine measured at its tool point is
    refused (one line, exit 2), never exported with its frames left out."""
    from reconkin.cli import main
    assert main(["codegen", "five-axis-head-head", "--lang", "c"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "base or tool frame" in err[0]
    with pytest.raises(MachineError, match="base or tool frame"):
        codegen.source(reconkin.load("five-axis-head-head"), "python")
