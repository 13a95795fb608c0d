"""The Python printer: a self-contained NumPy module evaluating a :class:`KernelForm`.

The module imports only NumPy and evaluates one pose, shape ``(n,)``, or a batch,
shape ``(N, n)``, of the Jacobian (Filiposka, Djuric, ElMaraghy 2014, eq. 14–17 or
8–11, eq. 21) or the pose ``^0T_n`` (eq. 1).
"""

from __future__ import annotations

from sympy.printing.pycode import PythonCodePrinter

from .form import KernelForm
from .names import _check_name, default_function_name
from .printing import _NumbersAsDoubles, _describe

__all__ = ["python_source"]


class _PyPrinter(_NumbersAsDoubles, PythonCodePrinter):
    pass


def python_source(form: KernelForm, name: str | None = None) -> str:
    """A self-contained Python module (imports NumPy only) evaluating ``form``.

    The module defines ``NAME(Q)`` returning shape ``(*Q.shape[:-1], rows, cols)`` for
    ``Q`` of shape ``(n,)`` or ``(N, n)``, and ``NAME_into(Q, out)`` writing into ``out``.

    Examples
    --------
    >>> import reconkin
    >>> from reconkin.codegen import cse_form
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
