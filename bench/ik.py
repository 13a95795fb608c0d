"""Benchmark of reconkin.ik and reconkin.path: success rates, false successes, timings.

Usage: ``python bench/ik.py [--targets 1000] [--batch 10000] [--path 1000]``; prints a
Markdown table (the one in docs/ik.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import reconkin
from reconkin.ik import ikine, ikine_batch, pose_from_xyzrpy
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


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--targets", type=int, default=1000)
    p.add_argument("--batch", type=int, default=10000)
    p.add_argument("--path", type=int, default=1000)
    p.add_argument("--machines", default="pa10-6c,cnc-fig1b")
    a = p.parse_args()
    print("| machine | task | success (single) | median µs / ikine | false successes "
          "(unreachable) | µs / pose, ikine_batch N | batch success | path of "
          f"{a.path} poses (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.machines.split(","):
        m = reconkin.load(name)
        m.fkine_batch(random_q(m, 2, 0)), m.jacobian_batch(random_q(m, 2, 0))  # kernels
        for task in ("pose", "position"):
            Ts = m.fkine_batch(random_q(m, a.targets, 1))
            times, ok = [], 0
            for T in Ts:
                t = time.perf_counter()
                ok += ikine(m, T, task=task).success
                times.append(time.perf_counter() - t)
            bad = ikine_batch(m, unreachable(m, a.targets, 2), task=task, restarts=3)
            Tb = m.fkine_batch(random_q(m, a.batch, 3))
            t = time.perf_counter()
            b = ikine_batch(m, Tb, task=task)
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


if __name__ == "__main__":
    main()
