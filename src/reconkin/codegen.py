"""Source code generated from the symbolic model: CSE'd kernels for Python/NumPy and C.

A machine's symbolic Jacobian (paper eq. 14–17 for the vector method, eq. 8–11 for
Newton–Euler, eq. 21 for the change of frame) or its pose ``^0T_n`` (the product of
the paper's link transforms, eq. 1) is built with the table's numbers exact
(``geometry="numeric"``), its common subexpressions are eliminated (SymPy's
``cse``), the remaining exact constants (``cos(617π/9000)``, ``√2/2``, table
lengths) are evaluated to doubles, and every sine and cosine of a joint angle becomes
one ``sincos`` pair. The result, a :class:`CSEForm`, prints as

- :func:`python_source`: a self-contained Python module (only NumPy imported) whose
  function evaluates one pose, shape ``(n,)``, or a batch, shape ``(N, n)``;
- :func:`c_source`: a self-contained C99 file (only ``<math.h>``, ``<stdint.h>``,
  ``<string.h>``) with a one-pose and an N-pose function.

Neither imports reconkin. :mod:`reconkin.kernels` runs the same sources (and checks
them against the reference implementation at random poses before using them).

Conventions: standard DH; the Jacobian is geometric, of the origin of the last frame,
rows ``(v, ω)``, columns the joints, in base or end-effector coordinates; outputs are
row-major, ``(6, n)`` for a Jacobian and ``(4, 4)`` for a pose.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.pycode import PythonCodePrinter

from .errors import MachineError
from .model import FRAMES, METHODS, Machine

__all__ = [
    "KINDS", "LANGS", "TRIG_FAST_LIMIT", "CSEForm", "cse_form", "python_source",
    "c_source", "source", "default_function_name", "c_sincos_source",
]

KINDS = ("jacobian", "fkine")
LANGS = ("python", "c")
#: Largest |angle| (rad) for which the generated C evaluates sine and cosine with its
#: own branch-free polynomial; larger arguments go to the C library's sin and cos.
TRIG_FAST_LIMIT = 1.0e5
_EVALF_DIGITS = 30


@dataclass(frozen=True)
class CSEForm:
    """A machine's Jacobian or pose as straight-line code: trig pairs, temporaries, outputs.

    Attributes
    ----------
    kind : {"jacobian", "fkine"}
    method, frame : str or None
        The Jacobian's method and frame (None for ``"fkine"``).
    n : int
        Number of joints; the inputs are the symbols ``q1..qn``.
    shape : tuple of int
        Output shape per pose: ``(6, n)`` or ``(4, 4)``.
    steps : tuple
        In evaluation order, each either ``("let", symbol, expr)`` (a temporary) or
        ``("sincos", s_symbol, c_symbol, argument)`` (sine and cosine of one angle).
    outputs : tuple of sympy.Expr
        The ``rows * cols`` entries, row-major, in terms of q and the step symbols.
    machine_name, machine_source, types : str
        Description carried into the generated file's header.
    table : tuple of tuple
        The DH table as written, rows ``(type, theta, d, a, alpha)`` in the file's units.
    angle_unit, length_unit : str
    """

    kind: str
    method: str | None
    frame: str | None
    n: int
    shape: tuple[int, int]
    steps: tuple
    outputs: tuple
    machine_name: str
    machine_source: str
    types: str
    table: tuple
    angle_unit: str
    length_unit: str

    def used_joints(self, outside_angles: bool = False) -> list[int]:
        """0-based indices of the joint values the code reads (a Jacobian never reads
        the last joint's value: it cannot move the last frame's origin nor turn
        its axes relative to the others); with ``outside_angles``, other than in
        the arguments of sincos steps."""
        names = set()
        for step in self.steps:
            if step[0] == "let":
                names |= {s.name for s in step[2].free_symbols}
            elif not outside_angles:
                names |= {s.name for s in step[3].free_symbols}
        for expr in self.outputs:
            names |= {s.name for s in expr.free_symbols}
        return [i for i in range(self.n) if f"q{i + 1}" in names]

    def operation_count(self) -> int:
        """Arithmetic operations of the straight-line code (SymPy ``count_ops``), each
        ``sincos`` counted as one."""
        ops = sum(sp.count_ops(s[2]) if s[0] == "let" else 1 for s in self.steps)
        return ops + sum(sp.count_ops(e) for e in self.outputs)


def _check_kind(kind: str, method: str, frame: str) -> None:
    if kind not in KINDS:
        raise MachineError(f"unknown kind {kind!r}: expected one of {', '.join(KINDS)}")
    if method not in METHODS:
        raise MachineError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}")
    if frame not in FRAMES:
        raise MachineError(f"unknown frame {frame!r}: expected one of {', '.join(FRAMES)}")


def _symbolic_matrix(machine: Machine, kind: str, method: str, frame: str) -> sp.Matrix:
    if kind == "jacobian":
        return machine.symbolic_jacobian(method=method, frame=frame, geometry="numeric")
    return machine.symbolic_fkine(geometry="numeric")[-1]


def _evaluate_numbers(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every exact constant (π multiples, √2, cos of a constant, table
    rationals) evaluated to a Float of 30 digits; symbols untouched."""
    return expr.evalf(_EVALF_DIGITS)


class _TrigPairs:
    """Sine/cosine of the same argument, shared: ``sin(a)`` -> ``s_k``, ``cos(a)`` -> ``c_k``."""

    def __init__(self) -> None:
        self.symbols: dict[sp.Expr, tuple[sp.Symbol, sp.Symbol]] = {}

    def replace(self, expr: sp.Expr, steps: list) -> sp.Expr:
        """Replace the trig atoms of ``expr``, appending a sincos step for each new angle."""
        atoms = sorted(expr.atoms(sp.sin, sp.cos), key=sp.default_sort_key)
        if not atoms:
            return expr
        mapping = {}
        for atom in atoms:
            arg = atom.args[0]
            if arg not in self.symbols:
                k = len(self.symbols)
                self.symbols[arg] = (sp.Symbol(f"s{k}", real=True), sp.Symbol(f"c{k}", real=True))
                steps.append(("sincos", *self.symbols[arg], arg))
            s, c = self.symbols[arg]
            mapping[atom] = s if isinstance(atom, sp.sin) else c
        return expr.xreplace(mapping)


def cse_form(machine: Machine, kind: str = "jacobian", method: str = "vector",
             frame: str = "base") -> CSEForm:
    """The straight-line form of a machine's Jacobian or pose, common subexpressions shared.

    Parameters
    ----------
    machine : Machine
    kind : {"jacobian", "fkine"}
        The geometric Jacobian, shape ``(6, n)`` (paper eq. 14–17 or 8–11, and eq. 21
        for the frame), or the pose ``^0T_n``, shape ``(4, 4)`` (product of eq. 1).
    method : {"vector", "newton-euler"}
        Jacobian method; ``kind="fkine"`` refuses anything but the default.
    frame : {"base", "end-effector"}
        Jacobian coordinates; ``kind="fkine"`` refuses anything but the default.

    Returns
    -------
    CSEForm

    Notes
    -----
    The transformations here (CSE, constant evaluation, sincos pairing) are exact up
    to rounding; :mod:`reconkin.kernels` checks every kernel made from a form against
    the reference implementation at random poses before use.

    Examples
    --------
    >>> import reconkin
    >>> form = cse_form(reconkin.load("cnc-fig1b"))
    >>> form.shape, [float(form.outputs[6 * row]) for row in range(6)]   # joint 1: z_0
    ((6, 6), [0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    >>> sum(1 for s in form.steps if s[0] == "sincos")   # q4, q5 (q6 cannot move p_6)
    2
    """
    _check_kind(kind, method, frame)
    if kind == "fkine" and (method, frame) != (METHODS[0], FRAMES[0]):
        raise MachineError("kind 'fkine' takes no method or frame")
    M = _symbolic_matrix(machine, kind, method, frame)
    temps, (reduced,) = sp.cse(M)
    constants: dict[sp.Symbol, sp.Expr] = {}     # exact constant temporaries
    aliases: dict[sp.Symbol, sp.Expr] = {}       # temporaries that became one symbol/number
    steps: list = []
    trig = _TrigPairs()

    def prepare(expr: sp.Expr) -> sp.Expr:
        """Constants inlined and evaluated, aliases substituted, trig atoms paired."""
        expr = _evaluate_numbers(expr.xreplace(constants)).xreplace(aliases)
        return trig.replace(expr, steps)

    for sym, expr in temps:
        exact = expr.xreplace(constants)
        if not exact.free_symbols:
            constants[sym] = exact
            continue
        value = prepare(expr)
        if value.is_Symbol or value.is_Number:
            aliases[sym] = value
        else:
            steps.append(("let", sym, value))
    outputs = []
    for entry in reduced:
        value = prepare(entry)
        outputs.append(sp.Float(value, _EVALF_DIGITS) if not value.free_symbols else value)
    table = tuple((j.type, j.theta, j.d, j.a, j.alpha) for j in machine.joints)
    return CSEForm(kind=kind, method=method if kind == "jacobian" else None,
                   frame=frame if kind == "jacobian" else None, n=machine.n,
                   shape=(M.rows, M.cols), steps=tuple(steps), outputs=tuple(outputs),
                   machine_name=machine.name, machine_source=machine.source,
                   types=machine.types, table=table, angle_unit=machine.angle_unit,
                   length_unit=machine.length_unit)


# --- printing ---------------------------------------------------------------------

def _small_power(printer, expr) -> str | None:
    """``x*x*x`` for a small positive integer power, else None."""
    base, exp = expr.args
    if exp.is_Integer and 1 < int(exp) <= 4:
        b = printer.parenthesize(base, 100)
        return "(" + "*".join([b] * int(exp)) + ")"
    return None


class _PyPrinter(PythonCodePrinter):
    def _print_Float(self, expr) -> str:
        return repr(float(expr))

    def _print_Pow(self, expr, rational=False) -> str:
        return _small_power(self, expr) or super()._print_Pow(expr, rational)


class _CPrinter(C99CodePrinter):
    def _print_Float(self, expr) -> str:
        return repr(float(expr))

    def _print_Pow(self, expr) -> str:
        return _small_power(self, expr) or super()._print_Pow(expr)


def default_function_name(machine_name: str, kind: str = "jacobian") -> str:
    """A C/Python identifier from a machine's name: ``"Mitsubishi PA10-6C"`` ->
    ``"mitsubishi_pa10_6c_jacobian"``.

    >>> default_function_name("CNC machine (Fig. 1b)", "fkine")
    'cnc_machine_fig_1b_fkine'
    """
    slug = re.sub(r"[^0-9a-zA-Z]+", "_", machine_name).strip("_").lower() or "machine"
    if slug[0].isdigit():
        slug = "m_" + slug
    return f"{slug}_{kind}"


# Names a generated function may not take. Keywords of C (C89 to C23) and Python:
_C_KEYWORDS = frozenset("""auto break case char const continue default do double else enum
extern float for goto if inline int long register restrict return short signed sizeof static
struct switch typedef union unsigned void volatile while _Bool _Complex _Imaginary _Alignas
_Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local _BitInt _Decimal32 _Decimal64
_Decimal128 alignas alignof bool constexpr false nullptr static_assert thread_local true typeof
typeof_unqual asm fortran""".split())
# <math.h> functions (C99 and the GNU/POSIX extras that gcc's default mode declares), each
# also with its float ("f") and long double ("l") variant:
_C_MATH_BASE = """acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2
expm1 exp10 pow10 frexp ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln scalb cbrt fabs
hypot pow sqrt erf erfc lgamma tgamma gamma lgamma_r gamma_r ceil floor nearbyint rint lrint
llrint round lround llround trunc fmod remainder remquo drem copysign nan nextafter nexttoward
fdim fmax fmin fma sincos significand finite isinf isnan j0 j1 jn y0 y1 yn""".split()
_C_LIBRARY = frozenset(
    [f + suffix for f in _C_MATH_BASE for suffix in ("", "f", "l")]
    + """fpclassify isfinite isnormal signbit isgreater isgreaterequal isless islessequal
islessgreater isunordered math_errhandling signgam float_t double_t lgammaf_r lgammal_r
gammaf_r gammal_r
memcpy memmove memset memcmp memchr memccpy strcpy strncpy strcat strncat strcmp strncmp strcoll
strxfrm strchr strrchr strspn strcspn strpbrk strstr strtok strlen strerror strdup strndup
strnlen stpcpy stpncpy strsep strsignal strcasecmp strncasecmp bcmp bcopy bzero explicit_bzero
index rindex ffs ffsl ffsll size_t ptrdiff_t wchar_t locale_t intmax_t uintmax_t intptr_t
uintptr_t main errno assert abs labs malloc free exit abort linux unix i386""".split())
# Reserved for the C library or its macros: leading underscores (reserved at file scope),
# names ending in "_t" (POSIX types), names with no lower-case letter (macros: NAN,
# INFINITY, M_PI, INT8_C, ...), the prefixes str/mem/wcs/is/to + lower case (C's future
# library directions).
_RESERVED = re.compile(r"_.*|.*_t|[^a-z]*|(str|mem|wcs|is|to)[a-z].*")
# names the generated sources use themselves (module globals, locals, helpers)
_USED = frozenset({"np", "N_JOINTS", "SHAPE", "Q", "out", "q", "S", "C", "A", "N", "i", "j"})
_LOCAL = re.compile(r"(q|s|c|x)\d+|rk_sincos(_fast)?")


def _check_name(name: str) -> str:
    """``name`` if it can name the generated function in both languages, else
    MachineError.

    Refused: anything but an ASCII identifier; keywords of C (to C23) and Python; the
    builtins of Python; every name that ``<math.h>``, ``<stdint.h>`` and ``<string.h>``
    declare or define, including their float/long double variants, GNU extensions and
    macros; names the C standard or POSIX reserve (a leading underscore, a ``_t``
    ending, no lower-case letter, ``str``/``mem``/``wcs``/``is``/``to`` followed by a
    lower-case letter); and the names the generated code uses itself (``np``,
    its helpers ``rk_sincos``, ``rk_sincos_fast``, its temporaries ``q1``, ``s1``, ``c1``,
    ``x1``, ...).
    """
    import builtins
    import keyword
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise MachineError(f"function name {name!r} is not a valid C/Python identifier")
    if keyword.iskeyword(name) or keyword.issoftkeyword(name) or name in _C_KEYWORDS:
        raise MachineError(f"function name {name!r} is a keyword of Python or C")
    if name in _C_LIBRARY or name in _USED or _LOCAL.fullmatch(name) \
            or _RESERVED.fullmatch(name) or hasattr(builtins, name):
        raise MachineError(f"function name {name!r} clashes with a name of the C library, "
                           f"the Python builtins or the generated code (or one reserved "
                           f"for them)")
    return name


_COMMENT_SAFE = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                          " .,:;()[]{}<>+-=_/'&%#@!~|^$")


def comment_text(text: str) -> str:
    r"""``text`` as ASCII that is inert inside a generated comment or docstring.

    Every character outside a fixed set of letters, digits, space and punctuation is
    written as ``<U+XXXX>``. The set holds no quote ``"``, no backslash, no ``*``, no
    ``?`` and no control character, so the result can close neither a Python
    triple-quoted string nor a C block comment, nor form an escape, a trigraph or a
    line splice: text from a machine file can never become code.

    Examples
    --------
    >>> comment_text('ab */ "x" \\ ü\n')
    'ab <U+002A>/ <U+0022>x<U+0022> <U+005C> <U+00FC><U+000A>'
    """
    return "".join(ch if ch in _COMMENT_SAFE else f"<U+{ord(ch):04X}>" for ch in str(text))


def _describe(form: CSEForm, comment: str) -> list[str]:
    """Header lines: what the function computes, conventions, the table, the generator."""
    from . import __version__
    what = (f"geometric Jacobian, {form.method} method, {form.frame} frame, rows (v, omega) "
            f"of the last frame's origin, shape {form.shape}"
            if form.kind == "jacobian" else f"pose ^0T_{form.n} of the last frame, shape (4, 4)")
    lines = [
        f"{comment_text(form.machine_name)}: {what}.",
        f"Source of the DH table: {comment_text(form.machine_source) or 'not given'}.",
        f"Standard DH, A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha) (Filiposka, Djuric, ElMaraghy "
        f"2014, eq. 1); joint types {form.types}.",
        f"Joint values q1..q{form.n}: rad for R joints (added to theta), "
        f"{comment_text(form.length_unit) or 'length unit'} for T joints (added to d).",
        f"Output row-major; lengths in {comment_text(form.length_unit) or 'the table unit'}.",
        f"DH table (type, theta, d, a, alpha), angles in {comment_text(form.angle_unit)}:",
    ]
    lines += [f"  {comment_text(t)} {float(th)!r} {float(d)!r} {float(a)!r} {float(al)!r}"
              for t, th, d, a, al in form.table]
    lines.append(f"Generated by reconkin {__version__} (SymPy {sp.__version__}) from the "
                 f"symbolic model with common subexpressions eliminated; "
                 f"{form.operation_count()} operations.")
    return [f"{comment}{line}".rstrip() for line in lines]


def python_source(form: CSEForm, name: str | None = None) -> str:
    """A self-contained Python module (imports NumPy only) evaluating ``form``.

    The module defines ``NAME(Q)`` returning shape ``(*Q.shape[:-1], rows, cols)`` for
    ``Q`` of shape ``(n,)`` or ``(N, n)``, and ``NAME_into(Q, out)`` writing into ``out``.

    Examples
    --------
    >>> import reconkin
    >>> src = python_source(cse_form(reconkin.load("cnc-fig1b")), name="cnc")
    >>> namespace = {}
    >>> exec(src, namespace)
    >>> namespace["cnc"]([0, 0, 0, 0, 0.5, 0]).shape
    (6, 6)
    """
    name = _check_name(name or default_function_name(form.machine_name, form.kind))
    p = _PyPrinter()
    rows, cols = form.shape
    doc = _describe(form, "")
    out = ['"""' + doc[0], "", *doc[1:], '"""', "", "import numpy as np", "",
           f'__all__ = ["{name}", "{name}_into"]', "", f"N_JOINTS = {form.n}",
           f"SHAPE = {form.shape}", "", "",
           f"def {name}_into(Q, out):",
           f'    """Evaluate at ``Q`` (shape ``(..., {form.n})``) into ``out`` '
           f'(shape ``(..., {rows}, {cols})``)."""']
    out += [f"    q{i + 1} = Q[..., {i}]" for i in form.used_joints()]
    for step in form.steps:
        if step[0] == "let":
            out.append(f"    {step[1]} = {p.doprint(step[2])}")
        else:
            _, s, c, arg = step
            out.append(f"    {s} = np.sin({p.doprint(arg)})")
            out.append(f"    {c} = np.cos({p.doprint(arg)})")
    for k, expr in enumerate(form.outputs):
        out.append(f"    out[..., {k // cols}, {k % cols}] = {p.doprint(expr)}")
    out += ["    return out", "", "",
            f"def {name}(Q):",
            f'    """Shape ``(..., {rows}, {cols})`` for ``Q`` of shape ``(..., {form.n})``.',
            "",
            f"    {doc[0]}",
            '    """',
            "    Q = np.asarray(Q, dtype=float)",
            f"    if Q.ndim == 0 or Q.shape[-1] != {form.n}:",
            f'        raise ValueError(f"expected Q of shape (..., {form.n}), got {{Q.shape}}")',
            f"    return {name}_into(Q, np.empty(Q.shape[:-1] + SHAPE))", ""]
    return "\n".join(out)


def _taylor(first: int, count: int) -> list[float]:
    """Coefficients ``(-1)^k / (2k + first)!`` for k = 1..count of sin (first=1) or cos
    (first=0): the Taylor series, whose truncation after r^17 / r^18 is below 1e-19 on
    |r| <= π/4."""
    return [float(Fraction((-1) ** k, math.factorial(2 * k + first))) for k in range(1, count + 1)]


def _horner(coefficients: list[float], var: str) -> str:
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
    const double sr = r + r * z * {_horner(_taylor(1, 8), "z")};
    const double cr = 1.0 - 0.5 * z + z * z * {_horner(_taylor(0, 9)[1:], "z")};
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


_C_BLOCK = 32


def _c_body(form: CSEForm, p: _CPrinter, blocked: bool) -> list[str]:
    """Statements of one pose: joint values, temporaries, sincos pairs, outputs.

    ``blocked``: the sines and cosines are read from the block's arrays ``S``, ``C``
    (pair k of this pose at ``[k * RK_BLOCK]``) instead of being computed."""
    used = form.used_joints(outside_angles=blocked)
    body = [] if used else ["    (void)q;"]
    body += [f"    const double q{i + 1} = q[{i}];" for i in used]
    k = 0
    for step in form.steps:
        if step[0] == "let":
            body.append(f"    const double {step[1]} = {p.doprint(step[2])};")
        elif blocked:
            body.append(f"    const double {step[1]} = S[{k} * RK_BLOCK], "
                        f"{step[2]} = C[{k} * RK_BLOCK];")
            k += 1
        else:
            body.append(f"    double {step[1]}, {step[2]};")
            body.append(f"    rk_sincos({p.doprint(step[3])}, &{step[1]}, &{step[2]});")
    body += [f"    out[{k}] = {p.doprint(expr)};" for k, expr in enumerate(form.outputs)]
    return body


def _angles_in_q(form: CSEForm) -> list[sp.Expr]:
    """The argument of each sincos pair written in q1..qn only (temporaries inlined)."""
    lets = {step[1]: step[2] for step in form.steps if step[0] == "let"}
    angles = []
    for step in form.steps:
        if step[0] == "sincos":
            arg = step[3]
            while arg.free_symbols & lets.keys():
                arg = arg.xreplace(lets)
            angles.append(arg)
    return angles


def c_source(form: CSEForm, name: str | None = None) -> str:
    """A self-contained C99 file evaluating ``form``; compile with ``cc -O2 -lm``.

    Functions (``K = rows * cols``, outputs row-major)::

        int  NAME(const double *q, double *out);         /* q[n] -> out[K]; 1 if q not finite */
        int  NAME_args(double q1, ..., double qn, double *out);   /* the same, q by value */
        void NAME_batch(long N, const double *Q, double *out);    /* Q[N*n] -> out[N*K] */

    ``NAME_batch`` does not check its input (the caller does). It works in blocks of
    32 poses: first every sine and cosine of the block in one branch-free loop (which
    the compiler can vectorize), then the rest of each pose.

    Examples
    --------
    >>> import reconkin
    >>> src = c_source(cse_form(reconkin.load("pa10-6c")), name="pa10")
    >>> "void pa10_batch(long N, const double *Q, double *out)" in src
    True
    """
    name = _check_name(name or default_function_name(form.machine_name, form.kind))
    p = _CPrinter()
    rows, cols = form.shape
    n, size = form.n, rows * cols
    angles = _angles_in_q(form)
    pairs = len(angles)
    args = ", ".join(f"double q{i + 1}" for i in range(n))
    finite = " && ".join(f"isfinite(q[{i}])" for i in range(n))
    header = "\n".join(["/*", *_describe(form, " * "), " */"])
    nl = "\n"
    if pairs:
        used = sorted({int(str(sym)[1:]) for a in angles for sym in a.free_symbols})
        q_of_j = [f"        const double q{i} = q[{i - 1}];" for i in used]
        angle_of_j = [f"        A[{k} * RK_BLOCK + j] = {p.doprint(a)};"
                      for k, a in enumerate(angles)]
        block = f"""
/* the rest of one pose, its sines and cosines given (pair k at S[k * RK_BLOCK]) */
static inline void {name}_tail(const double *restrict q, const double *restrict S,
                               const double *restrict C, double *restrict out)
{{
{nl.join(_c_body(form, p, blocked=True))}
}}

/* RK_BLOCK poses: the angles, then all their sines and cosines in one branch-free loop
   (vectorized by the compiler), the C library for any angle beyond its range, then the
   rest of each pose */
static void {name}_block(const double *restrict Q, double *restrict out)
{{
    double A[{pairs} * RK_BLOCK], S[{pairs} * RK_BLOCK], C[{pairs} * RK_BLOCK];
    for (int j = 0; j < RK_BLOCK; j++) {{
        const double *q = Q + j * {n};
{nl.join(q_of_j)}
{nl.join(angle_of_j)}
    }}
    int slow = 0;
    for (int j = 0; j < {pairs} * RK_BLOCK; j++)
        slow |= !(fabs(A[j]) <= {TRIG_FAST_LIMIT!r});
    for (int j = 0; j < {pairs} * RK_BLOCK; j++)
        rk_sincos_fast(A[j], &S[j], &C[j]);
    if (slow)
        for (int j = 0; j < {pairs} * RK_BLOCK; j++)
            if (!(fabs(A[j]) <= {TRIG_FAST_LIMIT!r}))
                rk_sincos(A[j], &S[j], &C[j]);
    for (int j = 0; j < RK_BLOCK; j++)
        {name}_tail(Q + j * {n}, S + j, C + j, out + j * {size});
}}
"""
        loop = f"""    long i = 0;
    for (; i + RK_BLOCK <= N; i += RK_BLOCK)
        {name}_block(Q + i * {n}, out + i * {size});
    for (; i < N; i++)
        {name}_eval(Q + i * {n}, out + i * {size});"""
    else:
        block = ""
        loop = f"""    for (long i = 0; i < N; i++)
        {name}_eval(Q + i * {n}, out + i * {size});"""
    return f"""{header}
#include <math.h>
#include <stdint.h>
#include <string.h>

#define RK_BLOCK {_C_BLOCK}

{c_sincos_source()}
/* one pose: q[{n}] -> out[{size}] ({rows}x{cols}, row-major) */
static inline void {name}_eval(const double *restrict q, double *restrict out)
{{
{nl.join(_c_body(form, p, blocked=False))}
}}
{block}
/* one pose; returns 1 (out untouched) if a joint value is not finite, else 0 */
int {name}(const double *q, double *out)
{{
    if (!({finite})) return 1;
    {name}_eval(q, out);
    return 0;
}}

/* one pose, the joint values passed by value */
int {name}_args({args}, double *out)
{{
    const double q[{n}] = {{{", ".join(f"q{i + 1}" for i in range(n))}}};
    return {name}(q, out);
}}

/* N poses: Q[N*{n}] row-major -> out[N*{size}]; Q is not checked */
void {name}_batch(long N, const double *Q, double *out)
{{
{loop}
}}
"""


def source(machine: Machine, lang: str, kind: str = "jacobian", method: str = "vector",
           frame: str = "base", name: str | None = None) -> str:
    """Self-contained source in ``lang`` ("python" or "c") for a machine's kernel.

    See :func:`cse_form`, :func:`python_source`, :func:`c_source`.
    """
    if lang not in LANGS:
        raise MachineError(f"unknown language {lang!r}: expected one of {', '.join(LANGS)}")
    if name is not None:
        _check_name(name)
    form = cse_form(machine, kind=kind, method=method, frame=frame)
    return python_source(form, name) if lang == "python" else c_source(form, name)
