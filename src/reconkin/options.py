"""The names every option of the library accepts, and the one check of each.

Each option has a :data:`typing.Literal` alias for annotations, a tuple of its valid
values, and a validator that returns the value or raises
:class:`~reconkin.errors.MachineError` with a message naming the parameter (``method``,
``frame``, ...); the command-line tool maps these names to its flags.

========== ============================================= ==========================
parameter  values                                        validator
========== ============================================= ==========================
method     ``"vector"`` (eq. 14–17), ``"newton-euler"``  :func:`check_method`
           (eq. 8–11)
frame      ``"base"``, ``"end-effector"`` (eq. 21)       :func:`check_frame`
geometry   ``"numeric"``, ``"symbolic"``                 :func:`check_geometry`
engine     ``"sympy"``, ``"symengine"``                  :func:`check_engine`
backend    ``"numpy"``, ``"c"``, ``"reference"``         :func:`check_backend`
           (and ``"auto"`` for one pose)
kind       ``"jacobian"``, ``"fkine"`` (generated code)  :func:`check_kind`
lang       ``"python"``, ``"c"`` (generated code)        :func:`check_lang`
method     ``"auto"``, ``"wrist-decoupled"``,            :func:`check_singularity_method`
           ``"full"``, ``"gram"`` (singular
           conditions)
========== ============================================= ==========================

The names of the singularity measures are the keys of their registry,
:data:`reconkin.singularity.measures.MEASURES`, checked with :func:`check_option`.

Examples
--------
>>> check_method("vector")
'vector'
>>> check_frame("tool")
Traceback (most recent call last):
...
reconkin.errors.MachineError: unknown frame 'tool': expected one of base, end-effector
"""

from __future__ import annotations

import re
from typing import Literal, Sequence

from .errors import MachineError

__all__ = ["Method", "Frame", "Geometry", "EngineName", "Backend", "METHODS", "FRAMES",
           "GEOMETRIES", "ENGINES", "BACKENDS", "SINGLE_BACKENDS", "Kind", "Lang",
           "SingularityMethod", "KINDS", "LANGS", "SINGULARITY_METHODS", "check_option",
           "check_method", "check_frame", "check_geometry", "check_engine",
           "check_backend", "check_kind", "check_lang", "check_singularity_method",
           "short_repr"]

Method = Literal["vector", "newton-euler"]
Frame = Literal["base", "end-effector"]
Geometry = Literal["numeric", "symbolic"]
EngineName = Literal["sympy", "symengine"]
Backend = Literal["auto", "numpy", "c", "reference"]
Kind = Literal["jacobian", "fkine"]
Lang = Literal["python", "c"]
SingularityMethod = Literal["auto", "wrist-decoupled", "full", "gram"]

#: Jacobian methods: vector cross products (eq. 14–17), velocity propagation (eq. 8–11).
METHODS: tuple[str, ...] = ("vector", "newton-euler")
#: Coordinates of a Jacobian; eq. 21 relates them.
FRAMES: tuple[str, ...] = ("base", "end-effector")
#: Geometry of a symbolic model: the table's exact values, or symbols for them.
GEOMETRIES: tuple[str, ...] = ("numeric", "symbolic")
#: Symbolic engines (SymEngine optional).
ENGINES: tuple[str, ...] = ("sympy", "symengine")
#: Backends of batches and of explicit single calls.
BACKENDS: tuple[str, ...] = ("numpy", "c", "reference")
#: Backends of a single Jacobian call: ``"auto"`` and :data:`BACKENDS`.
SINGLE_BACKENDS: tuple[str, ...] = ("auto",) + BACKENDS
#: What generated code computes: the geometric Jacobian, or the pose ``^0T_n`` (eq. 1).
KINDS: tuple[str, ...] = ("jacobian", "fkine")
#: Languages of generated code.
LANGS: tuple[str, ...] = ("python", "c")
#: Methods of the symbolic singular conditions: ``"auto"`` picks one of the others;
#: ``"full"`` factors det J (n = 6), ``"wrist-decoupled"`` its two 3×3 blocks,
#: ``"gram"`` the Gram determinant (n ≠ 6).
SINGULARITY_METHODS: tuple[str, ...] = ("auto", "wrist-decoupled", "full", "gram")


def short_repr(value: object, limit: int = 40) -> str:
    """``repr(value)`` on one line (its line breaks and their indentation as one
    space: the repr of an array), shortened in the middle beyond ``limit`` characters
    (a 400-digit integer, a long string or an array stays readable in a one-line
    message; :class:`~reconkin.errors.MachineError` escapes what else is not
    printable).

    Examples
    --------
    >>> short_repr("x" * 100, limit=10)
    "'xxxx...xxxx' (102 characters)"
    >>> import numpy as np
    >>> short_repr(np.array([[1, 2], [3, 4]], dtype=object), limit=60)
    'array([[1, 2], [3, 4]], dtype=object)'
    """
    text = re.sub(r"\s*\n\s*", " ", repr(value))
    if len(text) <= limit:
        return text
    return f"{text[:limit // 2]}...{text[-(limit // 2):]} ({len(text)} characters)"


def check_option(parameter: str, value: object, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise MachineError naming
    ``parameter`` and listing ``allowed``.

    Parameters
    ----------
    parameter : str
        The parameter's name as the library spells it (``"method"``).
    value : object
        What the caller passed; anything (a list, None) gives a MachineError.
    allowed : sequence of str

    Examples
    --------
    >>> check_option("backend", "numba", ("numpy", "c"))
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: unknown backend 'numba': expected one of numpy, c
    """
    if isinstance(value, str) and value in allowed:
        return value
    if not isinstance(value, str):
        raise MachineError(f"{parameter} must be a string, one of {', '.join(allowed)}; "
                           f"got {short_repr(value)}")
    raise MachineError(f"unknown {parameter} {short_repr(value)}: expected one of "
                       f"{', '.join(allowed)}")


def check_method(method: object) -> str:
    """``method`` if it is one of :data:`METHODS`, else MachineError."""
    return check_option("method", method, METHODS)


def check_frame(frame: object, n: int | None = None) -> "str | int":
    """``frame`` if it is one of :data:`FRAMES` (or, when the number of joints ``n`` is
    given, an integer k with 0 ≤ k ≤ n: the Jacobian in DH frame k), else
    MachineError."""
    if n is not None and isinstance(frame, int) and not isinstance(frame, bool):
        if 0 <= frame <= n:
            return int(frame)
        raise MachineError(f"frame {frame} is not a frame of the chain: give 0..{n}, "
                           f"'base' or 'end-effector'")
    if n is not None and isinstance(frame, str):
        return check_option("frame", frame, FRAMES)
    if n is not None and not isinstance(frame, str):
        raise MachineError(f"frame must be 'base', 'end-effector' or an integer 0..{n}, "
                           f"got {short_repr(frame)}")
    return check_option("frame", frame, FRAMES)


def check_geometry(geometry: object) -> str:
    """``geometry`` if it is one of :data:`GEOMETRIES`, else MachineError."""
    return check_option("geometry", geometry, GEOMETRIES)


def check_engine(engine: object) -> str:
    """``engine`` if it is one of :data:`ENGINES`, else MachineError."""
    return check_option("engine", engine, ENGINES)


def check_backend(backend: object, allowed: Sequence[str] = BACKENDS) -> str:
    """``backend`` if it is one of ``allowed`` (default :data:`BACKENDS`), else
    MachineError."""
    return check_option("backend", backend, allowed)


def check_kind(kind: object) -> str:
    """``kind`` if it is one of :data:`KINDS`, else MachineError."""
    return check_option("kind", kind, KINDS)


def check_lang(lang: object) -> str:
    """``lang`` if it is one of :data:`LANGS`, else MachineError."""
    return check_option("lang", lang, LANGS)


def check_singularity_method(method: object) -> str:
    """``method`` if it is one of :data:`SINGULARITY_METHODS`, else MachineError
    (the parameter of :func:`reconkin.singularity.singular_conditions`)."""
    return check_option("method", method, SINGULARITY_METHODS)
