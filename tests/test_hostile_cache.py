"""The compiled-kernel cache under attack and under a hostile environment: a library
reconkin did not build is never loaded (planted, damaged, truncated, empty, without its
digest, in a folder others can write), and every failure of the environment (a
compiler that fails or hangs, a cache that is a file, read-only, full) is one
MachineError line or a documented fallback with one warning line — never a traceback,
never a compiler left running."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import stat
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import pytest

import reconkin
from reconkin.native import compiler, kernel_cache
from reconkin import kernels
from reconkin.errors import BuildError
from reconkin.frames import rotation_to_rpy
from reconkin.ik import compiled

pytestmark = pytest.mark.skipif(not compiled.available(), reason="no C compiler")

SOURCE = "int rk_answer(void) { return 42; }\n"
MARKER_SOURCE = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void)
{ FILE *f = fopen("%s", "w"); if (f) { fputs("ran", f); fclose(f); } }
int rk_answer(void) { return 666; }
"""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of this test; warnings said afresh."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(folder))
    kernel_cache.forget_warnings()
    kernels.clear_cache()
    compiled.library.cache_clear()
    yield folder
    kernels.clear_cache()
    compiled.library.cache_clear()


def _answer(source: str = SOURCE) -> tuple[int, list[str]]:
    """rk_answer() of the library built from ``source``, and the warnings said."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with kernel_cache.opened_library(source, kernel_cache.find_compiler()) as opened:
            value = opened.cdll().rk_answer()
    return value, [str(w.message) for w in caught]


def _built(cache) -> "os.PathLike":
    with kernel_cache.opened_library(SOURCE, kernel_cache.find_compiler()) as opened:
        return opened.path


def _compile(tmp_path, marker) -> bytes:
    """A library whose constructor writes ``marker``."""
    c = tmp_path / "planted.c"
    c.write_text(MARKER_SOURCE % marker)
    so = tmp_path / "planted.so"
    subprocess.run([*kernel_cache.find_compiler(), "-shared", "-fPIC", "-o", str(so),
                    str(c)], check=True)
    return so.read_bytes()


# --- a library reconkin did not build ---------------------------------------------------

def test_a_planted_library_is_never_loaded(cache, tmp_path):
    """The .so of the right name replaced: its constructor never runs; rebuilt with one
    warning line; the right answer."""
    path = _built(cache)
    marker = tmp_path / "marker"
    path.write_bytes(_compile(tmp_path, marker))
    value, said = _answer()
    assert value == 42 and not marker.exists()
    assert len(said) == 1 and "is damaged" in said[0] and "rebuilding" in said[0]
    assert len(_answer()[1]) == 0                            # rebuilt: trusted again


@pytest.mark.parametrize("mode", [0o775, 0o777])
def test_a_planted_library_with_its_digest_in_a_folder_others_can_write(cache, tmp_path,
                                                                        mode):
    """A shared folder (group- or world-writable) where a stranger planted a library
    and a matching digest: the folder is refused in one line, a private one used."""
    path = _built(cache)
    marker = tmp_path / "marker"
    planted = _compile(tmp_path, marker)
    path.write_bytes(planted)
    digest = kernel_cache._digest_line(hashlib.sha256(planted).hexdigest(),
                                       path.name)
    kernel_cache._digest_path(path).write_text(digest)
    os.chmod(cache, mode)
    value, said = _answer()
    assert value == 42 and not marker.exists()
    assert len(said) == 1 and f"writable by others (mode {mode:o}): refused" in said[0]
    assert path.read_bytes() == planted                      # nothing written there



@pytest.mark.parametrize("mode, refused", [(0o777, True), (0o775, True), (0o1777, False),
                                           (0o755, False)])
def test_a_cache_inside_a_folder_others_can_change_is_refused(tmp_path, monkeypatch, mode,
                                                               refused):
    """A cache of the user's own (0700, valid digests) inside a folder that others can
    write, not sticky: they could rename it away and put a folder of theirs in its
    place between the check and the load, so it is refused in one line; a sticky
    folder (as /tmp) lets only an entry's owner rename it."""
    parent = tmp_path / "shared"
    parent.mkdir()
    folder = parent / "cache"
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(folder))
    kernel_cache.forget_warnings()
    assert _answer() == (42, [])
    os.chmod(parent, mode)
    value, said = _answer()
    assert value == 42
    if refused:
        assert len(said) == 1 and f"which others can write (mode {mode:o}): refused" in said[0]
    else:
        assert said == []


def test_a_link_to_the_cache_is_checked_where_it_leads(tmp_path, monkeypatch):
    """The folders checked are those of the resolved path (the one loaded through)."""
    shared = tmp_path / "shared"
    (shared / "cache").mkdir(parents=True)
    os.chmod(shared, 0o777)
    link = tmp_path / "mine"
    link.symlink_to(shared / "cache")
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(link))
    kernel_cache.forget_warnings()
    value, said = _answer()
    assert value == 42 and len(said) == 1 and str(shared) in said[0] and "refused" in said[0]


@pytest.mark.skipif(os.geteuid() != 0, reason="needs to give a file to another user")
def test_files_of_another_user_are_not_loaded(cache, tmp_path):
    path = _built(cache)
    os.chown(path, 65534, 65534)
    value, said = _answer()
    assert value == 42
    assert len(said) == 1 and "is owned by another user (uid 65534)" in said[0]
    os.chown(cache, 65534, 65534)
    value, said = _answer()
    assert value == 42 and "refused" in said[0]


def test_a_symbolic_link_is_not_followed(cache, tmp_path):
    path = _built(cache)
    elsewhere = tmp_path / "elsewhere.so"
    elsewhere.write_bytes(path.read_bytes())
    path.unlink()
    path.symlink_to(elsewhere)
    value, said = _answer()
    assert value == 42 and len(said) == 1 and "is a symbolic link" in said[0]
    assert not path.is_symlink()


@pytest.mark.parametrize("damage, says", [
    ("truncate", "is damaged"), ("empty", "is damaged"),
    ("no digest", "has no recorded digest"), ("wrong digest", "is damaged"),
    ("digest writable by others", "has a digest file that is writable by others"),
])
def test_a_damaged_entry_is_rebuilt_with_one_warning(cache, damage, says):
    path = _built(cache)
    digest = kernel_cache._digest_path(path)
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:len(path.read_bytes()) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "no digest":
        digest.unlink()
    elif damage == "wrong digest":
        digest.write_text("0" * 64 + "  " + path.name + "\n")
    else:
        os.chmod(digest, 0o666)
    value, said = _answer()
    assert value == 42
    assert len(said) == 1 and says in said[0] and "rebuilding" in said[0], said
    assert path.read_bytes()[:4] == b"\x7fELF"
    assert stat.S_IMODE(path.stat().st_mode) & 0o022 == 0


def test_a_truncated_library_is_rebuilt_not_a_sigbus(cache):
    """A later process finds a library truncated (it crashed with SIGBUS): one warning
    line, rebuilt, loaded."""
    compiled.library(2)
    path, = cache.glob("rk_*.so")
    data = path.read_bytes()
    path.with_name("cut").write_bytes(data[:len(data) // 3])
    os.replace(path.with_name("cut"), path)   # a new file (the loaded one stays intact)
    code = "from reconkin.ik import compiled; print(compiled.library(2).rk_attempts.__name__)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env=dict(os.environ))
    assert run.returncode == 0 and "rk_attempts" in run.stdout, run.stderr
    said = [line for line in run.stderr.splitlines() if "RuntimeWarning" in line]
    assert len(said) == 1 and "is damaged" in said[0], run.stderr
    assert path.read_bytes() == data


def test_reconkin_ik_never_runs_a_planted_solver(cache, tmp_path):
    """The compiled IK solver's library replaced by one whose constructor writes a
    marker: `reconkin ik` never runs it and answers right."""
    compiled.library(6)
    solver = [p for p in cache.glob("rk_*.so")]
    assert len(solver) == 1
    marker = tmp_path / "marker"
    planted = solver[0].with_name("planted")
    planted.write_bytes(_compile(tmp_path, marker))
    os.replace(planted, solver[0])      # a new file: the one this process loaded stays intact
    m = reconkin.load("pa10-6c")
    q = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    T = m.fkine(q)
    pose = ",".join(repr(float(v)) for v in (*T[:3, 3], *rotation_to_rpy(T[:3, :3])))
    run = subprocess.run([sys.executable, "-m", "reconkin", "ik", "pa10-6c",
                          f"--pose={pose}", "--json"], capture_output=True, text=True,
                         timeout=300, env=dict(os.environ))
    assert run.returncode == 0, run.stderr
    assert not marker.exists()
    said = run.stderr.splitlines()            # the command prints a warning as one line
    assert len(said) == 1 and said[0].startswith("reconkin: ") and "is damaged" in said[0], \
        run.stderr
    found = json.loads(run.stdout)
    q_found = np.asarray(found["q"], dtype=float)
    assert np.allclose(m.fkine(q_found), T, atol=1e-6)


# --- the environment --------------------------------------------------------------------

def _script(tmp_path, body: str) -> str:
    """A fake compiler: prints a version, else runs ``body`` (sh)."""
    path = tmp_path / "fakecc"
    path.write_text("#!/bin/sh\nif [ \"$1\" = --version ]; then echo fake 1.0; exit 0; "
                    f"fi\n{body}\n")
    path.chmod(0o755)
    return str(path)


def test_a_compiler_that_fails_is_one_line(cache, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", _script(tmp_path, "echo 'fatal: no\nmore' >&2; exit 3"))
    with pytest.raises(BuildError, match=r"failed with status 3: fatal: no$") as err:
        _answer()
    assert "\n" not in str(err.value)
    assert not list(cache.glob(".build-*")) and not list(cache.glob("rk_*"))


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def _hanging(tmp_path, monkeypatch) -> "os.PathLike":
    """CC set to a compiler that starts a child and sleeps; the file of their pids."""
    pids = tmp_path / "pids"
    monkeypatch.setenv("CC", _script(tmp_path, f"sleep 300 & echo $$ $! > {pids}.tmp; "
                                               f"mv {pids}.tmp {pids}; wait"))
    return pids


def _wait_for(path, seconds=30):
    end = time.monotonic() + seconds
    while not path.exists() and time.monotonic() < end:
        time.sleep(0.05)
    assert path.exists(), "the fake compiler did not start its child"
    return [int(p) for p in path.read_text().split()]


def test_a_compiler_that_hangs_is_stopped_with_its_children(cache, tmp_path, monkeypatch):
    pids = _hanging(tmp_path, monkeypatch)
    monkeypatch.setenv("RECONKIN_CC_TIMEOUT", "3")     # time to start, even when busy
    with pytest.raises(BuildError, match=r"did not finish within 3 s and was stopped") as err:
        _answer()
    assert "\n" not in str(err.value)
    assert not any(_alive(p) for p in _wait_for(pids))
    assert not list(cache.glob(".build-*"))


def _sleeping(tmp_path, monkeypatch) -> None:
    """CC set to a compiler that sleeps, even when asked its version."""
    path = tmp_path / "slowcc"
    path.write_text("#!/bin/sh\nsleep 300\n")
    path.chmod(0o755)
    monkeypatch.setenv("CC", str(path))


def test_a_version_that_hangs_is_stopped(cache, tmp_path, monkeypatch):
    _sleeping(tmp_path, monkeypatch)
    monkeypatch.setattr(compiler, "VERSION_TIMEOUT", 0.5)
    with pytest.raises(BuildError, match=r"did not finish within 0.5 s"):
        _answer()


def test_the_time_limit_bounds_the_version_check_too(cache, tmp_path, monkeypatch):
    """A hanging ``$CC --version`` is stopped after RECONKIN_CC_TIMEOUT when that is
    shorter than VERSION_TIMEOUT: the limit the message names is the one applied."""
    _sleeping(tmp_path, monkeypatch)
    monkeypatch.setenv("RECONKIN_CC_TIMEOUT", "0.5")
    with pytest.raises(BuildError, match=r"did not finish within 0.5 s and was stopped \(RECONKIN_CC_TIMEOUT"):
        _answer()


@pytest.mark.parametrize("how", ["ctrl-c", "exit"])
def test_no_compiler_is_left_running(cache, tmp_path, monkeypatch, how):
    """Ctrl-C during a build, or the interpreter ending during a background build:
    the compiler and its child are killed."""
    pids = _hanging(tmp_path, monkeypatch)
    code = ("import sys, threading, time\n"
            "from reconkin.native import kernel_cache\n"
            f"build = lambda: kernel_cache.opened_library({SOURCE!r}, "
            "kernel_cache.find_compiler()).__enter__()\n"
            "if sys.argv[1] == 'exit':\n"
            "    threading.Thread(target=build, daemon=True).start()\n"
            f"    while not __import__('os').path.exists({str(pids)!r}): time.sleep(0.05)\n"
            "else:\n"
            "    build()\n")
    proc = subprocess.Popen([sys.executable, "-c", code, how], env=dict(os.environ),
                            stderr=subprocess.PIPE, text=True)
    started = _wait_for(pids)
    if how == "ctrl-c":
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert "KeyboardInterrupt" in err if how == "ctrl-c" else proc.returncode == 0, err
    time.sleep(0.2)
    assert not any(_alive(p) for p in started)



@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_the_command_stopped_by_a_signal_stops_its_compiler(cache, tmp_path, monkeypatch,
                                                            sig):
    """SIGTERM or SIGHUP (the terminal closed: the compiler, in a session of its own,
    does not get it) during `reconkin ik`'s build: handled as Ctrl-C, one line, exit
    130, the compiler and its child killed, no build folder left."""
    pids = _hanging(tmp_path, monkeypatch)
    T = reconkin.load("pa10-6c").fkine(np.full(6, 0.3))
    pose = ",".join(repr(float(v)) for v in (*T[:3, 3], *rotation_to_rpy(T[:3, :3])))
    proc = subprocess.Popen([sys.executable, "-m", "reconkin", "ik", "pa10-6c",
                             f"--pose={pose}"], env=dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    started = _wait_for(pids)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err == "reconkin: interrupted\n", err
    time.sleep(0.2)
    assert not any(_alive(p) for p in started)
    assert not list(cache.glob(".build-*"))


@pytest.mark.parametrize("value", ["0", "-1", "soon", "inf"])
def test_a_bad_timeout_is_one_line(cache, monkeypatch, value):
    monkeypatch.setenv("RECONKIN_CC_TIMEOUT", value)
    with pytest.raises(BuildError, match="RECONKIN_CC_TIMEOUT must be a positive number of seconds"):
        _answer()


def test_a_cache_path_that_is_a_file(cache, tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("mine")
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(blocker))
    value, said = _answer()
    assert value == 42 and blocker.read_text() == "mine"
    assert len(said) == 1 and "is not a folder: refused; using" in said[0]
    monkeypatch.setenv("RECONKIN_CACHE_DIR", str(blocker / "cache"))
    value, said = _answer()
    assert value == 42 and len(said) == 1 and "cannot be made" in said[0]


def test_a_read_only_cache(cache, monkeypatch):
    """Nothing can be written in the cache: what is there is loaded; the rest is
    built in a private folder, with one line."""
    other = SOURCE + "/* built before the cache became read-only */\n"
    assert _answer(other) == (42, [])
    cache.chmod(0o555)
    real = tempfile.mkdtemp

    def read_only(*args, dir=None, **kwargs):      # as root, permissions do not stop
        if dir is not None and os.path.samefile(dir, cache):
            raise PermissionError(errno.EROFS, os.strerror(errno.EROFS))
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "mkdtemp", read_only)
    before = sorted(cache.iterdir())
    assert _answer(other) == (42, [])
    value, said = _answer()
    assert value == 42 and sorted(cache.iterdir()) == before
    assert len(said) == 1 and "cannot write the kernel cache" in said[0]
    assert "building in" in said[0]
    cache.chmod(0o755)


def _full(monkeypatch, where=None):
    """fsync reports a full disk (for the files under ``where``, else everywhere)."""
    real = os.fsync

    def fsync(fd):
        if where is None or os.readlink(f"/proc/self/fd/{fd}").startswith(str(where)):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


def test_a_full_cache_builds_in_a_private_folder(cache, monkeypatch):
    cache.mkdir()
    _full(monkeypatch, cache)
    value, said = _answer()
    assert value == 42 and not list(cache.iterdir())
    assert len(said) == 1 and "No space left on device" in said[0]


def test_a_full_disk_everywhere_is_one_line(cache, monkeypatch):
    cache.mkdir()
    _full(monkeypatch)
    with pytest.raises(BuildError, match=r"cannot write the kernel cache .* nor .*No space left") as err:
        _answer(SOURCE + "/* not in the private folder yet */\n")
    assert "\n" not in str(err.value) and not list(cache.iterdir())


def test_the_machine_kernels_through_a_failing_compiler_are_one_line(cache, tmp_path,
                                                                     monkeypatch):
    """backend='c' says so in one line; auto warns once and the reference answers."""
    monkeypatch.setenv("CC", _script(tmp_path, "exit 1"))
    m = reconkin.load("pa10-6c")
    with pytest.raises(BuildError, match="failed with status 1") as err:
        m.jacobian_batch(np.zeros((3, 6)), backend="c")
    assert "\n" not in str(err.value)
    with pytest.raises(BuildError, match="failed with status 1"):
        compiled.library(6)


def test_a_batch_that_waits_for_a_failing_build_gets_the_reference(cache, tmp_path,
                                                                   monkeypatch):
    """A batch large enough to wait for the compiler (WAIT_ROWS) is answered by the
    reference after one warning line when the build fails, never a BuildError; the
    next such batch does not run the compiler again."""
    calls = tmp_path / "calls"
    monkeypatch.setenv("CC", _script(tmp_path, f"echo run >> {calls}; exit 1"))
    monkeypatch.setattr(kernels, "WAIT_ROWS", 10)
    m = reconkin.load("pa10-6c")
    Q = np.random.default_rng(1).uniform(-1, 1, (12, 6))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        J = m.jacobian_batch(Q)
        T = m.fkine_batch(Q)
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and "could not be built" in said[0] and "\n" not in said[0]
    assert calls.read_text() == "run\n"
    assert np.array_equal(J, m.jacobian_batch(Q, backend="reference"))
    assert np.array_equal(T, m.fkine_batch(Q, backend="reference"))


def test_a_compiler_that_builds_another_library_is_one_line(cache, tmp_path, monkeypatch):
    """A compiler that exits 0 but writes a library without reconkin's functions (a
    broken wrapper or cache of objects): one line naming the missing function, never
    an AttributeError traceback."""
    real = kernel_cache.find_compiler()[0]
    monkeypatch.setenv("CC", _script(tmp_path, 'while [ $# -gt 0 ]; do '
                                               '[ "$1" = -o ] && out=$2; shift; done\n'
                                               'echo "int nothing;" > stub.c && '
                                               f'exec {real} -shared -fPIC -o "$out" stub.c'))
    with pytest.raises(BuildError, match=r"the kernel .* has no function rk_attempts \(the compiler did not "
                    r"build it from its source\)$") as err:
        compiled.library(6)
    assert "\n" not in str(err.value)
    with pytest.raises(BuildError, match=r"has no function rk_\w+_split"):
        reconkin.load("pa10-6c").jacobian_batch(np.zeros((3, 6)), backend="c")


def test_build_folders_left_by_killed_processes_are_removed(cache):
    """A build folder untouched for a day (its process was killed with ``kill -9``) is
    removed by the next build; a recent one (a build going on) and a link stay."""
    _built(cache)
    old, recent = cache / ".build-old", cache / ".build-recent"
    for folder in (old, recent):
        folder.mkdir()
        (folder / "rk_x.c").write_text("int x;")
    os.utime(old, (time.time() - 2 * kernel_cache.STALE_BUILD_SECONDS,) * 2)
    link = cache / ".build-link"
    link.symlink_to(recent)
    os.utime(link, (0, 0), follow_symlinks=False)
    assert _answer(SOURCE + "/* another */\n")[0] == 42
    assert not old.exists() and recent.exists() and link.is_symlink()
