"""The C printer: a self-contained C99 file evaluating a :class:`KernelForm`.

The file includes only ``<math.h>``, ``<stdint.h>`` and ``<string.h>`` and defines a
one-pose and an N-pose function of the Jacobian (Filiposka, Djuric, ElMaraghy 2014,
eq. 14–17 or 8–11, eq. 21) or the pose ``^0T_n`` (eq. 1). The N-pose function works
in blocks: first every sine and cosine of the block (:mod:`reconkin.codegen.sincos`),
then the rest of each pose.
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter

from .form import KernelForm
from .names import _check_name, default_function_name
from .printing import _NumbersAsDoubles, _describe
from .sincos import TRIG_FAST_LIMIT, c_sincos_source

__all__ = ["c_source"]

_C_BLOCK = 32


class _CPrinter(_NumbersAsDoubles, C99CodePrinter):
    pass


def _c_body(form: KernelForm, p: _CPrinter, blocked: bool) -> list[str]:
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


def _angles_in_q(form: KernelForm) -> list[sp.Expr]:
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


def _c_blocks(form: KernelForm, p: _CPrinter, name: str, angles: list[sp.Expr]) -> str:
    """``NAME_tail`` and ``NAME_block``: RK_BLOCK poses, their sincos pairs first.

    ``angles`` (:func:`_angles_in_q`, not empty) are the arguments of the pairs."""
    rows, cols = form.shape
    n, size, pairs = form.n, rows * cols, len(angles)
    nl = "\n"
    used = sorted({int(str(sym)[1:]) for a in angles for sym in a.free_symbols})
    q_of_j = [f"        const double q{i} = q[{i - 1}];" for i in used]
    angle_of_j = [f"        A[{k} * RK_BLOCK + j] = {p.doprint(a)};"
                  for k, a in enumerate(angles)]
    return f"""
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


def _c_batch_loop(name: str, n: int, size: int, blocked: bool) -> str:
    """The body of ``NAME_batch``: whole blocks (if ``blocked``), then single poses."""
    if not blocked:
        return f"""    for (long i = 0; i < N; i++)
        {name}_eval(Q + i * {n}, out + i * {size});"""
    return f"""    long i = 0;
    for (; i + RK_BLOCK <= N; i += RK_BLOCK)
        {name}_block(Q + i * {n}, out + i * {size});
    for (; i < N; i++)
        {name}_eval(Q + i * {n}, out + i * {size});"""


def _c_entry_points(name: str, n: int, size: int, loop: str) -> str:
    """The file's three public functions: ``NAME``, ``NAME_args``, ``NAME_batch``."""
    args = ", ".join(f"double q{i + 1}" for i in range(n))
    finite = " && ".join(f"isfinite(q[{i}])" for i in range(n))
    return f"""/* one pose; returns 1 (out untouched) if a joint value is not finite, else 0 */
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


def c_source(form: KernelForm, name: str | None = None) -> str:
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
    >>> from reconkin.codegen import cse_form
    >>> src = c_source(cse_form(reconkin.load("pa10-6c")), name="pa10")
    >>> "void pa10_batch(long N, const double *Q, double *out)" in src
    True
    """
    name = _check_name(name or default_function_name(form.machine_name, form.kind))
    p = _CPrinter()
    rows, cols = form.shape
    n, size = form.n, rows * cols
    angles = _angles_in_q(form)
    block = _c_blocks(form, p, name, angles) if angles else ""
    header = "\n".join(["/*", *_describe(form, " * "), " */"])
    nl = "\n"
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
""" + _c_entry_points(name, n, size, _c_batch_loop(name, n, size, bool(angles)))
