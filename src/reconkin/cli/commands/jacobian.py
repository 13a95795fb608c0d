"""``reconkin jacobian``: the geometric Jacobian at q, or symbolic."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ... import io
from ..support import (add_machine_argument, format_matrix, parse_q, parse_values,
                       print_json, q_units)
from ...support.display import one_line
from ...errors import MachineError
from ...machine import Machine
from ...options import FRAMES, METHODS
from ...tasks import TASKS
from .fk import describe, placements

NAME = "jacobian"
HELP = "the geometric Jacobian (rows v, ω), numeric at q or symbolic"
ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: Row labels of each task (reconkin.tasks); tool-axis in the base frame: the tool
#: axis' rate along the tool's x and y axes.
TASK_ROWS = {("pose", "base"): ROWS, ("pose", "end-effector"): ROWS,
             ("position", "base"): ROWS[:3], ("position", "end-effector"): ROWS[:3],
             ("tool-axis", "end-effector"): ROWS[:5],
             ("tool-axis", "base"): ROWS[:3] + ("xt.dz", "yt.dz")}
WARN_COND = 1e3   # default of --warn-cond


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_machine_argument(parser)
    parser.add_argument("--q", metavar="Q1,...,Qn",
                        help="joint values: rad (R joints), length unit (T joints)")
    parser.add_argument("--method", default="vector", choices=METHODS)
    parser.add_argument("--frame", default="base", choices=FRAMES)
    parser.add_argument("--task", default="pose", choices=TASKS,
                        help="rows: pose (6), position (3 linear), tool-axis (5: linear "
                             "and the tool axis' motion, no spin about it)")
    parser.add_argument("--degrees", action="store_true", help="read R joint values in degrees")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--symbolic", action="store_true", help="print the symbolic Jacobian")
    parser.add_argument("--latex", action="store_true", help="with --symbolic: LaTeX")
    parser.add_argument("--length", type=float, default=None, metavar="L",
                        help="characteristic length for the condition number (linear rows "
                             "/ L; default: sum of the arm's link lengths)")
    parser.add_argument("--warn-cond", type=float, default=None, metavar="K",
                        help="warn on stderr when the condition number exceeds K "
                             "(default 1000)")


def run(args: argparse.Namespace) -> int:
    if args.machine == "gkm":
        if not args.symbolic:
            raise MachineError("jacobian gkm: the unified CNC-R GKM is symbolic: give "
                               "--symbolic")
        return _symbolic(None, args)
    if (args.symbolic and io.is_structure_code(args.machine)
            and getattr(args, "structure_geometry", None) is None):
        return _symbolic(None, args, code=args.machine)     # symbolic lengths
    m = io.load(args.machine)
    if args.symbolic:
        return _symbolic(m, args)
    if args.q is None:
        raise MachineError("jacobian: give --q Q1,...,Qn, or --symbolic")
    if args.latex:
        raise MachineError("jacobian: --latex goes with --symbolic")
    from ...singularity.measures import characteristic_length
    warn_cond = WARN_COND if args.warn_cond is None else args.warn_cond
    if not warn_cond > 1:
        raise MachineError(f"jacobian: --warn-cond must be a number above 1, got "
                           f"{warn_cond}")
    if args.length is not None and not (math.isfinite(args.length) and args.length > 0):
        raise MachineError(f"jacobian: --length must be a positive length, got {args.length}")
    given = parse_values(args.q, m)
    q = parse_q(args.q, m, args.degrees)
    length = characteristic_length(m) if args.length is None else args.length
    with np.errstate(over="ignore", invalid="ignore"):   # an overflow shows as inf/null
        J = m.jacobian(q, method=args.method, frame=args.frame, task=args.task)
        cond = _task_condition(m, q, length, args.task)
    rows = TASK_ROWS[(args.task, args.frame)]
    name = one_line(m.name)
    if args.json:      # q as given, in q_units; inf/nan as null
        print_json({"machine": m.name, "joints": list(m.joint_names), "q": given.tolist(),
                    "q_units": q_units(m, args.degrees),
                    "method": args.method, "frame": args.frame, "rows": list(rows),
                    "jacobian": J.tolist(), "condition_number": _json_number(cond),
                    "length": length, "near_singular": bool(cond > warn_cond),
                    "task": args.task, **placements(m)})
    else:
        point = "tool point" if m.tool is not None else f"origin of frame {m.n}"
        print(f"{name}: geometric Jacobian of the {point}, {args.method} method, "
              f"{args.frame} frame, rows (v, ω)"
              + ("" if args.task == "pose" else f", task {args.task}"))
        for line in describe(m):
            print(line)
        print(format_matrix(J, rows, m.joint_names))
        print(f"condition number: {cond:.6g} (linear rows / L, L = {length:g} "
              f"{one_line(m.length_unit)})")
    if cond > warn_cond:
        print(f"reconkin: warning: near a singular pose: condition number {cond:.3g} > "
              f"{warn_cond:g} (see 'reconkin singularities {one_line(args.machine)}')",
              file=sys.stderr)
    return 0


def _task_condition(m: Machine, q: np.ndarray, length: float, task: str) -> float:
    """The condition number of the scaled task Jacobian (world frame) at ``q``: as
    before for a machine without placements and the pose task, else from the task
    Jacobian of the tool point (:func:`reconkin.api.condition_number`)."""
    if task == "pose" and not m.has_frames:
        from ...singularity.measures import scaled_jacobian
        return _condition_number(scaled_jacobian(m, m.jacobian(q), length))
    if not np.isfinite(q).all():
        return math.inf
    return float(m.condition_number(q, length=length, task=task))


def _condition_number(J: np.ndarray, singular_rtol: float = 1e-15) -> float:
    """``σ_max / σ_min`` of the scaled Jacobian ``J`` (inf when σ_min ≤ singular_rtol ·
    σ_max), as :func:`reconkin.singularity.measures.condition_number` computes it, but
    from the Jacobian already at hand: no kernel is generated, so a single pose costs
    the same for any number of joints."""
    if not np.isfinite(J).all():
        return math.inf
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > s[0] * singular_rtol else math.inf


def _aliases(m: Machine) -> str:
    """`` (q1 = C, q2 = A)``: the names of the joints that have one, for the symbolic
    Jacobian (whose variables are q1..qn); empty when none has."""
    pairs = [f"q{i} = {j.name}" for i, j in enumerate(m.joints, start=1) if j.name]
    return f" ({', '.join(pairs)})" if pairs else ""


def _json_number(x: float) -> float | None:
    """A float for JSON: ``None`` for an infinite condition number (singular pose)."""
    return float(x) if math.isfinite(x) else None


def _symbolic(m: Machine | None, args: argparse.Namespace, code: str | None = None) -> int:
    """Print the simplified symbolic Jacobian of ``m``, or of the unified GKM (``None``),
    or of the unified GKM with the structure ``code`` substituted (R_i, T_i, K_si, K_ci;
    θ_i, d_i, a_i stay symbols)."""
    import sympy as sp
    from ... import gkm
    from ...symbolic.simplify import simplify_machine_jacobian
    given = [name for name, value in (("--q", args.q), ("--degrees", args.degrees),
                                      ("--json", args.json), ("--length", args.length),
                                      ("--warn-cond", args.warn_cond),
                                      ("--task", args.task != "pose")) if value]
    if given:
        raise MachineError(f"jacobian: --symbolic takes no {', '.join(given)}")
    if m is None:
        form = gkm.unified_form(args.method, frame=args.frame)
        temps, reduced = form.temps, sp.Matrix(6, 6, form.entries)
        title = (f"CNC-R GKM (unified, simplified): geometric Jacobian, {args.method} method, "
                 f"{args.frame} frame, rows (v, ω), in q1..q6, R1..R3, T1..T3 (R_i + T_i = 1), "
                 f"theta_i, d_i, a_i, Ks_i, Kc_i (Kc1 = Kc4 = Kc5 = 0 by Table 2)")
        if code is not None:
            config = gkm.Configuration.from_code(code)
            values = gkm.substitution(config)
            temps = tuple((t, e.subs(values)) for t, e in temps)
            reduced = reduced.subs(values)
            title = (f"CNC-R GKM structure {config.code} (the unified model with its R_i, "
                     f"T_i, Ks_i, Kc_i): geometric Jacobian, {args.method} method, "
                     f"{args.frame} frame, rows (v, ω), in q1..q6, theta_i, d_i, a_i")
        n = 6
    else:
        if m.has_frames:
            raise MachineError(f"jacobian --symbolic: {one_line(m.name)} has a [base] or "
                               f"[tool] frame; the symbolic Jacobian of the tool point is "
                               f"not implemented yet (it is that of frame {m.n}'s origin)")
        J = simplify_machine_jacobian(m, m.symbolic_jacobian(method=args.method,
                                                             frame=args.frame))
        temps, reduced = (), J
        title = (f"{one_line(m.name)}: geometric Jacobian, {args.method} method, "
                 f"{args.frame} frame, rows (v, ω), in q1..q{m.n}{_aliases(m)}, simplified")
        n = m.n
    if args.latex:
        print(latex_document(title, temps, reduced), end="")
        return 0
    print(f"# {title}")
    for sym, expr in temps:
        print(f"{sp.sstr(sym)} = {sp.sstr(expr)}")
    for i in range(6):
        for j in range(n):
            print(f"J[{ROWS[i]}, q{j + 1}] = {sp.sstr(reduced[i, j])}")
    return 0


#: Most lines of one ``aligned`` block of temporaries (one display each, so that a
#: long list breaks across pages).
LATEX_BLOCK = 25


def latex_document(title: str, temps, J) -> str:
    """A LaTeX document that compiles as written (``article`` and ``amsmath``): the
    common subexpressions ``temps`` (pairs of symbol and expression, in order) as
    ``aligned`` blocks, then ``J = \\begin{bmatrix}...\\end{bmatrix}``; ``title``
    (one line) as a comment and a sentence. Copy the displays between the
    ``% ---`` lines into a paper (it needs ``\\usepackage{amsmath}``).

    Examples
    --------
    >>> import sympy as sp
    >>> x0, q1 = sp.symbols("x0 q1")
    >>> text = latex_document("demo", [(x0, sp.sin(q1))], sp.Matrix([[x0, 0], [1, x0]]))
    >>> print(text[text.index("% --- from"):text.index("% --- to")])
    % --- from here ---
    \\[
    \\begin{aligned}
    x_{0} &= \\sin{\\left(q_{1} \\right)}
    \\end{aligned}
    \\]
    \\[
    J = \\begin{bmatrix}
    x_{0} & 0 \\\\
    1 & x_{0}
    \\end{bmatrix}
    \\]
    <BLANKLINE>
    """
    import sympy as sp
    comment = title                # one line (printable): a comment ends at the line's end
    body = []
    temps = list(temps)
    for start in range(0, len(temps), LATEX_BLOCK):
        lines = [f"{sp.latex(sym)} &= {sp.latex(expr)}"
                 for sym, expr in temps[start:start + LATEX_BLOCK]]
        body += ["\\[", "\\begin{aligned}", " \\\\\n".join(lines), "\\end{aligned}", "\\]"]
    rows = [" & ".join(sp.latex(J[i, j]) for j in range(J.cols)) for i in range(J.rows)]
    body += ["\\[", "J = \\begin{bmatrix}", " \\\\\n".join(rows), "\\end{bmatrix}", "\\]"]
    return "\n".join([
        f"% {comment}",
        "\\documentclass{article}",
        "\\usepackage{amsmath}",
        "\\begin{document}",
        "\\noindent " + _latex_text(title) + ".",
        "% --- from here ---",
        *body,
        "% --- to here ---",
        "\\end{document}",
        ""])


def _latex_text(text: str) -> str:
    """``text`` as LaTeX text that compiles with any engine: ASCII, its special
    characters escaped; ω and · in math; any other character as ``?`` (the comment
    line above the document keeps the title as it is)."""
    special = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&",
               "#": r"\#", "%": r"\%", "_": r"\_", "^": r"\^{}", "~": r"\~{}",
               "<": r"\textless{}", ">": r"\textgreater{}", "ω": r"$\omega$",
               "·": r"$\cdot$"}
    return "".join(special.get(ch, ch if ch.isascii() and ch.isprintable() else "?")
                   for ch in text)
