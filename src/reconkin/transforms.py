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
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from .algebra import FLOAT, Algebra, sympy_algebra
from .joint_types import link_parameters
from .kinematics import Frame, Link, chain, link_transform
from .model import Joint, MachineModel as Machine
from .options import GEOMETRIES as _GEOMETRIES, check_geometry

if TYPE_CHECKING:
    import sympy as sp

__all__ = [
    "numeric_links", "joint_weights", "link_matrix", "link_frames", "chain_frames",
    "fkine_all", "symbolic_link_values", "symbolic_links", "symbolic_frames",
    "symbolic_chain", "frame_matrix", "joint_symbols", "geometry_symbols", "exact_row",
    "exact_angle",
    "exact_length", "GEOMETRIES", "decimal_text", "format_expr",
]

GEOMETRIES = _GEOMETRIES


# --- a machine's table as the links of the generic kinematics -----------------------

def numeric_links(machine: Machine, q, alg: Algebra = FLOAT) -> list[Link]:
    """The links ``(C, S, d, a, Ks, Kc)`` of the table at ``q`` (the inputs of eq. 1).

    The joint variable enters θ and d as the joint's type says
    (:func:`~reconkin.joint_types.link_parameters`). With :data:`FLOAT`, ``q`` is a
    checked ``(n,)`` sequence of floats; with :data:`~reconkin.algebra.ARRAY`, ``q``
    may be an ``(n, N)`` array (one row per joint), giving links of arrays ``(N,)``.
    """
    cos, sin = alg.cos, alg.sin
    if alg is FLOAT and isinstance(q, np.ndarray):
        q = q.tolist()                         # Python floats: faster scalar arithmetic
    out = []
    for joint, (_, th, d, a, ca, sa), qi in zip(machine.joints, machine.dh, q):
        th, d = link_parameters(joint.kind, th, d, qi)
        out.append((cos(th), sin(th), d, a, sa, ca))
    return out


def joint_weights(machine: Machine) -> list[tuple]:
    """``(R_i, T_i)`` of every joint (the paper's eq. 3): (1, 0) for R, (0, 1) for T,
    the :attr:`~reconkin.joint_types.JointType.weights` of its type in general."""
    return [joint.kind.weights for joint in machine.joints]


def link_frames(machine: Machine, q) -> list[Frame]:
    """Link transforms ``^{i-1}A_i`` (eq. 1), i = 1..n, as 12-tuples of floats.

    Each tuple is the top 3×4 block of A_i, row-major. ``q`` must already be checked.
    """
    return [link_transform(link, FLOAT) for link in numeric_links(machine, q)]


def chain_frames(machine: Machine, q) -> list[Frame]:
    """Frames ``^0T_i``, i = 0..n, as 12-tuples (top 3×4 block, row-major).

    ``q`` must already be checked (shape ``(n,)``, finite).
    """
    return chain(numeric_links(machine, q), FLOAT)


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
    import sympy as sp
    if float(value).is_integer():
        return sp.Integer(int(value))
    return sp.Rational(repr(float(value)))


def exact_angle(value: float, unit: str) -> sp.Expr:
    """A table angle as an exact SymPy expression in radians.

    Degrees become rational multiples of π (``-90 -> -pi/2``). A value in radians
    that is a multiple of π/12 to within 1e-12 becomes that exact multiple
    (``1.5707963267948966 -> pi/2``); any other value in radians stays a Float.
    """
    import sympy as sp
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


@lru_cache(maxsize=1)
def _decimal_printer() -> type:
    """The printer class (made on first use: SymPy is imported only then)."""
    from sympy.printing.precedence import precedence
    from sympy.printing.str import StrPrinter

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
    return _DecimalPrinter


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
    import sympy as sp
    return _decimal_printer()().doprint(sp.sympify(expr))


# --- symbols -----------------------------------------------------------------------

def joint_symbols(n: int) -> tuple[sp.Symbol, ...]:
    """The joint variables ``q1..qn`` (real symbols)."""
    import sympy as sp
    return tuple(sp.symbols(f"q1:{n + 1}", real=True))


def geometry_symbols(i: int) -> dict[str, sp.Symbol]:
    """Symbols of row ``i`` (1-based) of a table: θ_DHi, d_DHi, a_i, Ks_i, Kc_i.

    Names: ``theta{i}``, ``d{i}``, ``a{i}``, ``Ks{i}``, ``Kc{i}``; all real.
    """
    import sympy as sp
    names = ("theta", "d", "a", "Ks", "Kc")
    return {name: sp.Symbol(f"{name}{i}", real=True) for name in names}


def exact_row(joint: Joint) -> dict[str, "sp.Expr"]:
    """The table row of ``joint`` as exact SymPy values: ``theta`` (radians), ``d``,
    ``a`` (:func:`exact_length`, :func:`exact_angle`) and the twist's control values
    ``Ks = sin α``, ``Kc = cos α`` (paper eq. 4, 5).

    Examples
    --------
    >>> import reconkin
    >>> exact_row(reconkin.load("pa10-6c").joints[1])
    {'theta': -pi/2, 'd': 0, 'a': 450, 'Ks': 0, 'Kc': 1}
    """
    import sympy as sp
    alpha = exact_angle(joint.alpha, joint.angle_unit)
    return {"theta": exact_angle(joint.theta, joint.angle_unit), "d": exact_length(joint.d),
            "a": exact_length(joint.a), "Ks": sp.sin(alpha), "Kc": sp.cos(alpha)}


def _link_parameters(joint: Joint, i: int, q: "sp.Symbol", geometry: str):
    """(θ, d, a, Ks, Kc) of row i with its joint variable ``q`` added."""
    row = geometry_symbols(i) if check_geometry(geometry) == "symbolic" else exact_row(joint)
    theta, d = link_parameters(joint.kind, row["theta"], row["d"], q)
    return theta, d, row["a"], row["Ks"], row["Kc"]


def symbolic_link_values(machine: Machine, geometry: str = "numeric") -> list[Link]:
    """The links ``(C, S, d, a, Ks, Kc)`` as SymPy expressions in q1..qn (eq. 1's inputs).

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        Table values exact (:func:`exact_length`, :func:`exact_angle`), or every θ, d,
        a and the twist's sine and cosine as symbols (:func:`geometry_symbols`).
    """
    import sympy as sp
    links = []
    for i, (joint, q) in enumerate(zip(machine.joints, joint_symbols(machine.n)), start=1):
        theta, d, a, Ks, Kc = _link_parameters(joint, i, q, geometry)
        links.append((sp.cos(theta), sp.sin(theta), d, a, Ks, Kc))
    return links


def frame_matrix(frame: Frame) -> "sp.Matrix":
    """A 12-tuple frame (top 3×4 block, row-major) as a SymPy 4×4 Matrix."""
    import sympy as sp
    return sp.Matrix(3, 4, list(frame)).col_join(sp.Matrix([[0, 0, 0, 1]]))


def link_matrix(C, S, d, a, Ks, Kc) -> "sp.Matrix":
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
    return frame_matrix(link_transform((C, S, d, a, Ks, Kc), sympy_algebra()))


def symbolic_links(machine: Machine, geometry: str = "numeric") -> list["sp.Matrix"]:
    """Every link transform ``^{i-1}A_i`` (i = 1..n) in the symbols q1..qn (eq. 1)."""
    alg = sympy_algebra()
    return [frame_matrix(link_transform(link, alg))
            for link in symbolic_link_values(machine, geometry)]


def symbolic_chain(machine: Machine, geometry: str = "numeric",
                   links: list[Link] | None = None) -> list[Frame]:
    """The frames ``^0T_i`` (i = 0..n) as 12-tuples of SymPy expressions.

    ``links``: precomputed :func:`symbolic_link_values` (or links of the same form),
    to share them with other work.
    """
    return chain(links if links is not None else symbolic_link_values(machine, geometry),
                 sympy_algebra())


def symbolic_frames(machine: Machine, geometry: str = "numeric",
                    links: list[Link] | None = None) -> list["sp.Matrix"]:
    """Every frame ``^0T_i`` (i = 0..n) as SymPy matrices; index 0 is the identity.

    Parameters
    ----------
    machine : Machine
    geometry : {"numeric", "symbolic"}
        Table values exact, or every θ, d, a and the twist's sine and cosine as
        symbols (see :func:`geometry_symbols`).
    links : list of Link, optional
        Precomputed :func:`symbolic_link_values`, to share them.

    Examples
    --------
    >>> import reconkin
    >>> T = reconkin.load("pa10-6c").symbolic_fkine()
    >>> T[1][2, 3]
    317
    """
    return [frame_matrix(T) for T in symbolic_chain(machine, geometry, links)]
