"""Link transforms ``^{i-1}A_i`` and their chains ``^0T_i``, numeric and symbolic.

The link transform is the paper's equation 1 (named in its text, not printed there), standard
DH ``A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` with the twist written through its control
values ``K_s = sin α``, ``K_c = cos α`` (paper eq. 4, 5, 12, 13)::

        [ C   -Kc·S    Ks·S   a·C ]
  A  =  [ S    Kc·C   -Ks·C   a·S ]       C = cos θ,  S = sin θ
        [ 0    Ks      Kc     d   ]
        [ 0    0       0      1   ]
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from sympy.printing.precedence import precedence
from sympy.printing.str import StrPrinter

from .errors import MachineError
from .model import Joint, Machine

__all__ = [
    "link_matrix", "link_frames", "chain_frames", "fkine_all", "symbolic_frames", "symbolic_links", "joint_symbols",
    "geometry_symbols", "exact_angle", "exact_length", "GEOMETRIES", "decimal_text",
    "format_expr",
]

GEOMETRIES = ("numeric", "symbolic")


def link_matrix(C, S, d, a, Ks, Kc) -> sp.Matrix:
    """The paper's link transform (eq. 1) from cos θ, sin θ, d, a, sin α, cos α.

    Works on any scalars that SymPy accepts (symbols or numbers).

    Returns
    -------
    sympy.Matrix, shape (4, 4)

    Examples
    --------
    >>> import sympy as sp
    >>> q = sp.Symbol("q")
    >>> link_matrix(sp.cos(q), sp.sin(q), 317, 0, -1, 0)[:3, :3]
    Matrix([
    [cos(q),  0, -sin(q)],
    [sin(q),  0,  cos(q)],
    [     0, -1,       0]])
    """
    return sp.Matrix([
        [C, -Kc * S, Ks * S, a * C],
        [S, Kc * C, -Ks * C, a * S],
        [0, Ks, Kc, d],
        [0, 0, 0, 1],
    ])


def link_frames(machine: Machine, q) -> list[tuple[float, ...]]:
    """Link transforms ``^{i-1}A_i`` (eq. 1), i = 1..n, as 12-tuples of floats.

    Each tuple is the top 3×4 block of A_i, row-major. ``q`` must already be checked.
    Scalar code: for a handful of joints it is several times faster than NumPy.
    """
    out = []
    for (rot, th, d, a, ca, sa), qi in zip(machine.dh, q):
        if rot:
            th += qi
        else:
            d += qi
        C, S = math.cos(th), math.sin(th)
        out.append((C, -ca * S, sa * S, a * C,
                    S, ca * C, -sa * C, a * S,
                    0.0, sa, ca, d))
    return out


def chain_frames(machine: Machine, q) -> list[tuple[float, ...]]:
    """Frames ``^0T_i``, i = 0..n, as 12-tuples (top 3×4 block, row-major).

    ``q`` must already be checked (shape ``(n,)``, finite).
    """
    T = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    out = [T]
    for (rot, th, d, a, ca, sa), qi in zip(machine.dh, q):
        if rot:
            th += qi
        else:
            d += qi
        C, S = math.cos(th), math.sin(th)
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = T
        yx, yy, zx, zy, ax, ay = -ca * S, ca * C, sa * S, -sa * C, a * C, a * S
        T = (r00 * C + r01 * S, r00 * yx + r01 * yy + r02 * sa, r00 * zx + r01 * zy + r02 * ca,
             px + r00 * ax + r01 * ay + r02 * d,
             r10 * C + r11 * S, r10 * yx + r11 * yy + r12 * sa, r10 * zx + r11 * zy + r12 * ca,
             py + r10 * ax + r11 * ay + r12 * d,
             r20 * C + r21 * S, r20 * yx + r21 * yy + r22 * sa, r20 * zx + r21 * zy + r22 * ca,
             pz + r20 * ax + r21 * ay + r22 * d)
        out.append(T)
    return out


_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])


def fkine_all(machine: Machine, q) -> np.ndarray:
    """Every frame ``^0T_i``, i = 0..n, of ``machine`` at ``q``, shape ``(n + 1, 4, 4)``.

    ``q`` must already be checked (shape ``(n,)``, finite); index 0 is the identity.
    """
    T = np.empty((machine.n + 1, 4, 4))
    T[:, :3, :] = np.array(chain_frames(machine, q)).reshape(-1, 3, 4)
    T[:, 3, :] = _BOTTOM
    return T


# --- exact values for symbolic work -----------------------------------------------

def exact_length(value: float) -> sp.Expr:
    """A table length as an exact SymPy number: integers stay integers, a float
    becomes the rational of its shortest decimal (``4715.22 -> 235761/50``), which
    :func:`format_expr` prints back as ``4715.22``."""
    if float(value).is_integer():
        return sp.Integer(int(value))
    return sp.Rational(repr(float(value)))


def exact_angle(value: float, unit: str) -> sp.Expr:
    """A table angle as an exact SymPy expression in radians.

    Degrees become rational multiples of π (``-90 -> -pi/2``). A value in radians
    that is a multiple of π/12 to within 1e-12 becomes that exact multiple
    (``1.5707963267948966 -> pi/2``); any other value in radians stays a Float.
    """
    if unit == "deg":
        return sp.pi * exact_length(value) / 180
    ratio = float(value) / (math.pi / 12)
    k = round(ratio)
    if abs(ratio - k) < 1e-12 * max(1.0, abs(ratio)):
        return sp.pi * sp.Rational(k, 12)
    return sp.Float(value)


# --- printing exact values as the decimals they came from ------------------------

_SIGNIFICANT = 17
"""Significant digits a decimal is printed with at most (those of a double)."""


def decimal_text(value: sp.Rational) -> str | None:
    """``value`` as a decimal string when it is one the user could have written, else
    ``None``.

    A rational whose denominator is ``2^a·5^b`` (the shortest decimal of a float, as
    :func:`exact_length` makes it, and products of such) prints as that decimal:
    exactly when it has at most 17 significant digits (``2159/5 -> "431.8"``), else as
    the shortest ``repr`` of the nearest float (a product of table lengths with 30
    digits, shown to double precision). Integers and rationals with any other
    denominator (``1/3``) give ``None``: they print as SymPy prints them.

    Examples
    --------
    >>> import sympy as sp
    >>> decimal_text(sp.Rational(2159, 5)), decimal_text(sp.Rational(-1, 8)), decimal_text(sp.Rational(1, 3))
    ('431.8', '-0.125', None)
    >>> decimal_text(sp.Rational(30000000000000004, 10**17) ** 2)
    '0.09000000000000002'
    """
    p, q = int(value.p), int(value.q)
    if q == 1:
        return None
    r, fives = q, 0
    while r % 5 == 0:
        r //= 5
        fives += 1
    while r % 2 == 0:
        r //= 2
    if r != 1:
        return None
    import decimal
    twos = (q // 5 ** fives).bit_length() - 1
    places = max(twos, fives)                         # q divides 10**places
    digits = str(abs(p) * (10 ** places // q))
    sign = "-" if p < 0 else ""
    if len(digits.lstrip("0").rstrip("0")) > _SIGNIFICANT:
        f = float(value)
        if f != 0 and math.isfinite(f):
            return repr(f)
        with decimal.localcontext() as ctx:
            ctx.prec = _SIGNIFICANT
            return str(+(decimal.Decimal(p) / decimal.Decimal(q)))
    d = decimal.Decimal(f"{sign}{digits}").scaleb(-places).normalize()
    exponent = d.adjusted()
    if -5 <= exponent < 16:
        text = format(d, "f")
    else:
        text = format(d, "e").replace("e+", "e")
    return text


class _DecimalPrinter(StrPrinter):
    """``sympy.sstr`` with the rationals of :func:`decimal_text` as decimals (never in
    an exponent)."""

    _exponent = 0

    def _print_Rational(self, expr):
        text = None if self._exponent else decimal_text(expr)
        return text if text is not None else super()._print_Rational(expr)

    def _print_Mul(self, expr):
        c, rest = expr.as_coeff_Mul()
        text = (None if self._exponent or not c.is_Rational or rest.is_number
                else decimal_text(abs(c)))      # pi/2 and sqrt(2)/2 stay as they are
        if text is None or rest == 1:
            return super()._print_Mul(expr)
        body = self.parenthesize(rest, precedence(expr))
        return f"{'-' if c < 0 else ''}{text}*{body}"

    def _print_Pow(self, expr, rational=False):
        if not (expr.exp.is_Rational and not expr.exp.is_Integer):
            return super()._print_Pow(expr, rational)
        self._exponent += 1
        try:
            return super()._print_Pow(expr, rational)
        finally:
            self._exponent -= 1


def format_expr(expr) -> str:
    """``sympy.sstr(expr)`` with exact decimals shown as decimals (:func:`decimal_text`):
    a table length 431.8, held exactly as ``2159/5``, prints as ``431.8``. The text
    still parses with ``sympy.sympify`` (``rational=True`` gives the exact value back
    when it has at most 17 significant digits).

    Examples
    --------
    >>> import sympy as sp
    >>> q = sp.Symbol("q2")
    >>> format_expr(sp.Rational(2159, 5) * sp.cos(q) - sp.Rational(127, 100) + sp.sqrt(3) / 3)
    '431.8*cos(q2) - 1.27 + sqrt(3)/3'
    """
    return _DecimalPrinter().doprint(sp.sympify(expr))


# --- symbols -----------------------------------------------------------------------

def joint_symbols(n: int) -> tuple[sp.Symbol, ...]:
    """The joint variables ``q1..qn`` (real symbols)."""
    return tuple(sp.symbols(f"q1:{n + 1}", real=True))


def geometry_symbols(i: int) -> dict[str, sp.Symbol]:
    """Symbols of row ``i`` (1-based) of a table: θ_DHi, d_DHi, a_i, Ks_i, Kc_i.

    Names: ``theta{i}``, ``d{i}``, ``a{i}``, ``Ks{i}``, ``Kc{i}``; all real.
    """
    names = ("theta", "d", "a", "Ks", "Kc")
    return {name: sp.Symbol(f"{name}{i}", real=True) for name in names}


def _link_parameters(joint: Joint, i: int, q: sp.Symbol, geometry: str):
    """(θ, d, a, Ks, Kc) of row i with its joint variable ``q`` added."""
    if geometry == "symbolic":
        g = geometry_symbols(i)
        theta, d, a, Ks, Kc = g["theta"], g["d"], g["a"], g["Ks"], g["Kc"]
    elif geometry == "numeric":
        alpha = exact_angle(joint.alpha, joint.angle_unit)
        theta = exact_angle(joint.theta, joint.angle_unit)
        d, a = exact_length(joint.d), exact_length(joint.a)
        Ks, Kc = sp.sin(alpha), sp.cos(alpha)
    else:
        raise MachineError(f"unknown geometry {geometry!r}: expected 'numeric' or 'symbolic'")
    if joint.is_rotational:
        theta = theta + q
    else:
        d = d + q
    return theta, d, a, Ks, Kc


def symbolic_links(machine: Machine, geometry: str = "numeric") -> list[sp.Matrix]:
    """Every link transform ``^{i-1}A_i`` (i = 1..n) in the symbols q1..qn (eq. 1)."""
    qs = joint_symbols(machine.n)
    links = []
    for i, (joint, q) in enumerate(zip(machine.joints, qs), start=1):
        theta, d, a, Ks, Kc = _link_parameters(joint, i, q, geometry)
        links.append(link_matrix(sp.cos(theta), sp.sin(theta), d, a, Ks, Kc))
    return links


def symbolic_frames(machine: Machine, geometry: str = "numeric",
                    links: list[sp.Matrix] | None = None) -> list[sp.Matrix]:
    """Every frame ``^0T_i`` (i = 0..n) as SymPy matrices; index 0 is the identity.

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        Table values exact, or every θ, d, a and the twist's sine and cosine as
        symbols (see :func:`geometry_symbols`).
    links : list of sympy.Matrix, optional
        Precomputed link transforms from :func:`symbolic_links`, to share them.

    Examples
    --------
    >>> import reconkin
    >>> T = reconkin.load("pa10-6c").symbolic_fkine()
    >>> T[1][2, 3]
    317
    """
    frames = [sp.eye(4)]
    for A in links if links is not None else symbolic_links(machine, geometry):
        frames.append(frames[-1] * A)
    return frames
