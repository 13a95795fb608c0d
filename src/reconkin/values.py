"""The checks of the values a machine is made of: numbers, lists of numbers, limits,
texts, joint values; and a table angle in radians.

Each raises :class:`~reconkin.errors.MachineError` with one line naming what is wrong
(data layer: imports only the errors, the options and the joint types).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .errors import MachineError
from .joint_types import joint_type
from .options import short_repr

__all__ = ["MAX_LENGTH", "MAX_ANGLE", "finite_number", "number_list", "check_qlim",
           "check_text", "real_numbers", "reduced_radians"]

#: Largest ``|d|`` and ``|a|`` of a table, in its length unit (a million km in mm):
#: positions and Jacobians of MAX_JOINTS such links stay far from overflow (and so
#: do the kernels' random test poses, drawn within ± the largest length).
MAX_LENGTH = 1e12
#: Largest ``|theta|`` and ``|alpha|`` of a table, in its angle unit. Degrees are
#: reduced modulo 360 exactly (1e9° is 280°); see :attr:`Joint.theta_rad`.
MAX_ANGLE = 1e9


def finite_number(value: object, what: str, bound: float | None = None,
                   unit: str = "") -> float:
    """Return ``value`` if it is a finite real number (within ``±bound``), or raise
    MachineError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MachineError(f"{what} must be a number, got {short_repr(value)}")
    try:
        number = float(value)
    except OverflowError:                   # an integer beyond the range of a float
        number = math.inf
        if bound is None:
            raise MachineError(f"{what} must be finite, got {short_repr(value)}") from None
    if math.isnan(number) or (bound is None and math.isinf(number)):
        raise MachineError(f"{what} must be finite, got {short_repr(value)}")
    if bound is not None and not abs(number) <= bound:
        raise MachineError(f"{what} must be finite and within ±{bound:g}{unit}, got "
                           f"{short_repr(value)}")
    return value


def number_list(value: object, what: str, length: int, bound: float,
                 unit: str = "") -> tuple:
    """``value`` as a tuple of ``length`` finite numbers within ``±bound`` (as given:
    ints stay ints), or MachineError naming ``what``."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise MachineError(f"{what} must be a list of {length} numbers, got "
                           f"{short_repr(value)}")
    items = tuple(value.tolist() if isinstance(value, np.ndarray) else value)
    if len(items) != length:
        raise MachineError(f"{what} must be a list of {length} numbers, got {len(items)}: "
                           f"{short_repr(list(items))}")
    for item in items:
        finite_number(item, what, bound, unit)
    return items


def check_qlim(value: object, letter: str, angle_unit: str, length_unit: str = ""
               ) -> tuple:
    """A joint's ``qlim = [lo, hi]`` as a tuple (``lo <= hi``, finite; in the angle
    unit or the length unit, as the joint type ``letter`` says), or MachineError."""
    rotational = joint_type(letter).is_rotational
    unit = f" {angle_unit}" if rotational else (f" {length_unit}"
                                                if length_unit.strip() else "")
    bound = MAX_ANGLE if rotational else MAX_LENGTH
    lo, hi = number_list(value, "'qlim'", 2, bound, unit)
    if not lo <= hi:
        raise MachineError(f"'qlim' must be [lo, hi] with lo <= hi, got "
                           f"{short_repr([lo, hi])}")
    return (lo, hi)


def check_text(value: object, what: str) -> str:
    """Return ``value`` if it is a string that can be written to a UTF-8 file (no lone
    surrogates), or raise MachineError naming ``what``."""
    if not isinstance(value, str):
        raise MachineError(f"{what} must be a string, got {type(value).__name__}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise MachineError(f"{what} holds a lone surrogate {value[exc.start]!r} at "
                           f"character {exc.start + 1}, which no UTF-8 file can hold"
                           ) from None
    return value


def real_numbers(value: object, what: str, content: str = "joint values") -> np.ndarray:
    """``value`` as an array of integers or floats (as given: not converted, not
    copied when it is one), or MachineError, one line: ``"{what}: {content} must be
    real numbers ..."``. Booleans, complex numbers, strings, objects (a number too
    large for a float, a Fraction) and ragged sequences are refused, where a NumPy
    conversion would read ``True`` as 1 or drop an imaginary part.

    The one check of the joint values and the targets of every public call.

    Examples
    --------
    >>> real_numbers([1, 2.5], "q").dtype
    dtype('float64')
    >>> real_numbers(np.array([0.5 + 1j]), "q")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: q: joint values must be real numbers (integer or float), got complex128
    """
    try:
        arr = value if isinstance(value, np.ndarray) else np.asarray(value)
    except (TypeError, ValueError):             # ragged sequences
        arr = None
    if arr is None or arr.dtype.kind not in "iuf":
        got = (arr.dtype.name if arr is not None and arr.dtype.kind in "bcmM"
               else short_repr(value, 80))
        raise MachineError(f"{what}: {content} must be real numbers (integer or float), "
                           f"got {got}")
    return arr


def reduced_radians(value: float, unit: str) -> float:
    """A table angle in radians, the same angle as the exact value of the symbolic
    model (:func:`reconkin.transforms.exact_angle`), so that the numeric reference
    and the generated kernels agree at any size of angle.

    Degrees are read as the decimal written (an integer, or the shortest decimal of
    the float) and reduced modulo 360 exactly into (-180, 180] before the conversion:
    ``1e20`` degrees is 10^20 mod 360 = 280 degrees, not ``radians(1e20)`` (which has
    lost every digit of the angle). Radians within 1e-12 of a multiple of π/12 become
    that multiple, reduced into (-π, π]; any other value in radians stays as it is.
    """
    if unit == "deg":
        if -180.0 <= value <= 180.0:
            return math.radians(value)
        x = float(value)
        exact = Fraction(int(x)) if x.is_integer() else Fraction(repr(x))
        reduced = exact % 360
        if reduced > 180:
            reduced -= 360
        return math.radians(float(reduced))
    x = float(value)
    ratio = x / (math.pi / 12)
    k = round(ratio)
    if abs(ratio - k) < 1e-12 * max(1.0, abs(ratio)):
        k = (k + 11) % 24 - 11                  # into (-12, 12]
        return math.pi * k / 12
    return x
