"""Scalar algebras for the kinematics of :mod:`reconkin.kinematics`.

An :class:`Algebra` names what the generic equations need beyond ``+``, ``-`` and
``*``: a zero, a one, sine and cosine (to make the links of a table) and an optional
``reduce`` hook applied to every entry the equations produce (the identities of the
unified model, or ``s² + c² = 1`` in a polynomial ring). Instances:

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
    """

    name: str
    zero: Any
    one: Any
    sin: Callable | None = None
    cos: Callable | None = None
    reduce: Callable | None = None


FLOAT = Algebra("float", 0.0, 1.0, math.sin, math.cos)
ARRAY = Algebra("numpy", 0.0, 1.0, np.sin, np.cos)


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
