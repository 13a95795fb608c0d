"""Benchmark of reconkin.ik and reconkin.path: success rates, false successes, timings.

Usage: ``python bench/ik.py [--targets 1000] [--batch 10000] [--path 1000]
[--machines pa10-6c,...] [--backend auto] [--seeds K]``; prints a Markdown table (the one in
docs/ik.md), then, when the Robotics Toolbox is installed, its ``ik_LM`` (C++) on the
PA10 on the same targets. Timings are medians (single calls) or totals divided by the
count (batch, path).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import reconkin
from reconkin.frames import pose_from_xyzrpy
from reconkin.ik import ikine, ikine_batch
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


def rtb_comparison(targets: int) -> None:
    """The Robotics Toolbox's ik_LM (C++) on the PA10, same kind of targets."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("\n(roboticstoolbox not installed: no comparison)")
        return
    m = reconkin.load("pa10-6c")
    robot = rtb.DHRobot([rtb.RevoluteDH(d=j.d / 1000, a=j.a / 1000, alpha=j.alpha_rad,
                                        offset=j.theta_rad,
                                        qlim=np.where(np.isfinite(lim), lim, [-np.pi, np.pi]))
                         for j, lim in zip(m.joints, m.limits)])
    Ts = m.fkine_batch(random_q(m, targets, 1))
    times, ok, ours_t, ours_ok = [], 0, [], 0
    for T in Ts:
        Tm = T.copy()
        Tm[:3, 3] /= 1000
        t = time.perf_counter()
        sol = robot.ik_LM(Tm, q0=np.zeros(6))
        times.append(time.perf_counter() - t)
        ok += bool(sol.success) and np.allclose(m.fkine(sol.q)[:3, 3], T[:3, 3], atol=1e-2)
        t = time.perf_counter()
        ours_ok += ikine(m, T).success
        ours_t.append(time.perf_counter() - t)
    print(f"\nPA10 pose, {targets} targets from q0 = 0: roboticstoolbox ik_LM (C++) "
          f"{ok}/{targets} success (checked within 10 µm), median {np.median(times) * 1e6:.0f} µs; reconkin "
          f"ikine {ours_ok}/{targets}, median {np.median(ours_t) * 1e6:.0f} µs")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--targets", type=int, default=1000)
    p.add_argument("--batch", type=int, default=10000)
    p.add_argument("--path", type=int, default=1000)
    p.add_argument("--machines", default=",".join(TASKS))
    p.add_argument("--backend", default="auto")
    p.add_argument("--seeds", type=int, default=None,
                   help="size of the seed table (default reconkin.ik.DEFAULT_SEEDS; 0: none)")
    a = p.parse_args()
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
