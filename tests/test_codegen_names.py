"""Function names for exported source: refused when the generated code could not
compile, would not import, or would shadow a name it uses itself."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

import reconkin
from reconkin import MachineError
from reconkin.codegen import _check_name, source


@pytest.mark.parametrize("name", ["int", "for", "class", "sin", "sqrt", "np", "x3", "q1",
                                  "rk_sincos", "main", "2fast", "a-b", ""])
@pytest.mark.parametrize("lang", ["python", "c"])
def test_bad_names_are_refused(lang, name):
    with pytest.raises(MachineError, match="function name"):
        source(reconkin.load("cnc-fig1b"), lang, name=name)


def test_a_good_name_imports_and_evaluates(tmp_path):
    import importlib.util
    import numpy as np
    m = reconkin.load("cnc-fig1b")
    path = tmp_path / "jac_mod.py"
    path.write_text(source(m, "python", name="my_jac"))
    spec = importlib.util.spec_from_file_location("jac_mod", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    q = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    assert np.allclose(mod.my_jac(q), m.jacobian(q), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["sinf", "exp2", "NAN", "INFINITY", "M_PI", "_Alignas",
                                  "_Noreturn", "RK_BLOCK", "rk_sincos_fast", "int8_t",
                                  "index", "linux", "len", "strfoo", "isfoo", "bool",
                                  "match", "lgammaf_r", "__x"])
def test_more_colliding_names_are_refused(name):
    with pytest.raises(MachineError, match="function name"):
        source(reconkin.load("cnc-fig1b"), "c", name=name)


@pytest.mark.skipif(not (shutil.which("gcc") or shutil.which("cc")), reason="no C compiler")
@pytest.mark.parametrize("std", [None, "-std=c99", "-std=c11"])
def test_every_name_the_c_headers_know_is_refused(tmp_path, std):
    """The compiler itself is the reference: every identifier that appears in the
    preprocessed headers the generated C includes, and every macro they (or the
    compiler) define, must be refused as a function name."""
    cc = shutil.which("gcc") or shutil.which("cc")
    header = tmp_path / "h.c"
    header.write_text("#include <math.h>\n#include <stdint.h>\n#include <string.h>\n")
    flags = [std] if std else []
    code = subprocess.run([cc, *flags, "-E", str(header)], capture_output=True, text=True,
                          check=True).stdout
    macros = subprocess.run([cc, *flags, "-E", "-dM", str(header)], capture_output=True,
                            text=True, check=True).stdout
    names = set(re.findall(r"\b[A-Za-z_]\w*\b",
                           "\n".join(l for l in code.splitlines() if not l.startswith("#"))))
    names |= set(re.findall(r"^#define (\w+)", macros, flags=re.M))
    accepted = []
    for name in sorted(names):
        try:
            _check_name(name)
        except MachineError:
            continue
        accepted.append(name)
    assert not accepted


@pytest.mark.parametrize("name", ["pa10", "my_jac", "jacobian", "cnc_fkine", "Kernel2"])
def test_ordinary_names_are_accepted(name):
    assert _check_name(name) == name
