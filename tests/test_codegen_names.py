"""Function names for exported source: refused when the generated code could not
compile, would not import, or would shadow a name it uses itself."""

from __future__ import annotations

import pytest

import reconkin
from reconkin import MachineError
from reconkin.codegen import source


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
