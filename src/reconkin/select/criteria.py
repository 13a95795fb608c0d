"""The criteria structures are ranked by (:data:`CRITERIA`), chosen by name
(:func:`check_rank_by`), and how two values of one criterion compare
(:data:`RANK_RTOL`).

Each criterion reads one figure of an :class:`~.evaluation.Evaluation` or of its
summary dict, and says whether larger or smaller is better:

============== ======================= ===============================================
name           figure                  better
============== ======================= ===============================================
reach          ``reach_fraction``      larger
condition      ``worst_condition``     smaller (none reached: worst)
travel         ``travel``              smaller
jumps          ``jumps`` (how many)    fewer
range-use      ``range_use``           smaller (none reached: worst)
size           ``size``                smaller (none reached: worst)
manipulability ``min_manipulability``  larger (none reached: worst)
============== ======================= ===============================================

Examples
--------
>>> check_rank_by("reach, size,manipulability")
('reach', 'size', 'manipulability')
>>> check_rank_by("reach,speed")
Traceback (most recent call last):
...
reconkin.errors.MachineError: rank_by: unknown criterion 'speed'; the criteria are reach, condition, travel, jumps, range-use, size, manipulability
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Sequence

from ..errors import MachineError
from ..support.display import one_line

__all__ = ["Criterion", "CRITERIA", "DEFAULT_RANK_BY", "DEFAULT_PARETO", "RANK_RTOL",
           "check_rank_by", "check_rtol", "figure", "close"]

#: Two values of a criterion are equal when they differ by at most RANK_RTOL times
#: the larger magnitude: such structures tie on that criterion. Structures that are
#: mirror images of each other (twists of opposite sign) have the same figures up to
#: the solver's tolerance, about 1e-8 relative; RANK_RTOL is well above that and well
#: below differences that matter.
RANK_RTOL = 1e-6


def figure(e, key: str):
    """``key`` of an Evaluation (attribute) or of its summary (dict item)."""
    return e[key] if isinstance(e, Mapping) else getattr(e, key)


@dataclass(frozen=True)
class Criterion:
    """One criterion: its ``name``, the figure ``key`` it reads, and whether larger
    values are better."""

    name: str
    key: str
    larger_is_better: bool

    def cost(self, e) -> float:
        """The figure of ``e`` as a cost: smaller is better; a missing value (None or
        nan: no pose reached) is the worst, ``inf``."""
        v = figure(e, self.key)
        if self.key == "jumps":
            return float(len(v))
        if v is None or math.isnan(v):
            return math.inf
        return -float(v) if self.larger_is_better else float(v)


#: The criteria by name, in the order of the table above.
CRITERIA = {c.name: c for c in (
    Criterion("reach", "reach_fraction", True),
    Criterion("condition", "worst_condition", False),
    Criterion("travel", "travel", False),
    Criterion("jumps", "jumps", False),
    Criterion("range-use", "range_use", False),
    Criterion("size", "size", False),
    Criterion("manipulability", "min_manipulability", True),
)}

#: The default order (after feasibility): reach, worst condition, travel, jumps.
DEFAULT_RANK_BY = ("reach", "condition", "travel", "jumps")
#: The criteria of the Pareto front when none are chosen.
DEFAULT_PARETO = ("reach", "condition", "travel")


def check_rank_by(rank_by: "str | Sequence[str] | None", what: str = "rank_by",
                  default: Sequence[str] = DEFAULT_RANK_BY) -> tuple[str, ...]:
    """The criteria names of ``rank_by`` (a comma-separated string or a sequence of
    names; None: ``default``), checked: known, each once, at least one.

    Raises
    ------
    MachineError
        One line naming the bad name (``what`` names the option) and the valid ones.
    """
    if rank_by is None:
        return tuple(default)
    names = rank_by.split(",") if isinstance(rank_by, str) else list(rank_by)
    out: list[str] = []
    valid = ", ".join(CRITERIA)
    for name in names:
        if not isinstance(name, str):
            raise MachineError(f"{what}: criteria are names, got {type(name).__name__}; "
                               f"the criteria are {valid}")
        name = name.strip()
        if name not in CRITERIA:
            raise MachineError(f"{what}: unknown criterion {one_line(repr(name), 40)}; the "
                               f"criteria are {valid}")
        if name in out:
            raise MachineError(f"{what}: criterion {name!r} is given twice")
        out.append(name)
    return tuple(out)


def check_rtol(rtol: float, what: str = "rank_rtol") -> float:
    """``rtol`` as a float, checked: a finite number ≥ 0.

    Raises
    ------
    MachineError
        One line naming ``what``.
    """
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or \
            not math.isfinite(rtol) or rtol < 0:
        raise MachineError(f"{what} must be a finite number >= 0, got {rtol!r}")
    return float(rtol)


def close(a: float, b: float, rtol: float = RANK_RTOL) -> bool:
    """``a`` and ``b`` are equal within ``rtol`` of the larger magnitude (equal
    infinities are equal)."""
    if a == b:
        return True
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= rtol * max(abs(a), abs(b))
