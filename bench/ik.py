"""Benchmark of reconkin.ik and reconkin.path: success rates, false successes, timings.

Usage: ``python bench/ik.py [--targets 1000] [--batch 10000] [--path 1000]
[--machines pa10-6c,...] [--backend auto] [--seeds K] [--all-solutions | --plans]``;
``--plans`` times ``follow`` (global and greedy) on a ``--path`` path; prints a
Markdown table (the one in docs/ik.md), then, when the Robotics Toolbox is installed, its
``ik_LM`` (C++) on the PA10 on the same targets. Timings are medians (single calls) or
totals divided by the count (batch, path). ``--all-solutions`` measures
``ikine_all`` and ``ikine_all_batch`` instead (every solution of a target: how often the
generating configuration is among them, how many, the time a pose), against one
``ik_LM`` solve of the PA10 in the same run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import reconkin
from reconkin.frames import pose_from_xyzrpy
from reconkin.ik import ikine, ikine_all, ikine_all_batch, ikine_batch
from reconkin.path import follow
from reconkin.poses import sample_poses
from reconkin.singularity.measures import characteristic_length


def random_q(m, count, seed):
    Q = sample_poses(m, count, seed=seed)
    lim = m.limits
    finite = np.isfinite(lim).all(axis=1)
    rng = np.random.default_rng(seed + 1)
    Q[:, finite] = rng.uniform(lim[finite, 0], lim[finite, 1], (count, int(finite.sum())))
    return Q


def unreachable(m, count, seed):
    L = characteristic_length(m)
    d = np.random.default_rng(seed).normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    far = 3 * (L + sum(abs(j.d) for j in m.joints) + 5 * L)
    return pose_from_xyzrpy(*(far * d.T))


#: The machines and tasks measured.
TASKS = {"pa10-6c": ("pose", "position"), "puma560": ("pose", "position"),
         "cnc-fig1b": ("pose", "position"), "five-axis-head-head": ("tool-axis",),
         "five-axis-table-table": ("tool-axis",)}


def rtb_pa10(m):
    """The PA10 as a Robotics Toolbox robot in metres (None without the toolbox)."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    return rtb.DHRobot([rtb.RevoluteDH(d=j.d / 1000, a=j.a / 1000, alpha=j.alpha_rad,
                                       offset=j.theta_rad,
                                       qlim=np.where(np.isfinite(lim), lim, [-np.pi, np.pi]))
                        for j, lim in zip(m.joints, m.limits)])


def rtb_solve(robot, m, T) -> tuple:
    """One ik_LM solve of ``T`` (mm) from q0 = 0: (seconds, success checked in 10 µm)."""
    Tm = T.copy()
    Tm[:3, 3] /= 1000
    t = time.perf_counter()
    sol = robot.ik_LM(Tm, q0=np.zeros(6))
    dt = time.perf_counter() - t
    return dt, bool(sol.success) and np.allclose(m.fkine(sol.q)[:3, 3], T[:3, 3], atol=1e-2)


def rtb_comparison(targets: int) -> None:
    """The Robotics Toolbox's ik_LM (C++) on the PA10, same kind of targets."""
    m = reconkin.load("pa10-6c")
    robot = rtb_pa10(m)
    if robot is None:
        print("\n(roboticstoolbox not installed: no comparison)")
        return
    Ts = m.fkine_batch(random_q(m, targets, 1))
    times, ok, ours_t, ours_ok = [], 0, [], 0
    for T in Ts:
        dt, good = rtb_solve(robot, m, T)
        times.append(dt)
        ok += good
        t = time.perf_counter()
        ours_ok += ikine(m, T).success
        ours_t.append(time.perf_counter() - t)
    print(f"\nPA10 pose, {targets} targets from q0 = 0: roboticstoolbox ik_LM (C++) "
          f"{ok}/{targets} success (checked within 10 µm), median {np.median(times) * 1e6:.0f} µs; reconkin "
          f"ikine {ours_ok}/{targets}, median {np.median(ours_t) * 1e6:.0f} µs")


def found_rate(m, Q, r) -> float:
    """The fraction of targets whose generating configuration (row of Q) is among the
    solutions (R joints modulo 2π unless their range spans more than a turn)."""
    span = m.limits[:, 1] - m.limits[:, 0]
    rot = np.array([j.is_rotational for j in m.joints])
    mod = rot & ~(np.isfinite(span) & (span > 2 * np.pi))
    L = characteristic_length(m)
    hits = 0
    for i, q in enumerate(Q):
        d = np.abs(r.q[i, :r.count[i]] - q)
        d[:, mod] = np.abs(np.remainder(d[:, mod] + np.pi, 2 * np.pi) - np.pi)
        d[:, ~rot] /= L
        hits += bool(len(d)) and d.max(axis=1).min() < 1e-5
    return hits / len(Q)


def kernel_time(m, task: str, Ts: np.ndarray, backend: str, repeats: int = 5) -> float:
    """Median µs a pose of the closed form's candidates (the solve alone: every
    branch, each checked by its forward kinematics), ``backend`` "c" or "numpy"."""
    from reconkin.ik import closed_form
    cf = closed_form.closed_form(m, task)
    closed_form.verified(m, cf, Ts[:4], 1e-6, 1e-6, backend=backend)        # built here
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        closed_form.verified(m, cf, Ts, 1e-6, 1e-6, backend=backend)
        times.append(time.perf_counter() - t)
    return float(np.median(times)) / len(Ts) * 1e6


def all_solutions(machines: list, targets: int, batch: int, backend: str) -> None:
    """ikine_all (median a call), ikine_all_batch (per pose) and the closed form's
    kernel (per pose, compiled and NumPy), against one ik_LM."""
    print("| machine | task | method | generating configuration found | mean solutions | "
          "median µs / ikine_all | µs / pose, ikine_all_batch N | µs / pose, closed-form "
          "kernel (C / NumPy) |")
    print("|---|---|---|---|---|---|---|---|")
    kernels = []
    for name in machines:
        m = reconkin.load(name)
        task = TASKS.get(name, ("pose",))[0]
        lim = np.where(np.isfinite(m.limits), m.limits, np.sign(m.limits) * np.pi)
        rng = np.random.default_rng(7)
        Q = rng.uniform(lim[:, 0], lim[:, 1], (3 * batch, m.n))
        Q = Q[m.singular_values(Q, task=task)[:, -1] > 0.05][:batch]   # not singular
        Ts = m.fkine_batch(Q)
        ikine_all_batch(m, Ts[:2], task=task, backend=backend)      # built here
        times = []
        for T in Ts[:targets]:
            t = time.perf_counter()
            ikine_all(m, T, task=task, backend=backend)
            times.append(time.perf_counter() - t)
        t = time.perf_counter()
        r = ikine_all_batch(m, Ts, task=task, backend=backend)
        per_pose = (time.perf_counter() - t) / len(Ts)
        kernel = "–"
        if r.method == "closed-form":
            c, p = kernel_time(m, task, Ts, "c"), kernel_time(m, task, Ts, "numpy")
            kernels.append(c)
            kernel = f"{c:.2f} / {p:.1f}"
        print(f"| {name} | {task} | {r.method} | {found_rate(m, Q, r):.2%} of {len(Ts)} | "
              f"{r.count.mean():.2f} | {np.median(times) * 1e6:.0f} | "
              f"{per_pose * 1e6:.0f} (N={len(Ts)}) | {kernel} |", flush=True)
    m = reconkin.load("pa10-6c")
    robot = rtb_pa10(m)
    if robot is None:
        print("\n(roboticstoolbox not installed: no ik_LM in this run)")
        return
    times = [rtb_solve(robot, m, T)[0] for T in m.fkine_batch(random_q(m, targets, 1))]
    lm = float(np.median(times)) * 1e6
    print(f"\nOne roboticstoolbox ik_LM (C++) solve of the PA10 from q0 = 0 in the same "
          f"run: median {lm:.0f} µs; 1/60 of it: {lm / 60:.2f} µs"
          + (f"; the compiled closed-form kernel: {min(kernels):.2f}–{max(kernels):.2f} µs "
             f"a pose" if kernels else ""))


def plans(machines: list, poses: int, repeats: int = 5) -> None:
    """follow on a path of ``poses`` poses (a joint-space line between two random
    configurations, within the limits): the global plan and the greedy one, median
    ms of ``repeats`` runs, and what each reports."""
    print("| machine | task | nodes | global plan (ms) | greedy (ms) | events, global | "
          "events, greedy |")
    print("|---|---|---|---|---|---|---|")
    for name in machines:
        m = reconkin.load(name)
        task = TASKS.get(name, ("pose",))[0]
        Q = np.linspace(random_q(m, 1, 4)[0], random_q(m, 1, 5)[0], poses) * 0.5
        Tp = m.fkine_batch(Q)
        follow(m, Tp[:5], task=task)                  # kernels and seed table built here
        out = {}
        for plan in ("global", "greedy"):
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                r = follow(m, Tp, task=task, plan=plan)
                times.append(time.perf_counter() - t)
            out[plan] = (float(np.median(times)) * 1e3, len(r.events))
        from reconkin.ik import closed_form
        kind = "closed form" if closed_form.closed_form(m, task) else "tracked"
        print(f"| {name} | {task} | {kind} | {out['global'][0]:.0f} | "
              f"{out['greedy'][0]:.0f} | {out['global'][1]} | {out['greedy'][1]} |",
              flush=True)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--targets", type=int, default=1000)
    p.add_argument("--batch", type=int, default=10000)
    p.add_argument("--path", type=int, default=1000)
    p.add_argument("--machines", default=",".join(TASKS))
    p.add_argument("--backend", default="auto")
    p.add_argument("--seeds", type=int, default=None,
                   help="size of the seed table (default reconkin.ik.DEFAULT_SEEDS; 0: none)")
    p.add_argument("--all-solutions", action="store_true",
                   help="measure ikine_all and ikine_all_batch instead")
    p.add_argument("--plans", action="store_true",
                   help="measure follow's global and greedy plans on a --path path instead")
    a = p.parse_args()
    if a.plans:
        plans(a.machines.split(","), a.path)
        return
    if a.all_solutions:
        all_solutions(a.machines.split(","), a.targets, a.batch, a.backend)
        return
    opt = {} if a.seeds is None else {"seeds": a.seeds}
    print("| machine | task | success (single) | median µs / ikine | false successes "
          "(unreachable) | µs / pose, ikine_batch N | batch success | path of "
          f"{a.path} poses (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.machines.split(","):
        m = reconkin.load(name)
        for task in TASKS.get(name, ("pose", "position")):
            ikine_batch(m, m.fkine_batch(random_q(m, 2, 0)), task=task,
                        backend=a.backend, **opt)      # kernels and seed table built here
            Ts = m.fkine_batch(random_q(m, a.targets, 1))
            times, ok = [], 0
            for T in Ts:
                t = time.perf_counter()
                ok += ikine(m, T, task=task, **opt).success
                times.append(time.perf_counter() - t)
            bad = ikine_batch(m, unreachable(m, a.targets, 2), task=task, restarts=3,
                              backend=a.backend, **opt)
            Tb = m.fkine_batch(random_q(m, a.batch, 3))
            t = time.perf_counter()
            b = ikine_batch(m, Tb, task=task, backend=a.backend, **opt)
            per_pose = (time.perf_counter() - t) / a.batch
            Qp = np.linspace(random_q(m, 1, 4)[0], random_q(m, 1, 5)[0], a.path)
            Tp = m.fkine_batch(Qp)
            t = time.perf_counter()
            r = follow(m, Tp, task=task, q0=Qp[0])
            tp = time.perf_counter() - t
            print(f"| {name} | {task} | {ok}/{a.targets} | {np.median(times) * 1e6:.0f} | "
                  f"{int(bad.success.sum())}/{a.targets} | {per_pose * 1e6:.1f} (N={a.batch}) | "
                  f"{int(b.success.sum())}/{a.batch} | {tp:.2f} ({r.reachable_fraction:.0%} "
                  f"reached) |", flush=True)
    rtb_comparison(a.targets)


if __name__ == "__main__":
    main()
