"""The numeric path: one pose's numbers never import SymPy nor generate code.

Loading a machine, ``fkine``, ``jacobian`` and the single-pose measures
(manipulability, condition number, σ_min) use the numeric reference only. Batches of
the ``"numpy"`` and ``"c"`` backends generate their kernels with SymPy, so they are
not part of this path; their measures are the reference the single-pose ones are
compared with here.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import reconkin
from reconkin import kernels
from reconkin.singularity import measures

SRC = Path(reconkin.__file__).resolve().parent


def _run(code: str) -> str:
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stdout.strip()


def test_single_pose_numbers_do_not_import_sympy():
    out = _run("import reconkin, sys\n"
               "m = reconkin.load('pa10-6c')\n"
               "q = [0.1] * 6\n"
               "m.jacobian(q); m.jacobian(q, method='newton-euler', frame='end-effector')\n"
               "m.fkine(q); m.fkine_all(q)\n"
               "m.manipulability(q); m.condition_number(q); m.sigma_min(q)\n"
               "print('sympy' in sys.modules)")
    assert out == "False"


def test_import_reconkin_does_not_import_sympy():
    assert _run("import reconkin, sys; print('sympy' in sys.modules)") == "False"


@pytest.mark.parametrize("module", ["model.py", "io.py", "errors.py", "options.py",
                                    "poses.py", "kernels.py", "native/kernel_cache.py",
                                    "symbolic/engines.py", "api.py", "__init__.py",
                                    "singularity/measures.py"])
def test_no_module_level_sympy_import(module):
    """These modules import SymPy (or code generation) only inside functions."""
    tree = ast.parse((SRC / module).read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            continue
        assert not any(n.split(".")[0] in ("sympy", "symengine") or n == "codegen"
                       for n in names), (module, names)


def test_model_imports_nothing_above_it():
    """model.py is the data: it imports only errors, options, joint_types and values
    (data too) and display (its text and HTML tables, standard library only) of the
    package."""
    def local(name):
        tree = ast.parse((SRC / name).read_text(encoding="utf-8"))
        return {node.module for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.level}
    assert local("model.py") <= {"errors", "options", "joint_types", "values",
                                 "support.display"}
    assert local("joint_types.py") <= {"errors", "options"}
    assert local("values.py") <= {"errors", "options", "joint_types"}
    assert local("support/display.py") == set()


def test_machine_methods_are_the_api_functions():
    from reconkin import api
    for name in api.METHOD_NAMES:
        assert getattr(reconkin.Machine, name) is getattr(api, name)


@pytest.mark.parametrize("name", ["pa10-6c", "cnc-fig1b"])
def test_single_pose_measures_equal_the_batch_measures(name):
    m = reconkin.load(name)
    Q = kernels.sample_poses(m, 25, seed=11)
    batch = {key: f(m, Q) for key, f in measures.MEASURES.items()}
    s_batch = measures.singular_values(m, Q)
    for i, q in enumerate(Q):
        np.testing.assert_allclose(measures.singular_values(m, q), s_batch[i],
                                   rtol=1e-10, atol=1e-12 * s_batch[i, 0])
        for key, f in measures.MEASURES.items():
            single, expected = f(m, q), batch[key][i]
            assert isinstance(single, float)
            if np.isinf(expected):
                assert np.isinf(single)
            else:
                assert single == pytest.approx(expected, rel=1e-8, abs=1e-12)


def test_single_pose_measures_do_not_build_a_kernel(tmp_path, monkeypatch):
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(tmp_path))   # none on disk to load
    m = reconkin.load("pa10-6c")
    kernels.clear_cache()
    m.manipulability([0.1] * 6)
    m.condition_number([0.1] * 6)
    assert kernels.cached_kernels() == 0


def test_measure_length_is_checked_every_call():
    m = reconkin.load("pa10-6c")
    q = [0.1] * 6
    assert m.manipulability(q, length=1) == pytest.approx(m.manipulability(q, length=1.0))
    for bad in (True, 0, -1.0, float("nan"), "1"):
        with pytest.raises(reconkin.MachineError, match="length"):
            m.manipulability(q, length=bad)
    w1, w2 = m.manipulability(q, length=1.0), m.manipulability(q, length=2.0)
    assert w1 == pytest.approx(w2 * 2.0 ** 3)     # three linear rows of a 6R arm over L
