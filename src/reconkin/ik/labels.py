"""The branch label of each solution of a target: which configuration it is.

Labels (:func:`labels`), one short string per solution, formed by the first rule
that applies:

* a 6R arm with a spherical wrist (a₄ = a₅ = d₅ = 0): shoulder ``R``/``L`` (the
  wrist centre on the side of frame 1's x axis, or the other side), elbow ``U``/``D``
  (joint 3's axis above or below the line from joint 2's axis to the wrist centre,
  "above" along joint 1's axis), wrist ``N``/``F`` (sin q5 < 0 or > 0, ``0`` on
  the wrist singularity): ``"RUN"``; for the PUMA 560 these are the configurations
  ``l``/``r``, ``u``/``d``, ``n``/``f`` of the Robotics Toolbox's ``ikine_a``;
* a machine with two R joints in the tool-axis task (a 5-axis machine): ``A+``,
  ``A-`` or ``A0`` by the sign of the tilt axis, the R joint at whose value 0 the
  tool axis lies on the other rotary axis (the pole), whatever its letter;
* otherwise one ``+``/``-`` per R joint, the sign of sin q (``"+-+"``; ``"T"`` for a
  machine of T joints only).

A label that names more than one solution of a target (the wraps, or two solutions
the rule does not tell apart) gets a counter from the second on: ``"RUN"``,
``"RUN.2"``.
"""

from __future__ import annotations

import math

import numpy as np

from ..algebra import ARRAY
from ..compiled_state import compiled
from ..kinematics import chain
from ..model import MachineModel as Machine
from ..tasks import check_task
from ..transforms import numeric_links

__all__ = ["labels"]

#: |sin q| (or |q| of a tilt axis) at or below which a label's sign is ``0``.
_ZERO = 1e-6


def labels(machine: Machine, Q: np.ndarray, task: str = "pose",
           group: np.ndarray | None = None) -> tuple:
    """The branch label of each solution (row of ``Q``), distinct within each group
    (``group``: the target of each row; default all one target; module docstring).

    Examples
    --------
    >>> import numpy as np, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> labels(m, np.array([[0.3, 0.5, 1.0, 0.2, 0.7, 0.1], [0.3, 0.5, 1.0, 0.2, -0.7, 0.1]]))
    ('RUF', 'RUN')
    """
    kind, tilt = compiled(machine).part("labels", lambda: _label_kind(machine))
    if kind == "arm":
        raw = _arm_labels(machine, Q)
    elif kind == "five-axis" and check_task(task) == "tool-axis":
        raw = ["A" + _sign(q[tilt]) for q in Q.tolist()]
    else:
        rot = [j for j, row in enumerate(machine.dh) if row.rot]
        raw = ["".join(_sign(math.sin(q[j])) for j in rot) or "T" for q in Q.tolist()]
    return tuple(_counted(list(raw), np.zeros(len(raw), dtype=np.int64) if group is None
                          else np.asarray(group, dtype=np.int64)))


def _counted(raw: list, group: np.ndarray) -> list:
    """``raw`` with a counter from the second on of each label repeated in a group
    (``"RUN"``, ``"RUN.2"``), all rows at once."""
    if not raw:
        return []
    names, code = np.unique(np.array(raw, dtype=object).astype(str), return_inverse=True)
    key = group * len(names) + code
    order = np.argsort(key, kind="stable")
    k = key[order]
    start = np.r_[0, np.flatnonzero(np.diff(k)) + 1]
    count = np.empty(len(k), dtype=np.int64)
    count[order] = np.arange(len(k)) - np.repeat(start, np.diff(np.r_[start, len(k)])) + 1
    out = list(raw)
    for i in np.flatnonzero(count > 1).tolist():
        out[i] = f"{raw[i]}.{count[i]}"
    return out


def _label_kind(machine: Machine) -> tuple:
    """``("arm", None)``, ``("five-axis", tilt joint)`` or ``("generic", None)``."""
    j = machine.joints
    rot = [k for k, row in enumerate(machine.dh) if row.rot]
    if (machine.n == 6 and len(rot) == 6 and j[3].a == 0 and j[4].a == 0
            and j[4].d == 0):
        return "arm", None
    if len(rot) == 2:
        lo, hi = machine.limits[:, 0], machine.limits[:, 1]
        q = np.clip(np.zeros(machine.n), lo, hi)
        for tilt, other in (rot, rot[::-1]):
            a, b = q.copy(), q.copy()
            a[tilt] = b[tilt] = 0.0
            b[other] = a[other] + 1.0
            za, zb = machine.fkine(a)[:3, 2], machine.fkine(b)[:3, 2]
            if np.abs(za - zb).max() < 1e-9:
                return "five-axis", tilt
    return "generic", None


def _arm_labels(machine: Machine, Q: np.ndarray) -> list:
    """Shoulder, elbow and wrist letters of each row of ``Q`` (a 6R arm with a
    spherical wrist), from the DH frames of all rows at once."""
    if not len(Q):
        return []
    frames = chain(numeric_links(machine, Q.T, ARRAY), ARRAY)

    def origin(k):
        f = frames[k]
        return np.array(np.broadcast_arrays(f[3], f[7], f[11], Q[:, 0]))[:3]
    f1 = frames[1]
    x1 = np.array(np.broadcast_arrays(f1[0], f1[4], f1[8], Q[:, 0]))[:3]
    s, e, w = origin(1), origin(2), origin(4)
    shoulder = (w * x1).sum(axis=0) >= 0                  # frame 0's origin at 0
    u, r = w - s, e - s
    along = (r * u).sum(axis=0) / np.maximum((u * u).sum(axis=0), 1e-300)
    elbow = r[2] - along * u[2] >= 0                      # along joint 1's axis z0
    wrist = np.sin(Q[:, 4])
    letters = np.char.add(np.char.add(np.where(shoulder, "R", "L"), np.where(elbow, "U", "D")),
                          np.where(np.abs(wrist) <= _ZERO, "0", np.where(wrist > 0, "F", "N")))
    return letters.tolist()


def _sign(x: float) -> str:
    return "0" if abs(x) <= _ZERO else ("+" if x > 0 else "-")
