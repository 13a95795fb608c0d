"""Sine and cosine of one angle in C: the ``rk_sincos`` pair every generated C file holds.

Every joint angle's sine and cosine (the ``cos θ_i``, ``sin θ_i`` of the link
transforms, Filiposka, Djuric, ElMaraghy 2014, eq. 1) is one ``sincos`` step of a
:class:`~reconkin.codegen.KernelForm`; the C printer evaluates it with the
branch-free, vectorizable ``rk_sincos_fast`` of :func:`c_sincos_source` for
``|angle| <=`` :data:`TRIG_FAST_LIMIT`, else with the C library.
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

__all__ = ["TRIG_FAST_LIMIT", "c_sincos_source"]

#: Largest |angle| (rad) for which the generated C evaluates sine and cosine with its
#: own branch-free polynomial; larger arguments go to the C library's sin and cos.
TRIG_FAST_LIMIT = 1.0e5


def _taylor(first: int, count: int) -> list[float]:
    """Coefficients ``(-1)^k / (2k + first)!`` for k = 1..count of sin (first=1) or cos
    (first=0): the Taylor series, whose truncation after r^17 / r^18 is below 1e-19 on
    |r| <= π/4."""
    return [float(Fraction((-1) ** k, math.factorial(2 * k + first))) for k in range(1, count + 1)]


def _horner_text(coefficients: list[float], var: str) -> str:
    """C text of ``c0 + var*(c1 + var*(c2 + ...))`` (Horner's scheme), each coefficient
    written as ``repr(float)``."""
    text = repr(coefficients[-1])
    for c in reversed(coefficients[:-1]):
        text = f"({c!r} + {var} * {text})"
    return text


@lru_cache(maxsize=1)
def _pio2_parts() -> tuple[float, float, float]:
    """π/2 = P1 + P2 + P3 (Cody–Waite): P1 and P2 of 33 significant bits, so ``k·P1``
    and ``k·P2`` are exact for |k| < 2^20; P3 the next 53 bits."""
    import mpmath
    with mpmath.workprec(300):
        pio2 = mpmath.pi / 2
        p1 = mpmath.floor(pio2 * 2 ** 32) / 2 ** 32
        rest = pio2 - p1
        e = int(mpmath.floor(mpmath.log(rest, 2)))
        p2 = mpmath.floor(rest * 2 ** (32 - e)) / 2 ** (32 - e)
        return float(p1), float(p2), float(rest - p2)


def c_sincos_source() -> str:
    """C source of ``rk_sincos_fast`` and ``rk_sincos``: sine and cosine of one angle.

    ``rk_sincos_fast(x, &s, &c)``, for |x| <= :data:`TRIG_FAST_LIMIT`, is
    straight-line code that the compiler can vectorize: reduction by the nearest
    multiple k of π/2 in three parts (Cody–Waite, exact in that range), then the
    Taylor series of sin to r^17 and cos to r^18 on |r| <= π/4 (truncation below
    1e-19), the quadrant taken from the bits of the rounded k and applied with bit
    masks (no branch). ``rk_sincos(x, &s, &c)`` takes any x: beyond the limit (or not
    finite) it calls the C library's ``sin`` and ``cos``.
    Error about 1 ulp (tested against NumPy).
    """
    p1, p2, p3 = _pio2_parts()
    return f"""\
/* sin and cos of x for |x| <= {TRIG_FAST_LIMIT!r}: reduction by k*pi/2 (Cody-Waite, three
   parts), Taylor series on |r| <= pi/4 (truncation < 1e-19), quadrant from the bits of
   k applied by bit masks. Straight-line code: a loop of it vectorizes. */
static inline void rk_sincos_fast(double x, double *s, double *c)
{{
    const double kd = x * {2 / math.pi!r} + 6755399441055744.0;   /* 1.5 * 2^52 */
    const double k = kd - 6755399441055744.0;                 /* nearest integer to 2x/pi */
    const double r = ((x - k * {p1!r}) - k * {p2!r}) - k * {p3!r};
    const double z = r * r;
    const double sr = r + r * z * {_horner_text(_taylor(1, 8), "z")};
    const double cr = 1.0 - 0.5 * z + z * z * {_horner_text(_taylor(0, 9)[1:], "z")};
    uint64_t q, bs, bc, us, uc;
    memcpy(&q, &kd, 8);                       /* low bits of the significand: k mod 4 */
    const uint64_t odd = (uint64_t)0 - (q & 1);         /* all ones in quadrants 1, 3 */
    memcpy(&bs, &sr, 8);
    memcpy(&bc, &cr, 8);
    us = ((bs & ~odd) | (bc & odd)) ^ ((q & 2) << 62);
    uc = ((bc & ~odd) | (bs & odd)) ^ (((q + 1) & 2) << 62);
    memcpy(s, &us, 8);
    memcpy(c, &uc, 8);
}}

/* sin and cos of any x: rk_sincos_fast, or the C library beyond its range */
static inline void rk_sincos(double x, double *s, double *c)
{{
    if (fabs(x) <= {TRIG_FAST_LIMIT!r})
        rk_sincos_fast(x, s, c);
    else {{
        *s = sin(x);
        *c = cos(x);
    }}
}}
"""

