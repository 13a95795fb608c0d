"""Scalar algebras for the kinematics of :mod:`reconkin.kinematics`.

An :class:`Algebra` names what the generic equations need beyond ``+``, ``-`` and
``*``: a zero, a one, sine and cosine (to make the links of a table) and an optional
``reduce`` hook applied to every entry the equations produce (the identities of the
unified model, or ``s² + c² = 1`` in a polynomial ring). The task errors of
:mod:`reconkin.tasks` (a rotation's logarithm) need more of a numeric algebra:
``/``, comparisons, ``|`` of two comparisons, ``abs``, and the ``sqrt``, ``atan2``
and ``where`` of the algebra. ``where(cond, then, otherwise)`` takes two functions
of no argument that return tuples of scalars, and gives ``then()`` where ``cond``
holds, else ``otherwise()`` (for floats only the branch taken is computed; for
arrays row by row; in C an ``if``). Instances:

* :data:`FLOAT`: Python floats, the scalar reference;
* :data:`ARRAY`: NumPy arrays of shape ``(N,)``, a batch of N poses at once;
* :func:`sympy_algebra`, :func:`symengine_algebra`: symbolic expressions (imported
  only when asked for: the numeric path never imports SymPy);
* a polynomial ring is made by :class:`reconkin.singularity.polys.PolyChain`.

Examples
--------
>>> FLOAT.cos(0.0), FLOAT.zero, FLOAT.reduce is None
(1.0, 0.0, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

import numpy as np

__all__ = ["Algebra", "FLOAT", "ARRAY", "sympy_algebra", "symengine_algebra",
           "symbolic_algebra"]


@dataclass(frozen=True)
class Algebra:
    """What the generic kinematics needs of a scalar type.

    Attributes
    ----------
    name : str
    zero, one : scalar
    sin, cos : callable or None
        Of one scalar; None where links are made elsewhere (a polynomial ring).
    reduce : callable or None
        Applied to every entry of every frame and column; None for none.
    sqrt, atan2, where : callable or None
        For the task errors (module docstring); None in the exact algebras.
    """

    name: str
    zero: Any
    one: Any
    sin: Callable | None = None
    cos: Callable | None = None
    reduce: Callable | None = None
    sqrt: Callable | None = None
    atan2: Callable | None = None
    where: Callable | None = None


def _float_where(cond: bool, then: Callable[[], tuple], otherwise: Callable[[], tuple]
                 ) -> tuple:
    return then() if cond else otherwise()


def _array_where(cond, then: Callable[[], tuple], otherwise: Callable[[], tuple]) -> tuple:
    """Row by row; a branch no row takes is not computed."""
    cond = np.asarray(cond)
    taken = np.count_nonzero(cond)
    if taken == cond.size:
        return then()
    if not taken:
        return otherwise()
    with np.errstate(all="ignore"):          # each branch is only valid where taken
        a, b = then(), otherwise()
    return tuple(np.where(cond, x, y) for x, y in zip(a, b))


FLOAT = Algebra("float", 0.0, 1.0, math.sin, math.cos, sqrt=math.sqrt, atan2=math.atan2,
                where=_float_where)
ARRAY = Algebra("numpy", 0.0, 1.0, np.sin, np.cos, sqrt=np.sqrt, atan2=np.arctan2,
                where=_array_where)


@lru_cache(maxsize=None)
def sympy_algebra(reduce: Callable | None = None) -> Algebra:
    """SymPy expressions (exact zero and one)."""
    import sympy as sp
    return Algebra("sympy", sp.Integer(0), sp.Integer(1), sp.sin, sp.cos, reduce)


@lru_cache(maxsize=None)
def symengine_algebra(reduce: Callable | None = None) -> Algebra:
    """SymEngine expressions (the ``symengine`` extra)."""
    import symengine as se
    return Algebra("symengine", se.Integer(0), se.Integer(1), se.sin, se.cos, reduce)


def symbolic_algebra(engine: str = "sympy", reduce: Callable | None = None) -> Algebra:
    """The algebra of a symbolic engine by name: ``"sympy"`` or ``"symengine"``.

    Examples
    --------
    >>> symbolic_algebra("sympy").name
    'sympy'
    """
    from .options import check_engine
    makers = {"sympy": sympy_algebra, "symengine": symengine_algebra}
    return makers[check_engine(engine)](reduce)
