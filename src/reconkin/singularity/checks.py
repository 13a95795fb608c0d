"""Numeric checks of the symbolic results against the Jacobian of the machine.

The Jacobian checked against is the task Jacobian :meth:`reconkin.Machine.jacobian`
with ``task=`` (paper eq. 14–17, Filiposka, Djuric, ElMaraghy 2014; world frame, at
the tool point, rows of :mod:`reconkin.tasks`), evaluated at random poses of numeric
instances (:mod:`~reconkin.singularity.values`):

- ``_check_equal``: a simplified factor equals its unsimplified polynomial (the
  package's one random-point equality check, :func:`reconkin.symbolic.simplify.check_equal`);
- ``_check_product``: ``constant · Π factors`` equals the numeric det J, or
  ``det(JᵀJ)`` / ``det(JJᵀ)`` when J (k rows) is not square (``_quantity``), within
  ``rtol`` times a Hadamard-type bound (``_quantity_scale``);
- ``_rank_ratio``: σ_min/σ_max of J with unit columns, 0 exactly where the rank drops
  below ``min(k, n)``, the test that a pose on a condition is singular.

A failure raises :class:`~reconkin.singularity.report.CheckError`.
"""

from __future__ import annotations

import numpy as np

from ..symbolic.simplify import SimplificationError, check_equal
from .report import CheckError
from .values import _random_q, _sampler

__all__: list[str] = []


def _quantity(J: np.ndarray) -> float:
    """det J (square), det(JᵀJ) (fewer columns than rows) or det(JJᵀ) (more)."""
    k, n = J.shape
    if n == k:
        return float(np.linalg.det(J))
    return float(np.linalg.det(J.T @ J if n < k else J @ J.T))


def _quantity_scale(J: np.ndarray) -> float:
    """Hadamard-type bound of |quantity|: product of column norms (square J), squared
    for the Gram determinants (n > k rows: the k largest column norms, or Hadamard's
    bound Π row norms², whichever is larger)."""
    k, n = J.shape
    cols = np.linalg.norm(J, axis=0)
    if n == k:
        return float(np.prod(cols))
    if n < k:
        return float(np.prod(cols) ** 2)
    return max(float(np.prod(np.sort(cols)[-k:]) ** 2),
               float(np.prod(np.linalg.norm(J, axis=1)) ** 2))


def _rank_ratio(J: np.ndarray) -> float:
    """σ_min/σ_max of J with unit columns: 0 exactly where the rank drops below
    min(rows, n)."""
    norms = np.linalg.norm(J, axis=0)
    # a column at the rounding level of the largest (a joint that does not move the
    # task, e.g. the spin of the tool for "tool-axis") is zero, not a unit column
    zero = norms <= 1e-10 * max(float(norms.max(initial=0.0)), 1e-300)
    norms[zero] = 1.0
    s = np.linalg.svd(np.where(zero, 0.0, J) / norms, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def _check_equal(raw, simple, insts, rng, rtol, points: int = 3):
    """A simplified factor equals its unsimplified form at ``points`` random poses of
    every instance (:func:`reconkin.symbolic.simplify.check_equal`, within ``1000·rtol``)."""
    for inst in insts:
        try:
            check_equal([raw], [simple], _sampler(inst), n_points=points, rtol=1e3 * rtol,
                        rng=rng, what="factor")
        except SimplificationError:
            raise CheckError(f"simplification changed a factor: {raw} -> {simple}") from None


def _check_product(determinant, ev, insts, rng, samples, rtol, task="pose"):
    """The product of the factors equals the numeric det J (or Gram determinant) of
    the task Jacobian :meth:`reconkin.Machine.jacobian` (``task=``) at random poses,
    within ``rtol`` times the Hadamard-type bound of :func:`_quantity_scale`."""
    for inst in insts:
        Q = _random_q(inst, rng, samples)
        got = ev(determinant, Q, inst.values)
        for q, g in zip(Q, got):
            J = _task_jacobian(inst.machine, q, task)
            want, scale = _quantity(J), _quantity_scale(J)
            if not abs(g - want) <= rtol * max(scale, 1e-300):
                raise CheckError(f"{inst.machine.name}: product of factors {g:.12g} != "
                                 f"numeric {want:.12g} at q={q.tolist()}")


def _task_jacobian(machine, q, task: str = "pose") -> np.ndarray:
    """The numeric task Jacobian at ``q`` (world frame, tool point,
    :meth:`reconkin.Machine.jacobian` with ``task=``); the 6-row one for ``"pose"``."""
    return machine.jacobian(q, task=task)
