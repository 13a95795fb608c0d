"""Names and comments of generated code: the function's identifier and inert comment text.

Two gates between a machine file and generated source. :func:`default_function_name`
and :func:`_check_name` make and check the generated function's name (an identifier
valid and unclaimed in both Python and C); :func:`comment_text` turns any text of the
file (machine name, source, units, joint types) into ASCII that cannot leave a comment
or docstring. Numbers reach generated code only as ``repr(float)``.
"""

from __future__ import annotations

import re

from ..errors import MachineError

__all__ = ["default_function_name", "comment_text"]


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

