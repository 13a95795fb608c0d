"""The straight-line form of a machine's Jacobian or pose: CSE, constants, sincos pairs.

The symbolic Jacobian (Filiposka, Djuric, ElMaraghy 2014, eq. 14–17 for the vector
method, eq. 8–11 for Newton–Euler, eq. 21 for the change of frame) or the pose
``^0T_n`` (the product of the link transforms, eq. 1) is built with the table's numbers
exact, its common subexpressions are eliminated (SymPy's ``cse``), the remaining exact
constants are evaluated to 30 digits, and every sine and cosine of one angle becomes
one ``sincos`` step. The result is a :class:`KernelForm`, which the printers of
:mod:`reconkin.codegen` write as Python or C.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..errors import MachineError
from ..model import MachineModel as Machine
from ..options import FRAMES, KINDS, METHODS, check_frame, check_kind, check_method

__all__ = ["KINDS", "KernelForm", "cse_form"]

_EVALF_DIGITS = 30


@dataclass(frozen=True)
class KernelForm:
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

    def operations(self):
        """Operations of the straight-line code (:func:`reconkin.symbolic.opcount.count`, form
        ``"after CSE"``): the temporaries, each sine-cosine pair as two functions, the
        outputs."""
        from ..symbolic.opcount import OperationCount, count
        c = count(self.outputs, "after CSE",
                  [(s[1], s[2]) for s in self.steps if s[0] == "let"])
        pairs = sum(1 for s in self.steps if s[0] != "let")
        return c + OperationCount(0, 0, 2 * pairs, "after CSE")

    def operation_count(self) -> int:
        """The total of :meth:`operations`."""
        return self.operations().total


def _check_kind(kind: str, method: str, frame: str) -> None:
    """``kind``, ``method`` and ``frame`` checked by :mod:`reconkin.options`."""
    check_kind(kind)
    check_method(method)
    check_frame(frame)


#: Jacobians simplified before the kernel is made: of at most this many joints, and of
#: at most :data:`SIMPLIFY_OPS` operations unsimplified.
SIMPLIFY_JOINTS = 7
#: The size bound: the usual tables, whose twists are multiples of 90°, are far below
#: it (the built-in machines: 3 to 3,103 operations; simplified in under a second,
#: the operations after CSE halved), and so are some others (the PA10-6C's lengths
#: with 30° and −60° on joints 3 and 5: 3,667, 0.9 s). Arbitrary twists on the first
#: joints reach 31,000 (two) to 113,000 (four), whose simplification takes 18 s to 3
#: minutes and saves a few per cent after CSE: those are made from the unsimplified
#: form.
SIMPLIFY_OPS = 10_000


def _simplify_first(machine: Machine, J: sp.Matrix) -> bool:
    """Whether the kernel of ``J`` is made from its simplified form."""
    if machine.n > SIMPLIFY_JOINTS:
        return False
    from ..symbolic.simplify import count_ops
    return count_ops(list(J), "raw") <= SIMPLIFY_OPS


def _symbolic_matrix(machine: Machine, kind: str, method: str, frame: str) -> sp.Matrix:
    """The matrix the kernel computes: the symbolic Jacobian (simplified first by
    :func:`reconkin.symbolic.simplify.simplify_machine_jacobian`, checked equal to the raw form
    at random points, when :func:`_simplify_first` says so), or the pose."""
    if kind == "jacobian":
        J = machine.symbolic_jacobian(method=method, frame=frame, geometry="numeric")
        if _simplify_first(machine, J):
            from ..symbolic.simplify import simplify_machine_jacobian
            J = simplify_machine_jacobian(machine, J)
        return J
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


def _straight_line(M: sp.Matrix) -> tuple[list, list]:
    """``(steps, outputs)`` of ``M``: SymPy's ``cse``, then constant temporaries inlined
    and evaluated, temporaries that became one symbol or number substituted, and the
    sines and cosines paired (see :class:`KernelForm`)."""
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
    return steps, outputs


def cse_form(machine: Machine, kind: str = "jacobian", method: str = "vector",
             frame: str = "base") -> KernelForm:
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
    KernelForm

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
    steps, outputs = _straight_line(M)
    table = tuple((j.type, j.theta, j.d, j.a, j.alpha) for j in machine.joints)
    return KernelForm(kind=kind, method=method if kind == "jacobian" else None,
                      frame=frame if kind == "jacobian" else None, n=machine.n,
                      shape=(M.rows, M.cols), steps=tuple(steps), outputs=tuple(outputs),
                      machine_name=machine.name, machine_source=machine.source,
                      types=machine.types, table=table, angle_unit=machine.angle_unit,
                      length_unit=machine.length_unit)
