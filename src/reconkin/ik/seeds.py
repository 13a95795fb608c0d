"""The seed table: start values of the inverse kinematics nearest to a target.

Per machine (kept in its compiled state) and table size K, K joint vectors are drawn
once with a fixed seed (:data:`TABLE_SEED`) uniformly within the limits (R joints without limits in ±π,
T joints without limits in ±L, as the random restarts), and their tool poses are
computed once (no code generated per machine). A target starts from the seed whose pose is
nearest to it, in the solver's own measure of error::

    d² = |p − p*|² / L² + (task's orientation term)

with the orientation term ``3 − tr(R*ᵀ R)`` for ``"pose"`` (``≈ θ²`` for a small
angle θ), ``2 (1 − z·z*)`` for ``"tool-axis"`` (``≈ θ²`` of the tool axes) and 0 for
``"position"`` (each task's ``seed_position``, ``seed_orientation`` f and
``seed_weight``, :class:`reconkin.tasks.Task`: the term is
``const − weight · f(R) · f(R*)``). Expanded, ``d²`` is a constant per seed minus one
dot product with the target's features, so K seeds cost one matrix–vector product per
target (one matrix product per chunk of targets in a batch). The next-nearest seeds
are the first restarts. The table is seeded, so results are reproducible.
"""

from __future__ import annotations

import threading

import numpy as np

from ..support import memory
from ..compiled_state import compiled
from ..model import MachineModel as Machine
from ..tasks import Task
from .targets import _random_q

__all__ = ["DEFAULT_SEEDS", "TABLE_SEED"]

#: Size K of the seed table (``seeds=`` of :func:`reconkin.ik.ikine`).
DEFAULT_SEEDS = 4096
#: Seed of the random generator that draws the table (fixed: the same table always).
TABLE_SEED = 20140101

#: Peak bytes of building the table per seed and joint (at least 6 joints counted):
#: measured for the PA10-6C, about 750 B a seed at 10^5 and 10^6 seeds, with a margin.
TABLE_BYTES = 170

_LOCK = threading.Lock()
_CHUNK = 256       # targets per (chunk, K) distance matrix in a batch (in cache)
_BLAS_ONE_THREAD = 262144
#: A batch's first attempt looks for the nearest seed among this many of the
#: table (the cost of the (N, K) distances); its restarts among all K.
BATCH_FIRST = 1024


class _Table:
    """K joint vectors and the features of their tool poses, per task."""

    def __init__(self, machine: Machine, K: int, ctx, backend: str) -> None:
        rng = np.random.default_rng(TABLE_SEED)
        Q = _random_q(rng, K, ctx.lo, ctx.hi, ctx.rot, ctx.L)
        Q = np.clip(Q, ctx.lo, ctx.hi)
        T = ctx.fkine_batch(Q, backend)
        self.Q, self.K = Q, K
        self.q_lists = Q.tolist()
        self.Qs = Q / ctx.col_scale       # scaled joint units (T joints / L)
        self._aug: dict = {}
        self.T = T
        self.L = ctx.L
        self._features: dict = {}

    def features(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """``(F, c)`` of the K seeds for ``task``: score = c_k − F_k · w(target),
        d² = score + |p*/L|² + const; computed on first use."""
        value = self._features.get(task)
        if value is None:
            T, K = self.T, self.K
            P = T[:, :3, 3][:, list(task.seed_position)] / self.L
            R = [T[:, i, j] for i in range(3) for j in range(3)]
            F = np.hstack([P] + [x[:, None] for x in task.seed_orientation(R)])
            value = self._features[task] = (np.ascontiguousarray(F.reshape(K, -1)),
                                            (P * P).sum(axis=1))
        return value

    def weights(self, Tt: np.ndarray, task: Task) -> np.ndarray:
        """The target features ``w`` (shape (..., f)) of ``score = c − F · w``."""
        pt = Tt[..., :3, 3][..., list(task.seed_position)] * (2.0 / self.L)
        R = [Tt[..., i, j] for i in range(3) for j in range(3)]
        f = [task.seed_weight * x for x in task.seed_orientation(R)]
        return np.concatenate([pt] + [x[..., None] for x in f], -1)

    def scores(self, Tt: np.ndarray, task: Task) -> np.ndarray:
        """``−d²`` up to a constant per target, shape (K,), for one target (4, 4)
        (float32):
        the nearest seed is the argmax. One product of the augmented features
        ``[F, −c]`` with ``[w, 1]`` (w built from plain floats: cheaper than NumPy's
        small-array calls)."""
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = Tt.tolist()
        k = 2.0 / self.L
        p = (px, py, pz)
        w = [p[i] * k for i in task.seed_position]
        weight = task.seed_weight
        w += [weight * x for x in task.seed_orientation((r00, r01, r02, r10, r11, r12,
                                                         r20, r21, r22))]
        w.append(1.0)
        return np.array(w, dtype=np.float32) @ self._rows(task)

    def _rows(self, task: Task) -> np.ndarray:
        """``[F, −c]ᵀ`` of all K seeds, shape (f + 1, K), in float32 (a ranking
        needs no more; the product is then twice as fast)."""
        key = (task, None)
        Fr = self._aug.get(key)
        if Fr is None:
            F, c = self.features(task)
            Fr = self._aug[key] = np.ascontiguousarray(np.hstack([F, -c[:, None]]).T,
                                                       dtype=np.float32)
        return Fr

    def nearest_batch(self, Tt: np.ndarray, task: Task, count: int,
                      limit: int | None = None) -> np.ndarray:
        """Indices (N, count) of the ``count`` nearest seeds of each target, nearest
        first, among the first ``limit`` seeds of the table (all by default; the
        table is drawn i.i.d., so a prefix is a smaller table of its own)."""
        F, c = self.features(task)
        K = len(c) if limit is None else min(limit, len(c))
        count = min(count, K)
        Fa = self._augmented(task, K)         # [F, −c]: −score = Fa · [w, 1]
        N = len(Tt)
        out = np.empty((N, count), dtype=np.intp)
        W = np.concatenate([self.weights(Tt, task), np.ones((N, 1))], axis=1)
        # chunks small enough that OpenBLAS runs each product on one thread (its
        # threshold: m·n·k < 65536 · 4); threads on busy shared cores cost 3-30x
        chunk = max(8, min(_CHUNK, _BLAS_ONE_THREAD // (K * Fa.shape[0])))
        for s in range(0, N, chunk):
            D = W[s:s + chunk] @ Fa                      # (chunk, K): −score
            if count == 1:
                out[s:s + chunk, 0] = D.argmax(axis=1)
                continue
            idx = np.argpartition(-D, count - 1, axis=1)[:, :count]
            order = np.argsort(-np.take_along_axis(D, idx, 1), axis=1)
            out[s:s + chunk] = np.take_along_axis(idx, order, 1)
        return out

    def _augmented(self, task: Task, K: int) -> np.ndarray:
        key = (task, K)
        Fa = self._aug.get(key)
        if Fa is None:
            F, c = self.features(task)
            Fa = self._aug[key] = np.ascontiguousarray(np.hstack([F[:K], -c[:K, None]]).T)
        return Fa


def table(machine: Machine, K: int, ctx, backend: str = "reference") -> _Table:
    """The seed table of size ``K`` of ``machine``, kept in its compiled state
    (:func:`reconkin.compiled`, with the solver's context); its poses from the
    compiled solver's kinematics (``backend="c"``) or the reference batch (the same
    to rounding)."""
    tables = compiled(machine).part("seeds", dict)
    t = tables.get(K)
    if t is None:
        memory.require(K * max(machine.n, 6) * TABLE_BYTES,
                       f"the seed table of seeds={K:,}", "give fewer seeds")
        with _LOCK:                        # one thread draws it, the others wait
            t = tables.get(K)
            if t is None:
                t = tables[K] = _Table(machine, K, ctx, backend)
    return t
