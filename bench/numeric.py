"""Side-by-side benchmark of numeric Jacobians: reconkin against Pinocchio and the Robotics Toolbox.

On the PA10-6C and the CNC machine of the paper (Filiposka, Djuric, ElMaraghy 2014,
Fig. 1), in one run:

- reconkin, one call: ``m.jacobian(q, backend=...)`` for the scalar reference, the
  NumPy kernel and the compiled C kernel;
- reconkin, batch: ``m.jacobian_batch(Q, backend=...)`` per Jacobian for N = 10^5 and
  10^6 (NumPy and C; the default output, recycled from the call before as in a loop
  ``J = m.jacobian_batch(Q)``; a first batch of its size, whose memory the system
  maps afresh; into a reused ``out=``), and the peak memory of a batch relative to
  its output;
- Pinocchio ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED), the Robotics Toolbox's
  ``ETS.jacob0`` and ``DHRobot.jacob0``, one Python call per pose (bench/_peers.py);
- one call of ``m.fkine(q)``, ``m.manipulability(q)`` and ``m.condition_number(q)``
  beside Pinocchio's forward kinematics and its Jacobian followed by NumPy's SVD;

- a fresh process (one per measurement, the compiled library already on disk): the
  first 10,000 ``m.jacobian(q)`` calls in all, the first one alone included (with the
  imports it makes), beside 10,000 Pinocchio calls in a fresh process of their own;
  and without a C compiler (``CC`` naming none), the first ``m.jacobian_batch`` of
  1,000 poses, the first ``m.ikine_batch`` of 100 targets, and whether SymPy was
  imported;

after checking every implementation against reconkin's reference at random poses.
Times are medians of timeit repeats (single calls) or of repeated batch calls; the
compiled batches of N >= 20000 run on every core, everything else on one. Ratios are
Pinocchio's per-call time over each row's time per Jacobian (above 1: faster than
Pinocchio); the pose and the measures against their Pinocchio counterparts.

Usage::

    python bench/numeric.py                # full run (a few minutes)
    python bench/numeric.py --quick        # tiny N, few repeats: a smoke run
    python bench/numeric.py --json         # machine-readable results on stdout
    python bench/numeric.py --extra-cflags "-O3 -march=native"   # a second C build too

Peers are optional (``pip install -e ".[bench]"``); a missing one is reported and
skipped. The C backend needs a C compiler; without one its rows are skipped with the
reason.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _peers  # noqa: E402  (bench/_peers.py: no reconkin import)

import reconkin  # noqa: E402
from reconkin import MachineError, kernels, native
from reconkin.support import outputs  # noqa: E402

MACHINES = ("pa10-6c", "cnc-fig1b")
PINOCCHIO = "pinocchio.computeFrameJacobian"
PINOCCHIO_FK = "pinocchio.framesForwardKinematics + oMf (the pose)"
PINOCCHIO_SVD = "pinocchio.computeFrameJacobian + numpy.linalg.svd (a measure)"
PEER_CHECK_TOL = 1e-9


def peer_table(m: reconkin.Machine) -> list:
    """The machine's DH table in bench/_peers.py's format (radians)."""
    return [(j.type, j.theta_rad, float(j.d), float(j.a), j.alpha_rad) for j in m.joints]


def batch_time(fn, repeat: int, before=None) -> float:
    """Median seconds of ``repeat`` calls of ``fn()`` after one untimed call;
    ``before()``, if given, runs untimed before every call."""
    fn()
    times = []
    for _ in range(repeat):
        if before is not None:
            before()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def peak_memory(fn) -> int:
    """Peak bytes traced by tracemalloc (NumPy reports its buffers) during ``fn()``."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def build_with_flags(m: reconkin.Machine, flags: str) -> kernels.CKernel:
    """A compiled Jacobian kernel built with other compiler flags (checked like any)."""
    from reconkin.native import NativeLibrary
    saved = os.environ.get("RECONKIN_CFLAGS")
    os.environ["RECONKIN_CFLAGS"] = flags
    try:
        kernel = kernels.CKernel.of(m, "jacobian", "vector", "base", NativeLibrary(m))
    finally:
        if saved is None:
            del os.environ["RECONKIN_CFLAGS"]
        else:
            os.environ["RECONKIN_CFLAGS"] = saved
    kernels.verify_kernel(kernel, m)
    return kernel


def check_peers(m: reconkin.Machine, peers: dict, backends: list[str], poses: int = 5
                ) -> dict:
    """Relative error of every implementation against reconkin's reference."""
    Q = kernels.sample_poses(m, poses, seed=12345)
    ref = kernels.jacobian_batch(m, Q, backend="reference")
    errors = {}
    for b in backends:
        errors[f"reconkin batch {b}"] = kernels.relative_error(
            m.jacobian_batch(Q, backend=b), ref)
        errors[f"reconkin single {b}"] = kernels.relative_error(
            np.array([m.jacobian(q, backend=b) for q in Q]), ref)
    for key, (fn, _reason) in peers.items():
        if fn is not None:
            errors[key] = kernels.relative_error(np.array([fn(q) for q in Q]), ref)
    bad = {k: v for k, v in errors.items() if not v <= PEER_CHECK_TOL}
    if bad:
        raise SystemExit(f"{m.name}: implementations disagree with the reference: {bad}")
    return errors


#: The fresh-process measurements (run with ``python -c``): each prints a JSON object.
FRESH_SCRIPTS = {
    "reconkin": """if True:
        import json, sys, time
        import numpy as np, reconkin
        m = reconkin.load(sys.argv[1])
        Q = np.random.default_rng(3).uniform(-3, 3, (10000, m.n))
        start = time.perf_counter()
        m.jacobian(Q[0])
        first = time.perf_counter() - start
        for q in Q[1:]:
            m.jacobian(q)
        total = time.perf_counter() - start
        print(json.dumps({"first_s": first, "calls_s": total,
                          "compiled": reconkin.native.loaded(m) is not None}))
    """,
    "pinocchio": """if True:
        import json, sys, time
        import numpy as np, reconkin
        sys.path.insert(0, sys.argv[2])
        import _peers
        m = reconkin.load(sys.argv[1])
        fn = _peers.pinocchio_jacobian_fn([(j.type, j.theta_rad, float(j.d), float(j.a),
                                            j.alpha_rad) for j in m.joints])
        Q = np.random.default_rng(3).uniform(-3, 3, (10000, m.n))
        start = time.perf_counter()
        for q in Q:
            fn(q)
        print(json.dumps({"calls_s": time.perf_counter() - start}))
    """,
    "no-compiler": """if True:
        import json, sys, time
        import numpy as np, reconkin
        m = reconkin.load(sys.argv[1])
        Q = np.random.default_rng(3).uniform(-3, 3, (1000, m.n))
        start = time.perf_counter()
        m.jacobian_batch(Q)
        batch = time.perf_counter() - start
        sympy = "sympy" in sys.modules
        Ts = m.fkine_batch(Q[:100])
        start = time.perf_counter()
        m.ikine_batch(Ts)
        print(json.dumps({"jacobian_batch_s": batch, "sympy_after_batch": sympy,
                          "ikine_batch_s": time.perf_counter() - start,
                          "sympy": "sympy" in sys.modules}))
    """,
}


def fresh_process(name: str, runs: int, peers: bool) -> dict:
    """Medians over ``runs`` fresh processes of each :data:`FRESH_SCRIPTS` (Pinocchio's
    only with ``peers``); the compiled library is on disk already (built by the caller)."""
    out = {}
    for what, script in FRESH_SCRIPTS.items():
        if what == "pinocchio" and not peers:
            continue
        env = dict(os.environ)
        if what == "no-compiler":
            env["CC"] = os.path.join(os.sep, "nonexistent", "cc")
        rows = []
        for _ in range(runs):
            run = subprocess.run([sys.executable, "-c", script, name,
                                  str(Path(__file__).resolve().parent)],
                                 capture_output=True, text=True, env=env, timeout=600)
            if run.returncode != 0:
                raise SystemExit(f"{name}: the fresh-process run '{what}' failed: "
                                 f"{run.stderr.strip().splitlines()[-1:]}")
            rows.append(json.loads(run.stdout))
        out[what] = {k: (statistics.median(r[k] for r in rows)
                         if isinstance(rows[0][k], float) else rows[0][k])
                     for k in rows[0]}
    return out


def run_machine(name: str, args, progress, task) -> dict:
    m = reconkin.load(name)
    result: dict = {"machine": m.name, "key": name, "types": m.types, "rows": [],
                    "skipped": {}, "build_s": {}, "memory": {}}
    backends = ["numpy"]
    start = time.perf_counter()
    kernels.get_kernel(m, backend="numpy")
    result["build_s"]["numpy"] = time.perf_counter() - start
    try:
        start = time.perf_counter()
        kernels.get_kernel(m, backend="c")
        result["build_s"]["c"] = time.perf_counter() - start
        backends.append("c")
    except MachineError as exc:
        result["skipped"]["reconkin c"] = str(exc)
    extra = None
    if args.extra_cflags and "c" in backends:
        extra = build_with_flags(m, args.extra_cflags)
    peers = {} if args.no_peers else _peers.build_all(peer_table(m))
    for key, (fn, reason) in peers.items():
        if fn is None:
            result["skipped"][key] = reason
    if args.no_peers:
        result["skipped"]["peers"] = "--no-peers"
    live_peers = sum(fn is not None for fn, _reason in peers.values())
    progress.update(task, total=progress.tasks[task].total + 2 + len(backends)
                    + 4 * ("c" in backends) + live_peers
                    + 2 * (peers.get(PINOCCHIO, (None,))[0] is not None)
                    + len(args.sizes) * (len(backends) + (extra is not None)))
    result["errors"] = check_peers(m, peers, backends)
    progress.advance(task)

    q = kernels.sample_poses(m, 1, seed=7)[0]
    timing = dict(repeat=args.repeat, number=args.number, min_time=args.min_time)

    def single(label: str, fn, against: str = PINOCCHIO) -> None:
        progress.update(task, description=f"{name}: {label}")
        result["rows"].append({"what": label, "N": 1, "against": against,
                               "seconds": _peers.time_per_call(fn, q, **timing)})
        progress.advance(task)

    single("reconkin m.jacobian(q, backend='reference')",
           lambda x: m.jacobian(x, backend="reference"))
    for b in backends:
        single(f"reconkin m.jacobian(q, backend='{b}')", lambda x, b=b: m.jacobian(x, backend=b))
    if "c" in backends:
        single("reconkin m.jacobian(q) (auto, compiled kernel present)", m.jacobian)
    for key, (fn, _reason) in peers.items():
        if fn is not None:
            single(key, fn)
    # the pose and the one-pose measures, each against its Pinocchio counterpart
    if "c" in backends:
        single("reconkin m.fkine(q)", m.fkine, against=PINOCCHIO_FK)
        single("reconkin m.manipulability(q)", m.manipulability, against=PINOCCHIO_SVD)
        single("reconkin m.condition_number(q)", m.condition_number, against=PINOCCHIO_SVD)
    pin_jacobian = peers.get(PINOCCHIO, (None, ""))[0]
    if pin_jacobian is not None:
        pin_fk = _peers.pinocchio_fk_fn(peer_table(m))
        svd = np.linalg.svd

        def pin_condition(x):
            s = svd(pin_jacobian(x), compute_uv=False)
            return s[0] / s[-1]
        for x in kernels.sample_poses(m, 5, seed=99):   # the same quantities
            if not (np.allclose(pin_fk(x), m.fkine(x), rtol=1e-9, atol=1e-9)
                    and abs(pin_condition(x) / m.condition_number(x, length=1.0) - 1)
                    < 1e-8):
                raise SystemExit(f"{m.name}: Pinocchio's pose or condition number "
                                 f"differs from reconkin's at {x}")
        single(PINOCCHIO_FK, pin_fk, against=PINOCCHIO_FK)
        single(PINOCCHIO_SVD, pin_condition, against=PINOCCHIO_SVD)

    for N in args.sizes:
        Q = kernels.sample_poses(m, N, seed=N)
        out = np.empty((N, 6, m.n))
        repeat = max(3, args.repeat // 2) if N >= 10 ** 6 else args.repeat
        for b in backends:
            progress.update(task, description=f"{name}: batch {b} N={N}")
            t = batch_time(lambda: m.jacobian_batch(Q, backend=b), repeat)
            result["rows"].append({"what": f"reconkin m.jacobian_batch(Q, backend='{b}')",
                                   "N": N, "seconds": t / N})
            t = batch_time(lambda: kernels.jacobian_batch(m, Q, backend=b, out=out), repeat)
            result["rows"].append({"what": f"reconkin jacobian_batch(..., backend='{b}', out=)",
                                   "N": N, "seconds": t / N})
            progress.advance(task)
        t = batch_time(lambda: m.jacobian_batch(Q), repeat)
        result["rows"].append({"what": "reconkin m.jacobian_batch(Q) (default: auto)",
                               "N": N, "seconds": t / N})
        t = batch_time(lambda: m.jacobian_batch(Q), repeat, before=outputs.release)
        result["rows"].append({"what": "reconkin m.jacobian_batch(Q) (default, first batch "
                                       "of its size: fresh memory)",
                               "N": N, "seconds": t / N})
        if extra is not None:
            progress.update(task, description=f"{name}: batch c ({args.extra_cflags}) N={N}")

            def run_extra():
                out_x = np.empty((N, 6, m.n))
                extra.evaluate(kernels.check_batch(m, Q), out_x)

            t = batch_time(run_extra, repeat)
            result["rows"].append({"what": f"reconkin batch c, RECONKIN_CFLAGS='{args.extra_cflags}'",
                                   "N": N, "seconds": t / N})
            progress.advance(task)
        del out
    N = max(args.sizes)
    Q = kernels.sample_poses(m, N, seed=1)
    for b in backends:
        progress.update(task, description=f"{name}: memory {b} N={N}")
        outputs.release()                  # the output allocated afresh, and traced
        peak = peak_memory(lambda: m.jacobian_batch(Q, backend=b))
        result["memory"][b] = {"N": N, "peak_bytes": peak, "output_bytes": N * 6 * m.n * 8,
                               "ratio": peak / (N * 6 * m.n * 8)}
    progress.advance(task)
    progress.update(task, description=f"{name}: fresh processes")
    result["fresh"] = fresh_process(name, args.fresh_runs,
                                    peers.get(PINOCCHIO, (None,))[0] is not None
                                    and "c" in backends)
    peer_s = {r["what"]: r["seconds"] for r in result["rows"]}
    for row in result["rows"]:
        row.setdefault("against", PINOCCHIO)
        pin = peer_s.get(row["against"])
        row["vs_pinocchio"] = pin / row["seconds"] if pin else None
    return result


def markdown(results: list[dict]) -> str:
    lines = []
    for res in results:
        lines += [f"### {res['machine']} ({res['types']})", "",
                  "| what | N | time per Jacobian (or call) | Pinocchio / this |",
                  "| --- | ---: | ---: | ---: |"]
        for row in res["rows"]:
            t = row["seconds"]
            shown = f"{t * 1e9:.0f} ns" if t < 1e-6 else f"{t * 1e6:.2f} µs"
            ratio = f"{row['vs_pinocchio']:.2f}" if row["vs_pinocchio"] else "n/a"
            lines.append(f"| {row['what']} | {row['N']:,} | {shown} | {ratio} |")
        lines.append("")
        for b, mem in res["memory"].items():
            lines.append(f"- peak memory, batch {b}, N = {mem['N']:,}: "
                         f"{mem['peak_bytes'] / 1e6:.1f} MB = {mem['ratio']:.2f} × the output")
        lines.append("- kernel build (symbolic + CSE + codegen; C: + compile or disk cache): "
                     + ", ".join(f"{b} {s:.2f} s" for b, s in res["build_s"].items()))
        worst = max(res["errors"].values())
        lines.append(f"- agreement with reconkin's reference at 5 random poses: worst "
                     f"{worst:.1e} (relative)")
        lines += fresh_lines(res["fresh"])
        for what, why in res["skipped"].items():
            lines.append(f"- skipped {what}: {why}")
        lines.append("")
    return "\n".join(lines)


def fresh_lines(fresh: dict) -> list[str]:
    """The Markdown lines of :func:`fresh_process`'s medians."""
    lines = []
    rk, pin = fresh.get("reconkin"), fresh.get("pinocchio")
    if rk is not None:
        ratio = f" (Pinocchio's 10,000: {pin['calls_s'] * 1e3:.1f} ms, "\
                f"{pin['calls_s'] / rk['calls_s']:.2f} × this)" if pin else ""
        lines.append(f"- fresh process, library on disk: first 10,000 m.jacobian(q) "
                     f"{rk['calls_s'] * 1e3:.1f} ms in all, the first "
                     f"{rk['first_s'] * 1e3:.1f} ms (compiled from it: "
                     f"{rk['compiled']}){ratio}")
    nc = fresh["no-compiler"]
    lines.append(f"- fresh process, no C compiler: first m.jacobian_batch of 1,000 poses "
                 f"{nc['jacobian_batch_s'] * 1e3:.1f} ms, first m.ikine_batch of 100 "
                 f"targets {nc['ikine_batch_s'] * 1e3:.1f} ms, SymPy imported: "
                 f"{nc['sympy']}")
    return lines


def environment() -> dict:
    avail = _peers.available()
    return {"python": platform.python_version(), "numpy": np.__version__,
            "machine": platform.machine(), "processor": platform.processor(),
            "cpus": os.cpu_count(), "cflags": " ".join([*kernels.compiler_flags(native.OPT_FLAGS), *native.MATH_FLAGS]),
            "peers": {k: v[1] for k, v in avail.items()}}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true",
                   help="tiny N and few repeats (a smoke run, not a measurement)")
    p.add_argument("--machines", nargs="+", default=list(MACHINES))
    p.add_argument("--sizes", nargs="+", type=int, default=None,
                   help="batch sizes N (default 100000 1000000; --quick: 500 2000)")
    p.add_argument("--repeat", type=int, default=None, help="timing repeats (default 7)")
    p.add_argument("--no-peers", action="store_true", help="skip Pinocchio and the toolbox")
    p.add_argument("--extra-cflags", metavar="FLAGS",
                   help="also time a C kernel built with these flags, e.g. '-O3 -march=native'")
    p.add_argument("--json", action="store_true", help="print JSON instead of Markdown")
    p.add_argument("--fresh-runs", type=int, default=None,
                   help="fresh processes per first-call measurement (default 5; --quick: 1)")
    args = p.parse_args(argv)
    if args.sizes is None:
        args.sizes = [500, 2000] if args.quick else [10 ** 5, 10 ** 6]
    if args.repeat is None:
        args.repeat = 3 if args.quick else 7
    if args.fresh_runs is None:
        args.fresh_runs = 1 if args.quick else 5
    args.number = 20 if args.quick else 0        # 0: timeit picks it (>= 0.2 s a repeat)
    args.min_time = 0.2
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)
    results = []
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                  console=Console(stderr=True), disable=not sys.stderr.isatty()) as progress:
        task = progress.add_task("benchmark", total=1)     # grows as machines are set up
        for name in args.machines:
            results.append(run_machine(name, args, progress, task))
        progress.update(task, total=progress.tasks[task].total - 1, description="done")
    report = {"environment": environment(), "quick": args.quick, "results": results}
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        env = report["environment"]
        print(f"Python {env['python']}, NumPy {env['numpy']}, {env['cpus']} CPUs "
              f"({env['machine']}), C flags of the machine kernels: {env['cflags']}")
        for peer, what in env["peers"].items():
            print(f"- {peer}: {what}")
        print()
        print(markdown(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
