"""Never destroy input: an output that is an input file, or lies inside the installed
package, is refused before any work, with one line and exit status 2."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import reconkin
from reconkin import MachineError
from reconkin.support.files import atomic_write_text, package_folder, set_inputs

PACKAGE = package_folder()


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file() and not p.is_symlink()}


def _package_snapshot() -> dict[str, float]:
    return {str(p): p.stat().st_mtime_ns for p in PACKAGE.rglob("*.toml")}


def _run(args, cwd):
    return subprocess.run([sys.executable, "-m", "reconkin", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"})


@pytest.fixture()
def folder(tmp_path):
    shutil.copy(reconkin.io.builtin_path("cnc-fig1b"), tmp_path / "m.toml")
    os.symlink("m.toml", tmp_path / "link.toml")
    os.link(tmp_path / "m.toml", tmp_path / "hard.toml")
    (tmp_path / "sub").mkdir()
    return tmp_path


@pytest.mark.parametrize("argv", [
    ["codegen", "m.toml", "--lang", "c", "-o", "m.toml"],
    ["codegen", "m.toml", "--lang", "python", "-o", "./sub/../m.toml"],
    ["codegen", "m.toml", "--lang", "c", "-o", "link.toml"],
    ["codegen", "link.toml", "--lang", "c", "-o", "m.toml"],
    ["codegen", "m.toml", "--lang", "c", "-o", "hard.toml"],
    ["codegen", "cnc-fig1b", "--lang", "c", "-o", str(PACKAGE / "machines" / "cnc-fig1b.toml")],
    ["codegen", "cnc-fig1b", "--lang", "python", "-o", str(PACKAGE / "machines" / "new.toml")],
    ["codegen", "cnc-fig1b", "--lang", "python", "-o", str(PACKAGE / "__init__.py")],
    ["map", "m.toml", "--joints", "4,5", "--grid", "4", "-o", "m.png", "--csv", "m.toml"],
    ["map", "m.toml", "--joints", "4,5", "--grid", "4", "-o", "hard.toml.png", "--csv",
     "hard.toml"],
    ["map", "cnc-fig1b", "--joints", "4,5", "--grid", "4", "-o", str(PACKAGE / "x.png")],
    ["compare", "m.toml", "--repeat", "1", "--report", str(PACKAGE / "report.md")],
], ids=lambda a: " ".join(a)[:60])
def test_output_over_an_input_is_refused(folder, argv):
    before, package_before = _snapshot(folder), _package_snapshot()
    result = _run(argv, folder)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert "input of this command" in lines[0] or "inside the installed" in lines[0]
    assert _snapshot(folder) == before
    assert _package_snapshot() == package_before
    assert not list(PACKAGE.glob("x.png")) and not (PACKAGE / "machines" / "new.toml").exists()


def test_a_different_file_is_written(folder, capsys):
    from reconkin.cli import main
    assert main(["codegen", str(folder / "m.toml"), "--lang", "c", "-o", str(folder / "out.c")]) == 0
    assert (folder / "out.c").read_text().startswith("/*")
    capsys.readouterr()


def test_library_save_never_writes_into_the_package(tmp_path):
    m = reconkin.load("pa10-6c")
    before = _package_snapshot()
    with pytest.raises(MachineError, match="inside the installed reconkin package"):
        reconkin.save(m, PACKAGE / "machines" / "pa10-6c.toml")
    assert _package_snapshot() == before
    reconkin.save(m, tmp_path / "copy.toml")          # elsewhere: written
    assert reconkin.load(tmp_path / "copy.toml") == m


def test_declared_inputs_are_checked_by_identity(tmp_path):
    a = tmp_path / "a.txt"
    a.write_text("keep")
    other = tmp_path / "b.txt"
    try:
        set_inputs(a, None, "pa10-6c")
        with pytest.raises(MachineError, match="input of this command"):
            atomic_write_text(tmp_path / "." / "a.txt", "lost")
        atomic_write_text(other, "fine")
    finally:
        set_inputs()
    assert a.read_text() == "keep" and other.read_text() == "fine"
    atomic_write_text(a, "now an output")              # no longer declared: written
    assert a.read_text() == "now an output"
