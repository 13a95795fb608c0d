"""reconkin.support.files: atomic writes that keep links, refuse non-regular files, follow the
umask and leave nothing behind on error; and the writers that use it."""

from __future__ import annotations

import os
import stat

import pytest

import reconkin
from reconkin import MachineError
from reconkin.cli import main
from reconkin.support.files import (atomic_write, atomic_write_bytes,
                                    atomic_write_text, check_writable, write_all)


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_new_file_mode_follows_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "a.txt") == 0o640
    old = os.umask(0o002)
    try:
        atomic_write_bytes(tmp_path / "b.bin", b"x")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "b.bin") == 0o664


def test_replacing_keeps_the_existing_mode(tmp_path, umask022):
    target = tmp_path / "t.txt"
    target.write_text("old")
    os.chmod(target, 0o751)
    atomic_write_text(target, "new")
    assert target.read_text() == "new" and _mode(target) == 0o751


def test_symlink_is_kept_and_its_target_replaced(tmp_path, umask022):
    target = tmp_path / "t.txt"
    target.write_text("orig\n")
    link = tmp_path / "l.txt"
    link.symlink_to("t.txt")
    written = atomic_write_text(link, "new\n")
    assert link.is_symlink() and os.readlink(link) == "t.txt"
    assert target.read_text() == "new\n" and written == target.resolve()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.txt", "t.txt"]


def test_dangling_symlink_creates_its_target(tmp_path, umask022):
    (tmp_path / "sub").mkdir()
    link = tmp_path / "l.txt"
    link.symlink_to(tmp_path / "sub" / "new.txt")
    atomic_write_text(link, "hi")
    assert link.is_symlink() and (tmp_path / "sub" / "new.txt").read_text() == "hi"
    assert _mode(tmp_path / "sub" / "new.txt") == 0o644


@pytest.mark.parametrize("kind", ["fifo", "dir", "dir-slash", "link-to-fifo", "link-loop"])
def test_refused_paths(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "f"
        os.mkfifo(path)
        words = "not a regular file"
    elif kind == "link-to-fifo":
        os.mkfifo(tmp_path / "f")
        path = tmp_path / "l"
        path.symlink_to("f")
        words = "not a regular file"
    elif kind == "link-loop":
        path = tmp_path / "a"
        path.symlink_to("b")
        (tmp_path / "b").symlink_to("a")
        words = "not a regular file"
    elif kind == "dir":
        path = tmp_path / "d"
        path.mkdir()
        words = "is a directory"
    else:
        path = str(tmp_path / "nothing") + os.sep
        words = "is a directory"
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(MachineError, match=words) as info:
        atomic_write_text(path, "x", option="-o")
    assert str(info.value).startswith(f"-o {path}: ") and "\n" not in str(info.value)
    with pytest.raises(MachineError, match=words):
        check_writable(path)
    assert sorted(os.listdir(tmp_path)) == before
    if kind == "fifo":
        assert stat.S_ISFIFO(os.lstat(path).st_mode)


def test_missing_folder_and_suffix(tmp_path):
    with pytest.raises(MachineError, match="folder .* does not exist"):
        check_writable(tmp_path / "no" / "x.txt")
    (tmp_path / "file").write_text("")
    with pytest.raises(MachineError, match="is not a folder"):
        check_writable(tmp_path / "file" / "x.txt")
    with pytest.raises(MachineError, match=r"ending in \.md or \.html"):
        check_writable(tmp_path / "x.pdf", (".md", ".html"))
    assert check_writable(tmp_path / "X.MD", (".md", ".html")) == tmp_path / "X.MD"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    try:
        with pytest.raises(MachineError, match="not writable"):
            atomic_write_text(ro / "x.txt", "x")
    finally:
        os.chmod(ro, 0o755)


def test_nothing_left_when_the_writer_fails(tmp_path):
    target = tmp_path / "t.txt"
    target.write_text("old")

    def broken(name):
        with open(name, "w") as f:
            f.write("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(MachineError, match=r"t\.txt: cannot write: No space left"):
        atomic_write(target, broken)
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["t.txt"]

    def bug(name):
        raise RuntimeError("a bug")

    with pytest.raises(RuntimeError):
        atomic_write(target, bug)
    assert os.listdir(tmp_path) == ["t.txt"]


def test_write_all_renames_only_when_all_are_written(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"

    def broken(name):
        raise OSError(5, "Input/output error")

    with pytest.raises(MachineError, match="b.txt: cannot write"):
        write_all([(a, lambda n: open(n, "w").write("A")), (b, broken)])
    assert os.listdir(tmp_path) == []
    (tmp_path / "d").mkdir()
    with pytest.raises(MachineError, match="is a directory"):
        write_all([(a, lambda n: open(n, "w").write("A")), (tmp_path / "d", broken)],
                  option=["-o", "--csv"])
    assert os.listdir(tmp_path) == ["d"]
    with pytest.raises(MachineError, match="the same file"):
        write_all([(a, lambda n: None), (tmp_path / "." / "a.txt", lambda n: None)])
    assert write_all([(a, lambda n: open(n, "w").write("A")),
                      (b, lambda n: open(n, "w").write("B"))]) == [a, b]
    assert a.read_text() + b.read_text() == "AB"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt", "d"]


def test_save_machine_through_a_link(tmp_path, umask022):
    m = reconkin.load("cnc-fig1b")
    (tmp_path / "real.toml").write_text("")
    (tmp_path / "m.toml").symlink_to("real.toml")
    reconkin.save(m, tmp_path / "m.toml")
    assert (tmp_path / "m.toml").is_symlink() and _mode(tmp_path / "real.toml") == 0o644
    assert reconkin.load(str(tmp_path / "real.toml")) == m
    os.mkfifo(tmp_path / "f.toml")
    with pytest.raises(MachineError, match="not a regular file"):
        reconkin.save(m, tmp_path / "f.toml")


def test_codegen_keeps_a_link_and_refuses_a_fifo(tmp_path, capsys, umask022):
    """The review's reproducer: ``-o l.py`` with l.py -> t.txt."""
    target, link = tmp_path / "t.txt", tmp_path / "l.py"
    target.write_text("orig\n")
    link.symlink_to("t.txt")
    assert main(["codegen", "pa10-6c", "--lang", "python", "-o", str(link)]) == 0
    capsys.readouterr()
    assert link.is_symlink() and "def " in target.read_text() and _mode(target) == 0o644
    fifo = tmp_path / "f.py"
    os.mkfifo(fifo)
    assert main(["codegen", "pa10-6c", "--lang", "python", "-o", str(fifo)]) == 2
    err = capsys.readouterr().err
    assert err == f"reconkin: error: -o {fifo}: not a regular file\n"
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    (tmp_path / "d.py").mkdir()
    assert main(["codegen", "pa10-6c", "--lang", "c", "-o", str(tmp_path / "d.py")]) == 2
    err = capsys.readouterr().err
    assert "is a directory" in err and err.count("\n") == 1 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.py", "f.py", "l.py", "t.txt"]
