"""The option names: one check each (reconkin.options), used everywhere a name is taken."""

from __future__ import annotations

import numpy as np
import pytest

import reconkin
from reconkin import codegen, options
from reconkin.errors import MachineError

VALIDATORS = [
    (options.check_method, "method", options.METHODS),
    (options.check_frame, "frame", options.FRAMES),
    (options.check_geometry, "geometry", options.GEOMETRIES),
    (options.check_engine, "engine", options.ENGINES),
    (options.check_backend, "backend", options.BACKENDS),
    (options.check_kind, "kind", options.KINDS),
    (options.check_lang, "lang", options.LANGS),
    (options.check_singularity_method, "method", options.SINGULARITY_METHODS),
]
IDS = [f"{f.__name__}" for f, _, _ in VALIDATORS]


@pytest.mark.parametrize("check, parameter, allowed", VALIDATORS, ids=IDS)
def test_each_valid_name_is_returned(check, parameter, allowed):
    assert allowed and all(check(name) == name for name in allowed)


@pytest.mark.parametrize("check, parameter, allowed", VALIDATORS, ids=IDS)
def test_a_wrong_name_is_refused_naming_the_parameter(check, parameter, allowed):
    with pytest.raises(MachineError) as err:
        check("no-such-name")
    assert str(err.value) == (f"unknown {parameter} 'no-such-name': expected one of "
                              f"{', '.join(allowed)}")


@pytest.mark.parametrize("check, parameter, allowed", VALIDATORS, ids=IDS)
@pytest.mark.parametrize("value", [[], ["vector"], None, 3, b"base", ("c",)],
                         ids=["empty-list", "list", "None", "int", "bytes", "tuple"])
def test_a_wrong_type_is_refused_naming_the_parameter(check, parameter, allowed, value):
    with pytest.raises(MachineError, match=f"^{parameter} must be a string, one of "):
        check(value)


@pytest.mark.parametrize("value", ["Vector", " vector", "vector ", ""])
def test_names_are_exact(value):
    with pytest.raises(MachineError, match="unknown method"):
        options.check_method(value)


def test_single_backends_add_auto():
    assert options.check_backend("auto", options.SINGLE_BACKENDS) == "auto"
    with pytest.raises(MachineError, match="unknown backend 'auto'"):
        options.check_backend("auto")


def test_a_long_value_is_shortened_in_the_message():
    with pytest.raises(MachineError) as err:
        options.check_frame("x" * 10000)
    assert len(str(err.value)) < 200 and "characters" in str(err.value)


def test_one_home_for_each_name_list_and_check():
    from reconkin import jacobian, model
    from reconkin.codegen import form
    assert jacobian.check_method is options.check_method
    assert jacobian.check_frame is options.check_frame
    assert model.METHODS is options.METHODS and model.FRAMES is options.FRAMES
    assert codegen.KINDS is options.KINDS is form.KINDS
    assert codegen.LANGS is options.LANGS
    from reconkin.symbolic.engines import ENGINES
    assert ENGINES is options.ENGINES


@pytest.fixture(scope="module")
def cnc():
    return reconkin.load("cnc-fig1b")


@pytest.mark.parametrize("call, parameter", [
    (lambda m: codegen.source(m, "rust"), "lang"),
    (lambda m: codegen.source(m, None), "lang"),
    (lambda m: codegen.cse_form(m, "hessian"), "kind"),
    (lambda m: codegen.cse_form(m, ["jacobian"]), "kind"),
    (lambda m: codegen.cse_form(m, method="rne"), "method"),
    (lambda m: codegen.cse_form(m, frame=None), "frame"),
    (lambda m: reconkin.jacobian.numeric_jacobian(m, np.zeros(6), method=["vector"]),
     "method"),
    (lambda m: reconkin.jacobian.symbolic_jacobian(m, geometry="exact"), "geometry"),
])
def test_the_library_uses_the_options_checks(cnc, call, parameter):
    with pytest.raises(MachineError, match=f"^(unknown {parameter} |{parameter} must be)"):
        call(cnc)


def test_singularity_names_are_checked(cnc):
    from reconkin.singularity import singular_conditions, singularity_map
    with pytest.raises(MachineError, match="^unknown method 'berkowitz': expected one of "
                                           "auto, wrist-decoupled, full, gram$"):
        singular_conditions(cnc, method="berkowitz")
    with pytest.raises(MachineError, match="^method must be a string"):
        singular_conditions(cnc, method=None)
    with pytest.raises(MachineError, match="^unknown geometry 'exact'"):
        singular_conditions(cnc, geometry="exact")
    with pytest.raises(MachineError, match="^unknown measure_name 'volume'"):
        singularity_map(cnc, (2, 3), grid=4, measure_name="volume")
    with pytest.raises(MachineError, match="^measure_name must be a string"):
        singularity_map(cnc, (2, 3), grid=4, measure_name=["manipulability"])


def test_complexity_names_are_checked():
    from reconkin.symbolic import complexity
    with pytest.raises(MachineError, match="^unknown engine 'maple'"):
        complexity.measure("gkm", ("maple",))
    with pytest.raises(MachineError, match="^engines must be a tuple"):
        complexity.measure("gkm", "sympy")
    with pytest.raises(MachineError, match="^unknown method 'rne'"):
        complexity.sizes("cnc-fig1b", "rne")


def test_options_imports_nothing_of_the_package_but_errors():
    import ast
    tree = ast.parse(open(options.__file__).read())
    imported = {node.module for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.level}
    assert imported == {"errors"}
