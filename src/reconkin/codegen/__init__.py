"""Source code generated from the symbolic model: CSE'd kernels for Python/NumPy and C.

A machine's symbolic Jacobian (paper eq. 14–17 for the vector method, eq. 8–11 for
Newton–Euler, eq. 21 for the change of frame) or its pose ``^0T_n`` (the product of
the paper's link transforms, eq. 1) is built with the table's numbers exact
(``geometry="numeric"``), its common subexpressions are eliminated (SymPy's
``cse``), the remaining exact constants (``cos(617π/9000)``, ``√2/2``, table
lengths) are evaluated to doubles, and every sine and cosine of a joint angle becomes
one ``sincos`` pair. The result, a :class:`KernelForm` (:func:`cse_form`), prints as

- :func:`python_source`: a self-contained Python module (only NumPy imported) whose
  function evaluates one pose, shape ``(n,)``, or a batch, shape ``(N, n)``;
- :func:`c_source`: a self-contained C99 file (only ``<math.h>``, ``<stdint.h>``,
  ``<string.h>``) with a one-pose and an N-pose function.

Neither imports reconkin. :mod:`reconkin.kernels` runs the same sources (and checks
them against the reference implementation at random poses before using them).

Conventions: standard DH; the Jacobian is geometric, of the origin of the last frame,
rows ``(v, ω)``, columns the joints, in base or end-effector coordinates; outputs are
row-major, ``(6, n)`` for a Jacobian and ``(4, 4)`` for a pose.

Text from the machine file reaches a generated source only through
:func:`comment_text`, numbers only as ``repr(float)``.

Modules: :mod:`~reconkin.codegen.form` (the straight-line form),
:mod:`~reconkin.codegen.names` (function names, comment text),
:mod:`~reconkin.codegen.printing` (what both printers share),
:mod:`~reconkin.codegen.python`, :mod:`~reconkin.codegen.c` (the printers),
:mod:`~reconkin.codegen.sincos` (the C sine and cosine).
"""

from __future__ import annotations

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import LANGS, check_lang
from .c import c_source
from .form import KINDS, KernelForm, cse_form
from .names import _COMMENT_SAFE, _check_name, comment_text, default_function_name  # noqa: F401
from .python import python_source
from .sincos import TRIG_FAST_LIMIT, c_sincos_source

__all__ = [
    "KINDS", "LANGS", "TRIG_FAST_LIMIT", "KernelForm", "cse_form", "python_source",
    "c_source", "source", "default_function_name", "c_sincos_source", "comment_text",
    "check_exportable",
]


def check_exportable(machine: Machine) -> Machine:
    """``machine`` if exported code computes what its methods compute, else MachineError.

    Generated code evaluates the DH chain, frame 0 to frame n (the paper's equations);
    a machine with a ``[base]`` or ``[tool]`` frame is measured at its tool point in the
    world frame, which the generated code does not include, so it is refused rather
    than exported with the frames silently left out.
    """
    if machine.base is not None or machine.tool is not None:
        raise MachineError(f"codegen: {machine.name} has a base or tool frame; generated "
                           f"code covers the DH chain only (frame 0 to frame n), so it is "
                           f"not exported: remove [base] and [tool] to export the chain")
    return machine


def source(machine: Machine, lang: str, kind: str = "jacobian", method: str = "vector",
           frame: str = "base", name: str | None = None) -> str:
    """Self-contained source in ``lang`` ("python" or "c") for a machine's kernel.

    See :func:`cse_form`, :func:`python_source`, :func:`c_source`; refused for a machine
    with base or tool frames (:func:`check_exportable`).
    """
    check_lang(lang)
    check_exportable(machine)
    if name is not None:
        _check_name(name)
    form = cse_form(machine, kind=kind, method=method, frame=frame)
    return python_source(form, name) if lang == "python" else c_source(form, name)
