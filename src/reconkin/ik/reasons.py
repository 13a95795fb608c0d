"""Why an inverse-kinematics call failed: beyond reach, blocked by a joint limit, near a
singularity, or not converged.

Each reason is decided by a check that holds whatever the solver did:

* **beyond reach**: the target position is farther from the base than any tool
  point can be, :func:`reach`;
* **blocked by a joint limit**: the best attempt ends with joints at their limits
  and the same solve with the limits removed succeeds; the joints named are those
  whose unconstrained solution lies outside their limits;
* **near a singularity**: the best attempt ends where the smallest singular value of
  the scaled task Jacobian (:mod:`reconkin.singularity.measures`) is at most
  ``near_singular`` (default :data:`NEAR_SINGULAR`): there the step the iteration
  needs is ill-determined, and the target may lie at the edge of the workspace;
* otherwise **not converged** (a local minimum, or too few attempts).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..compiled_state import compiled
from ..model import MachineModel as Machine

__all__ = ["NEAR_SINGULAR", "reach", "explain"]

#: σ_min of the scaled task Jacobian at or below which a failed attempt ended near a
#: singularity (its singular values are of order 1 away from one).
NEAR_SINGULAR = 1e-3


def reach(machine: Machine) -> float:
    """An upper bound of the distance from the base origin to the tool point, in the
    length unit (``inf`` when a translational joint has no limits).

    Each link moves the origin of the next frame by ``(a cos θ, a sin θ, d)`` in the
    frame before it (eq. 1), of length ``√(a² + d²)`` whatever the rotations; for a
    translational joint d ranges over ``d + qlim``. The tool adds the length of its
    offset. The sum bounds the distance (triangle inequality).

    Examples
    --------
    >>> import reconkin
    >>> reach(reconkin.load("pa10-6c"))
    1317.0
    """
    return compiled(machine).part("reach", lambda: _reach(machine))


def _reach(machine: Machine) -> float:
    total = 0.0
    for joint, (lo, hi) in zip(machine.joints, machine.limits):
        if joint.is_rotational:
            d = abs(joint.d)
        else:
            d = max(abs(joint.d + lo), abs(joint.d + hi))
        total += math.hypot(joint.a, d)
    tool = compiled(machine).frames[1]
    if tool is not None:
        total += float(np.linalg.norm(tool[:3, 3]))
    return total


def _distance(machine: Machine, Tt: np.ndarray) -> float:
    """Distance of the target position from the base origin (world frame)."""
    base = compiled(machine).frames[0]
    origin = np.zeros(3) if base is None else base[:3, 3]
    return float(np.linalg.norm(Tt[:3, 3] - origin))


def _without_limits(machine: Machine) -> Machine:
    """``machine`` with every joint's limits removed (and the table as written
    dropped: the kinematics use the standard table), made once and kept in the
    machine's compiled state (so are its own solver context and seed table)."""
    def build():
        joints = tuple(dataclasses.replace(j, qlim=None) for j in machine.joints)
        return dataclasses.replace(machine, joints=joints, modified=None)
    return compiled(machine).part("free", build)


def explain(machine: Machine, Tt: np.ndarray, q: np.ndarray, task: str, solve,
            near_singular: float = NEAR_SINGULAR) -> str:
    """Why the best attempt ``q`` at the target ``Tt`` (4×4) failed, in a few words.

    Parameters
    ----------
    machine : Machine
    Tt : ndarray, shape (4, 4)
    q : ndarray, shape (n,)
        The joint values of the best attempt.
    task : str
    solve : callable
        ``solve(machine, q0)``: the same solve on another machine (with its limits
        removed) from ``q0``; returns ``(q, success)``.
    near_singular : float, default NEAR_SINGULAR
        σ_min of the scaled task Jacobian at or below which ``q`` is near a
        singularity.

    Returns
    -------
    str
        ``"beyond the machine's reach (...)"``, ``"blocked by the joint limit of q3
        (...)"``, ``"not converged near a singularity (...)"`` or ``"not converged"``.
    """
    unit = f" {machine.length_unit}".rstrip()
    bound, distance = reach(machine), _distance(machine, Tt)
    if distance > bound:
        return (f"beyond the machine's reach (the target is {distance:.4g}{unit} from "
                f"the base, the tool point at most {bound:.4g}{unit})")
    lim = machine.limits
    at_limit = (q <= lim[:, 0]) | (q >= lim[:, 1])
    if at_limit.any():
        q_free, success = solve(_without_limits(machine), q)
        outside = (q_free < lim[:, 0]) | (q_free > lim[:, 1])
        if success and outside.any():
            units = [" rad" if j.is_rotational else unit for j in machine.joints]
            names = ", ".join(f"{machine.joint_names[k]} (limit "
                              f"{lim[k, int(q_free[k] > lim[k, 1])]:.4g}"
                              f"{units[k]}, needs {q_free[k]:.4g})"
                              for k in np.flatnonzero(outside))
            plural = "s" if outside.sum() > 1 else ""
            return (f"blocked by the joint limit{plural} of {names}: reached with the "
                    f"limits removed")
    from ..singularity.measures import singular_values
    sigma = float(singular_values(machine, q, task=task, backend="reference")[-1])
    if sigma <= near_singular:
        return (f"not converged near a singularity (sigma_min {sigma:.2g} of the scaled "
                f"task Jacobian)")
    return "not converged"
