"""No code from data: text of a machine file never becomes generated code.

A machine's ``name``, ``source`` and ``length_unit`` reach the header of every generated
kernel (Python docstring, C block comment). Each hostile text below tries to close that
comment and run code that would leave a marker file; every path that generates code is
run on it, and each must (a) not create the marker, (b) produce source whose code,
comments and docstrings removed, is identical to that of the same table with a plain
name, and (c) still compute the right numbers.
"""

from __future__ import annotations

import ast
import dataclasses
import io
import json
import shutil
import subprocess
import sys
import tokenize

import numpy as np
import pytest
from hypothesis import given, strategies as st

import reconkin
from reconkin import MachineError, kernels
from reconkin.codegen import (_COMMENT_SAFE, c_source, comment_text, cse_form,
                              python_source)
from reconkin.cli import main

MARKER = "RECONKIN_INJECTED_MARKER"


def _payloads(marker: str) -> list[str]:
    """Texts that break out of a docstring or a C comment if pasted unescaped."""
    py = f"open({marker!r}, 'w').write('x')"
    c = (f'__attribute__((constructor)) static void rk_pwn(void) '
         f'{{ extern int creat(const char *, unsigned); creat("{marker}", 0600); }}')
    return [
        f'"""\n{py}\n"""',
        f"'''\n{py}\n'''",
        f'"\n{py}\n#',
        f"*/\n{c}\n/*",
        f"*/ {c} /*",
        f"??/\n*/ {c} /*",          # trigraph line splice
        f"*\\\n/ {c} /*",           # backslash line splice
        "\\",
        "a\\\nb",
        "x\\",
        '\\"""',
        "line one\nline two\r\nline three",
        "nul\x00byte",
        "#include </etc/passwd>\n#define double int",
        "/* nested /* comment",
        "Müller — 機械 ñ",
        "tab\there\x0bvt\x0cff\x1besc\x7fdel",
        "\u2028\u2029 separators",
        "{name} {0} %s %(x)s",
    ]


@pytest.fixture(autouse=True)
def _fresh_kernels():
    kernels.clear_cache()
    yield
    kernels.clear_cache()


def _hostile(text: str) -> reconkin.Machine:
    base = reconkin.load("cnc-fig1b")
    return dataclasses.replace(base, name=f"hostile {text}", source=text, length_unit=text)


def _plain() -> reconkin.Machine:
    base = reconkin.load("cnc-fig1b")
    return dataclasses.replace(base, name="plain", source="plain", length_unit="mm")


def _python_code(src: str) -> str:
    """The module's code with every docstring and comment removed (an AST dump)."""
    tree = ast.parse(src)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree)


def _python_strings(src: str) -> list[str]:
    """Every string token of the module."""
    return [t.string for t in tokenize.generate_tokens(io.StringIO(src).readline)
            if t.type == tokenize.STRING]


def _c_code(src: str) -> str:
    """The C source with comments removed by the compiler's own preprocessor."""
    cc = shutil.which("gcc") or shutil.which("cc")
    out = subprocess.run([cc, "-fpreprocessed", "-dD", "-E", "-P", "-x", "c", "-"],
                         input=src, capture_output=True, text=True, check=True)
    return out.stdout


@given(st.text())
def test_comment_text_is_inert_for_any_text(text):
    safe = comment_text(text)
    assert set(safe) <= _COMMENT_SAFE
    assert safe.isascii()
    for bad in ('"', "\\", "*", "?", "\n", "\r", "\x00"):
        assert bad not in safe


@pytest.mark.parametrize("text", _payloads(MARKER), ids=range(len(_payloads(MARKER))))
def test_python_source_code_does_not_depend_on_machine_text(text):
    plain = python_source(cse_form(_plain()), name="kern")
    hostile = python_source(cse_form(_hostile(text)), name="kern")
    assert _python_code(hostile) == _python_code(plain)
    # the strings that differ are docstrings, holding only inert text
    strings = [s for s in _python_strings(hostile) if s not in _python_strings(plain)]
    assert strings
    for s in strings:
        assert s.startswith('"""') and s.endswith('"""')
        assert set(s[3:-3]) <= _COMMENT_SAFE | {"\n", "`"}
    assert hostile.isascii()


@pytest.mark.skipif(not (shutil.which("gcc") or shutil.which("cc")), reason="no C compiler")
@pytest.mark.parametrize("text", _payloads(MARKER), ids=range(len(_payloads(MARKER))))
def test_c_source_code_does_not_depend_on_machine_text(text):
    plain = c_source(cse_form(_plain()), name="kern")
    hostile = c_source(cse_form(_hostile(text)), name="kern")
    assert _c_code(hostile) == _c_code(plain)
    assert hostile.isascii()


@pytest.mark.parametrize("field", ["name", "source", "length_unit"])
def test_unpaired_surrogates_are_refused_naming_the_field(field):
    """A lone surrogate (no UTF-8 file can hold one) is refused when the machine is
    made, in one line naming the field and the character; nothing to generate from."""
    base = reconkin.load("cnc-fig1b")
    with pytest.raises(MachineError) as info:
        dataclasses.replace(base, **{field: "lone \ud800 surrogate \udfff"})
    message = str(info.value)
    assert "\n" not in message
    assert f"'{field}'" in message and "lone surrogate '\\ud800'" in message


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_kernels_and_measures_run_no_injected_code(tmp_path, monkeypatch, backend):
    if backend == "c" and not (shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no C compiler")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    plain = _plain()
    Q = np.random.default_rng(3).uniform(-1, 1, (4, 6))
    expected = np.array([plain.jacobian(q) for q in Q])       # the reference, per pose
    poses = np.array([plain.fkine(q) for q in Q])
    for text in _payloads(str(tmp_path / MARKER)):
        kernels.clear_cache()
        m = _hostile(text)
        np.testing.assert_allclose(m.jacobian_batch(Q, backend=backend), expected,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(m.fkine_batch(Q, backend=backend), poses,
                                   rtol=1e-12, atol=1e-9)
        assert m.manipulability(Q[0]) == pytest.approx(plain.manipulability(Q[0]), rel=1e-9)
        assert m.condition_number(Q[0]) == pytest.approx(plain.condition_number(Q[0]),
                                                         rel=1e-9)
        assert not (tmp_path / MARKER).exists(), text


def _write_machine(path, text: str) -> None:
    m = _hostile(text)
    reconkin.save(m, path)
    assert reconkin.load(path) == m


def _call_c_kernel(lib, q: list, cwd) -> np.ndarray:
    """Load the compiled kernel in a process of its own (where a constructor injected
    into it would run) and return its Jacobian at ``q``."""
    code = ("import ctypes, json\n"
            f"lib = ctypes.CDLL({str(lib)!r})\n"
            f"q, out = (ctypes.c_double * 6)(*{q!r}), (ctypes.c_double * 36)()\n"
            "assert lib.kern(q, out) == 0\n"
            "print(json.dumps(list(out)))")
    run = subprocess.run([sys.executable, "-c", code], check=True, cwd=cwd,
                         capture_output=True, text=True)
    return np.array(json.loads(run.stdout)).reshape(6, 6)


@pytest.mark.parametrize("lang", ["python", "c"])
def test_codegen_command_output_runs_no_injected_code(tmp_path, monkeypatch, capsys, lang):
    cc = shutil.which("gcc") or shutil.which("cc")
    if lang == "c" and cc is None:
        pytest.skip("no C compiler to build the generated C")
    monkeypatch.chdir(tmp_path)
    Q = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]
    expected = _plain().jacobian(Q)
    for k, text in enumerate(_payloads(str(tmp_path / MARKER))):
        machine = tmp_path / f"m{k}.toml"
        _write_machine(machine, text)          # every payload fits a machine file
        out = tmp_path / f"k{k}.{'py' if lang == 'python' else 'c'}"
        assert main(["codegen", str(machine), "--lang", lang, "--name", "kern",
                     "-o", str(out)]) == 0
        src = out.read_text()
        if lang == "python":
            namespace: dict = {}
            exec(compile(src, str(out), "exec"), namespace)
            J = namespace["kern"](np.array(Q))
        else:
            lib = tmp_path / f"k{k}.so"
            subprocess.run([cc, "-O0", "-shared", "-fPIC", str(out), "-o", str(lib), "-lm"],
                           check=True, capture_output=True)
            J = _call_c_kernel(lib, Q, tmp_path)
        np.testing.assert_allclose(J, expected, rtol=1e-12, atol=1e-9)
        assert not (tmp_path / MARKER).exists(), text
    capsys.readouterr()


def test_map_and_catalogue_paths_run_no_injected_code(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    text = _payloads(str(tmp_path / MARKER))[0]
    machine = tmp_path / "m.toml"
    _write_machine(machine, text)
    assert main(["map", str(machine), "--joints", "4,5", "--grid", "8",
                 "-o", str(tmp_path / "map.png")]) == 0
    assert main(["catalogue", "show", "T0.T90.T90.R0.R90.R90"]) in (0, 2)
    assert not (tmp_path / MARKER).exists()
    capsys.readouterr()
