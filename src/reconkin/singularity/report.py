"""The report of a singularity analysis: its types and their JSON form.

:class:`SingularityReport` is what
:func:`~reconkin.singularity.conditions.singular_conditions` returns: the determinant
of the Jacobian (paper eq. 14–17, Filiposka, Djuric, ElMaraghy 2014) or its Gram
determinant, as a constant times irreducible factors. Each factor that can vanish is a
:class:`Condition`; a factor proved never to vanish is a :class:`NonvanishingFactor`.
Every ``to_json`` gives a JSON-ready dict whose expressions are strings that
``sympy.sympify`` parses. :class:`CheckError` is raised when a symbolic result
disagrees with the numeric Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..support.display import Table, Tabular, number, one_line
from ..errors import InternalError
from ..options import SINGULARITY_METHODS
from ..transforms import format_expr

__all__ = ["Condition", "NonvanishingFactor", "SingularityReport", "CheckError",
           "METHODS", "CLASSES"]


class CheckError(InternalError):
    """A symbolic result disagreed with the numeric Jacobian: a bug, never bad input."""


@dataclass(frozen=True)
class Condition:
    """One irreducible factor ``expr`` of the determinant: the machine is singular
    where ``expr = 0``.

    Attributes
    ----------
    expr : sympy.Expr
        The factor, in q1..qn and the geometry symbols left symbolic.
    joints : tuple of int
        The joints (1-based) whose variables appear in ``expr``.
    cls : str
        One of :data:`CLASSES` (see :mod:`~reconkin.singularity.classification`).
    power : int
        Multiplicity of the factor in the determinant.
    block : {"arm", "wrist", "full", "gram"}
        Where it came from: ``det J11``, ``det J22``, the full det J (of the square
        task Jacobian), or the Gram determinant.
    points : int
        Number of points found on ``expr = 0`` at which the Jacobian was verified
        rank-deficient (0: none found, e.g. a factor without real zeros).
    """

    expr: sp.Expr
    joints: tuple[int, ...]
    cls: str
    power: int = 1
    block: str = "full"
    points: int = 0

    def __str__(self) -> str:
        return f"{format_expr(self.expr)} = 0"

    def to_json(self) -> dict:
        """A dict whose ``expr`` is a string that ``sympy.sympify`` parses."""
        return {"expr": format_expr(self.expr), "condition": str(self), "class": self.cls,
                "joints": list(self.joints), "power": self.power, "block": self.block,
                "points_checked": self.points}


@dataclass(frozen=True)
class NonvanishingFactor:
    """A factor of the determinant that never vanishes on the joint space: not a
    singular condition, but part of the product (``determinant = constant · Π
    factors · Π nonvanishing``).

    Proved by a grid over ``[-π, π]^k`` of its k (rotational) joints and a bound of
    its partial derivatives (:mod:`~reconkin.singularity.signs`).

    Attributes
    ----------
    expr : sympy.Expr
        The factor, in q1..qn only (numeric coefficients).
    joints : tuple of int
        The joints (1-based) whose variables appear in ``expr``.
    power : int
        Multiplicity of the factor in the determinant.
    block : {"arm", "wrist", "full", "gram"}
        As for :class:`Condition`.
    sign : {1, -1}
        The sign of ``expr`` everywhere.
    lower_bound : float
        A proved lower bound of ``|expr|`` over all poses (> 0).
    grid : int
        Number of grid points of the proof.
    """

    expr: sp.Expr
    joints: tuple[int, ...]
    power: int
    block: str
    sign: int
    lower_bound: float
    grid: int

    def __str__(self) -> str:
        return f"{format_expr(self.expr)} != 0"

    def to_json(self) -> dict:
        """A dict whose ``expr`` is a string that ``sympy.sympify`` parses."""
        return {"expr": format_expr(self.expr), "joints": list(self.joints),
                "power": self.power, "block": self.block, "sign": self.sign,
                "lower_bound": self.lower_bound, "grid_points": self.grid}


@dataclass(frozen=True)
class SingularityReport(Tabular):
    """What :func:`~reconkin.singularity.conditions.singular_conditions` found.

    Attributes
    ----------
    machine : str
    n : int
    method : {"wrist-decoupled", "full", "gram"}
    quantity : str
        ``"det J"`` (square task Jacobian), ``"det(J^T J)"`` (n < rows) or
        ``"det(J J^T)"`` (n > rows).
    constant : sympy.Expr
        The numeric (or geometric) constant of the factorisation (a Float when the
        geometry has angles whose sine and cosine are not exact).
    factors : tuple of Condition
        The singular conditions.
    determinant : sympy.Expr or None
        ``constant · Π factor**power · Π nonvanishing**power`` (for ``"gram"`` the Gram
        determinant, its factors being those of the gcd of the maximal minors);
        ``None`` when not computed (``complete`` False, or a Gram determinant too large).
    nonvanishing : tuple of NonvanishingFactor
        Factors proved never to vanish: part of the product, not conditions.
    singular_everywhere : bool
        The quantity is identically zero: the structure never has full rank.
    complete : bool
        False when the polynomials grew past ``max_terms`` (then ``notes`` says so).
    geometry : {"numeric", "symbolic"}
    substitutions : dict
        Geometry symbol name -> value, as applied.
    notes : tuple of str
    seconds : float
        Wall time of the call.
    task : {"pose", "position", "tool-axis"}
        The task whose Jacobian (:mod:`reconkin.tasks`, at the tool point) was
        analysed.
    rows : int
        Its number of rows (6, 3, 5).
    """

    machine: str
    n: int
    method: str
    quantity: str
    constant: sp.Expr
    factors: tuple[Condition, ...]
    determinant: sp.Expr | None
    singular_everywhere: bool
    complete: bool = True
    geometry: str = "numeric"
    substitutions: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    nonvanishing: tuple[NonvanishingFactor, ...] = ()
    task: str = "pose"
    rows: int = 6

    def _table(self) -> Table:
        """The conditions as a table (``str()``, notebooks): condition, class, joints,
        power, block, points checked; the factors that never vanish after them."""
        rows = [(str(c), c.cls, ",".join(map(str, c.joints)) or "-", str(c.power),
                 c.block, str(c.points)) for c in self.factors]
        rows += [(str(f), "never zero", ",".join(map(str, f.joints)) or "-", str(f.power),
                  f.block, f"|f| >= {number(f.lower_bound, 3)}") for f in self.nonvanishing]
        notes = []
        if self.singular_everywhere:
            notes.append(f"{self.quantity} is identically zero: singular everywhere")
        if self.determinant is not None:
            notes.append(f"{self.quantity} = {one_line(format_expr(self.determinant), 400)}")
        notes += [f"note: {n}" for n in self.notes]
        if not self.complete:
            notes.append("incomplete: see the notes")
        title = (f"{one_line(self.machine, 80)}: singular conditions, {self.quantity} by "
                 f"{self.method}, {self.task} task ({self.rows}x{self.n}), constant "
                 f"{one_line(format_expr(self.constant), 60)}")
        return Table(title, ("condition", "class", "joints", "power", "block",
                             "points checked"), rows, notes)

    def to_json(self) -> dict:
        """A JSON-ready dict; every expression is a string ``sympy.sympify`` parses."""
        return {
            "machine": self.machine, "n": self.n, "task": self.task, "rows": self.rows,
            "method": self.method,
            "quantity": self.quantity, "geometry": self.geometry,
            "substitutions": {k: format_expr(v) for k, v in self.substitutions.items()},
            "constant": _json_expr(self.constant),
            "determinant": _json_expr(self.determinant),
            "singular_everywhere": self.singular_everywhere, "complete": self.complete,
            "factors": [c.to_json() for c in self.factors],
            "nonvanishing": [c.to_json() for c in self.nonvanishing],
            "notes": list(self.notes),
            "seconds": round(self.seconds, 4),
        }


def _json_expr(expr) -> str | None:
    """``format_expr(expr)``, or ``None`` (JSON null) for a value that is missing or not
    finite (the ``nan`` constant of an incomplete report): JSON has no NaN/Infinity."""
    if expr is None:
        return None
    expr = sp.sympify(expr)
    if expr.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        return None
    return format_expr(expr)


METHODS = SINGULARITY_METHODS
"""The determinant strategies of :func:`~reconkin.singularity.conditions.singular_conditions`
(:mod:`~reconkin.singularity.determinants`)."""

CLASSES = ("wrist", "elbow", "shoulder", "translational", "tool-axis", "geometry", "other")
"""The classes of a condition (:mod:`~reconkin.singularity.classification`)."""
