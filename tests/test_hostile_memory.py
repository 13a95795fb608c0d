"""Bounded memory: every size that comes from a user is checked before anything is
allocated, against what the machine and the process's limits (``RLIMIT_AS`` too)
allow, and refused in one line naming the limit (exit 2; MachineError in the library,
never a raw MemoryError); a path read from CSV has at most ``MAX_POSES`` poses,
counted before any is parsed."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import reconkin
from reconkin import MachineError
from reconkin.support import memory
from reconkin.path import MAX_POSES, read_poses
from reconkin.pictures.drawing import workspace_points
from reconkin.singularity.maps import map_bytes

#: Children run this reconkin (from any folder), single-threaded (so that their
#: address space does not depend on the cores).
ENV = {**os.environ, "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1",
       "OMP_NUM_THREADS": "1",
       "PYTHONPATH": os.pathsep.join([str(Path(reconkin.__file__).parents[1])]
                                     + os.environ.get("PYTHONPATH", "").split(os.pathsep))}

#: Measures the peak RSS (kB) of the command it runs, on its last line of stderr.
MEASURED = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, "
            "file=sys.stderr); sys.exit(r.returncode)")


def _run(args, cwd, limit=None):
    """``reconkin args`` in a child, optionally under a soft and hard ``limit`` =
    (resource, bytes); returns the completed process and the child's peak RSS in kB."""
    def preexec():
        if limit is not None:
            resource.setrlimit(limit[0], (limit[1], limit[1]))
    p = subprocess.run([sys.executable, "-c", MEASURED, sys.executable, "-m", "reconkin",
                        *args], cwd=cwd, capture_output=True, text=True, timeout=120,
                       env=ENV, preexec_fn=preexec)
    *lines, peak = p.stderr.splitlines()
    return p, lines, int(peak)


def _write_rows(path, header: str, row: str, count: int) -> None:
    with open(path, "w") as f:
        f.write(header + "\n")
        f.write((row + "\n") * count)


@pytest.fixture(scope="module")
def big_csv(tmp_path_factory):
    """10,000,000 position rows: 60 MB, under the size limit."""
    path = tmp_path_factory.mktemp("big") / "big.csv"
    _write_rows(path, "x,y,z", "0,0,0", 10_000_000)
    assert path.stat().st_size < reconkin.path.MAX_CSV_BYTES
    return path


@pytest.mark.parametrize("argv", [
    ["path", "pa10-6c", "--poses", "{}"],
    ["select", "--poses", "{}", "--geometry", "pa10-modules", "--types", "TTTRRR"],
], ids=["path", "select"])
def test_a_ten_million_row_path_is_refused_before_parsing(big_csv, argv, tmp_path):
    args = [a.format(big_csv) for a in argv]
    p, lines, peak_kb = _run(args, tmp_path, limit=(resource.RLIMIT_AS, 3 << 30))
    assert p.returncode == 2, p.stderr
    assert lines == [f"reconkin: error: {big_csv}: more than {MAX_POSES:,} poses "
                     f"(MAX_POSES, the most a path may have): split the path or sample "
                     f"it more coarsely"]
    assert peak_kb < 500 * 1024                        # the file's 60 MB twice, at most
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("blank", ["", "\n", " , ,\n"])
def test_the_pose_limit_counts_poses_not_lines(tmp_path, monkeypatch, blank):
    monkeypatch.setattr(reconkin.path, "MAX_POSES", 3)
    ok, over = tmp_path / "ok.csv", tmp_path / "over.csv"
    ok.write_text("x,y,z\n" + "".join(f"{k},0,0\n{blank}" for k in range(3)))
    over.write_text("x,y,z\n" + "".join(f"{k},0,0\n{blank}" for k in range(4)))
    task, Ts = read_poses(ok)
    assert task == "position" and Ts[:, 0, 3].tolist() == [0.0, 1.0, 2.0]
    with pytest.raises(MachineError, match=r"over.csv: more than 3 poses \(MAX_POSES"):
        read_poses(over)


#: Library calls made in a child under a limit of what it uses after the imports plus
#: 1 GiB (address space, or data segment): each prints its one-line MachineError.
LIBRARY_CALLS = textwrap.dedent("""
    import resource, numpy as np, reconkin
    from reconkin.path import follow
    m = reconkin.load("pa10-6c")
    T = m.fkine([0.1, 0.5, 1.0, 0.2, 0.7, 0.1])
    m.ikine(T)
    page = resource.getpagesize()
    size = int(open("/proc/self/statm").read().split()[{field}]) * page  # in use
    resource.setrlimit(resource.{kind}, ({extra} + size, resource.RLIM_INFINITY))
    many = np.broadcast_to(T, (10 ** 8, 4, 4))                # no memory of its own
    calls = [lambda: m.ikine_batch(many), lambda: m.ikine(T, seeds=10 ** 9, method="numeric"),
             lambda: m.fkine_batch(np.broadcast_to(np.zeros(6), (10 ** 8, 6))),
             lambda: follow(m, many)]
    for call in calls:
        try:
            call()
        except reconkin.MachineError as exc:
            print(exc)
""")


@pytest.mark.parametrize("kind", ["RLIMIT_AS", "RLIMIT_DATA"])
def test_the_process_limits_bound_library_calls(kind):
    extra = 1 << 30
    field = 0 if kind == "RLIMIT_AS" else 5                 # of /proc/self/statm
    code = LIBRARY_CALLS.format(kind=kind, extra=extra, field=field)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120, env=ENV)
    assert p.returncode == 0 and "MemoryError" not in p.stderr, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == 4, p.stdout
    what = ["ikine_batch of 100,000,000 targets", "the seed table of seeds=1,000,000,000",
            "Mitsubishi PA10-6C: a batch of 100000000 poses", "follow of 100,000,000 poses"]
    limit = ("the address-space limit RLIMIT_AS" if kind == "RLIMIT_AS"
             else "the data limit RLIMIT_DATA")
    for line, subject in zip(lines, what):
        assert line.startswith(f"{subject} needs about "), line
        available = float(line.split("; ")[1].split(" GiB")[0])
        assert 0.5 < available <= 1.0 and f"GiB is available ({limit})" in line, line


def test_an_address_space_limit_refuses_a_map_in_one_line(tmp_path):
    """--grid 3000 is within the map's 1 GiB budget, not within 768 MiB of address
    space: refused before any work, naming the limit."""
    p, lines, _ = _run(["map", "pa10-6c", "--joints", "2,3", "--grid", "3000",
                        "--fix", "0,0,0,0,0.5,0", "--no-curves", "-o", "m.png"],
                       tmp_path, limit=(resource.RLIMIT_AS, 768 << 20))
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and lines[0].startswith(
        "reconkin: error: --grid 3000: the map needs about 0.784 GiB of memory; "), lines
    assert lines[0].endswith("GiB is available (the address-space limit RLIMIT_AS)")
    assert os.listdir(tmp_path) == []


def test_a_map_over_its_budget_is_refused_by_its_measured_peak(tmp_path):
    """--grid 5792 peaks at 2.24 GiB: refused, not estimated under 1 GiB."""
    p, lines, _ = _run(["map", "pa10-6c", "--joints", "2,3", "--grid", "5792", "-o",
                        "m.png"], tmp_path)
    assert p.returncode == 2
    assert lines == ["reconkin: error: --grid 5792: the map needs about 2.8 GiB, more "
                     "than the 1 GiB allowed"]


def test_the_map_estimate_covers_its_peak(tmp_path):
    """The growth of the peak RSS from a 4x4 map to a 500x500 map (with its CSV) is
    within :func:`map_bytes`."""
    common = ["map", "pa10-6c", "--joints", "2,3", "--fix", "0,0,0,0,0.5,0",
              "--no-curves", "-o", "m.png", "--csv", "m.csv", "--grid"]
    peaks = [_run(common + [str(g)], tmp_path)[2] * 1024 for g in (4, 500)]
    assert 0 < peaks[1] - peaks[0] <= map_bytes(500, csv=True)


def test_select_bounds_poses_times_structures():
    many = np.broadcast_to(np.eye(4), (10 ** 7, 4, 4))
    with pytest.raises(MachineError, match=r"^select of 3,072 structures on 10,000,000 "
                                           r"poses needs about .* GiB of memory; "):
        reconkin.select.sweep("pa10-modules", many, "position", workers=1)


def test_the_budget_is_the_smallest_limit(monkeypatch):
    monkeypatch.setattr(memory, "_mem_available", lambda: (8 << 30, "MemAvailable"))
    monkeypatch.setattr(memory, "_cgroup", lambda: (2 << 30, "the cgroup's memory.max"))
    monkeypatch.setattr(memory, "_rlimits", lambda: [(4 << 30, "RLIMIT_AS")])
    assert memory.available() == (2 << 30, "the cgroup's memory.max")
    with pytest.raises(MachineError, match=r"^a test needs about 3 GiB of memory; 2 GiB is "
                                           r"available \(the cgroup's memory.max\)$"):
        memory.require(3 << 30, "a test")
    memory.require(1 << 30, "a test")


def test_the_cgroup_limit_is_read_up_the_hierarchy(tmp_path, monkeypatch):
    root = tmp_path / "cg"
    leaf = root / "a" / "b"
    leaf.mkdir(parents=True)
    for folder, limit, current in ((root / "a", str(3 << 30), 1 << 30),
                                   (leaf, "max", 1 << 29)):
        (folder / "memory.max").write_text(limit + "\n")
        (folder / "memory.current").write_text(f"{current}\n")
    cgroup = tmp_path / "cgroup"
    cgroup.write_text("0::/a/b\n")
    monkeypatch.setattr(memory, "_CGROUP_ROOT", str(root))
    monkeypatch.setattr(memory, "_PROC_CGROUP", str(cgroup))
    assert memory._cgroup() == (2 << 30, "the cgroup's memory.max")


def test_a_workspace_is_checked_against_the_memory_available(monkeypatch):
    monkeypatch.setattr(memory, "available", lambda: (100 << 20, "MemAvailable"))
    with pytest.raises(MachineError, match=r"^a workspace of 200,000 samples needs about "
                                           r"0.19 GiB of memory; 0.0977 GiB is available "
                                           r"\(MemAvailable\)$"):
        workspace_points(reconkin.load("pa10-6c"), 200_000)


@pytest.mark.parametrize("measure", ["manipulability", "sigma_min", "condition_number"])
def test_a_batch_measure_is_checked_against_the_memory_available(monkeypatch, measure):
    """A batch of 10^9 poses (a broadcast view of no memory) is refused in one line
    before its finiteness check allocates 6 GB, never a raw MemoryError."""
    from reconkin.singularity import measures
    monkeypatch.setattr(memory, "available", lambda: (1 << 30, "MemAvailable"))
    Q = np.broadcast_to(np.zeros(6), (10**9, 6))
    with pytest.raises(MachineError, match=r"^Mitsubishi PA10-6C: a measure of "
                                           r"1,000,000,000 poses needs about 950 GiB of "
                                           r"memory; 1 GiB is available \(MemAvailable\): "
                                           r"give fewer poses at a time$"):
        getattr(measures, measure)(reconkin.load("pa10-6c"), Q)
