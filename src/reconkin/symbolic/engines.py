"""Symbolic engines: SymPy always, SymEngine (a C++ engine) when it is installed.

An :class:`Engine` gives the few operations the GKM derivation needs — symbols,
``sin``/``cos``, exact replacement, common-subexpression elimination — so the same
derivation code (:mod:`reconkin.gkm`) runs on either engine and the complexity
analysis (:mod:`reconkin.symbolic.complexity`) can compare them. SymEngine is imported only
when asked for.

Examples
--------
>>> eng = get_engine("sympy")
>>> x = eng.symbol("x")
>>> eng.name, eng.cos(x) + 1
('sympy', cos(x) + 1)
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from ..errors import MachineError
from ..options import ENGINES, check_engine

__all__ = ["Engine", "ENGINES", "get_engine", "available_engines"]


@dataclass(frozen=True)
class Engine:
    """One symbolic engine's primitives.

    Attributes
    ----------
    name : str
        ``"sympy"`` or ``"symengine"``.
    module : module
        The engine's Python module.
    """

    name: str
    module: Any

    def symbol(self, name: str) -> Any:
        """A real symbol (SymPy: ``real=True``; SymEngine symbols carry no assumptions)."""
        if self.name == "sympy":
            return self.module.Symbol(name, real=True)
        return self.module.Symbol(name)

    @property
    def sin(self) -> Callable:
        """The engine's sine."""
        return self.module.sin

    @property
    def cos(self) -> Callable:
        """The engine's cosine."""
        return self.module.cos

    def number(self, value: int) -> Any:
        """An exact integer of the engine."""
        return self.module.Integer(value)

    def replace(self, exprs: Sequence[Any], mapping: dict) -> list:
        """Exact structural replacement (``xreplace``) in every expression.

        The expressions as derived share subtrees; with SymPy each distinct subtree is
        replaced once for all the expressions (``xreplace`` alone visits every
        occurrence, several times the work), with the same result.

        Examples
        --------
        >>> import sympy as sp
        >>> x, y = sp.symbols("x y")
        >>> shared = sp.cos(x + y) ** 2
        >>> get_engine("sympy").replace([shared + 1, shared * x], {x + y: x})
        [cos(x)**2 + 1, x*cos(x)**2]
        """
        if self.name != "sympy":
            return [e.xreplace(mapping) if hasattr(e, "xreplace") else e for e in exprs]
        memo: dict = {}

        def walk(e):
            if e in mapping:
                return mapping[e]
            done = memo.get(e)
            if done is None:
                args = e.args
                if args:
                    new = tuple(walk(a) for a in args)
                    done = e.func(*new) if any(a is not b for a, b in zip(new, args)) else e
                else:
                    done = e
                memo[e] = done
            return done
        return [walk(e) if hasattr(e, "xreplace") else e for e in exprs]

    def cse(self, exprs: Sequence[Any], start: int = 0) -> tuple[list[tuple[Any, Any]], list]:
        """Common subexpressions: ``(temporaries, reduced)``, temporaries in order,
        named ``x{start}``, ``x{start + 1}``, ... (``start`` continues a program
        whose temporaries ``x0 .. x{start − 1}`` the expressions may use).

        Examples
        --------
        >>> import sympy as sp
        >>> x0, y = sp.symbols("x0 y")
        >>> get_engine("sympy").cse([sp.sin(x0 + y) + (x0 + y) ** 2], start=1)
        ([(x1, x0 + y)], [x1**2 + sin(x1)])
        """
        if self.name == "sympy":
            symbols = self.module.numbered_symbols("x", start=start)
            pairs, reduced = self.module.cse(list(exprs), symbols=symbols)
            return list(pairs), list(reduced)
        pairs, reduced = self.module.cse(list(exprs))      # names that the input lacks
        names = {sym: self.symbol(f"x{start + k}") for k, (sym, _) in enumerate(pairs)}
        pairs = [(names[sym], expr.xreplace(names)) for sym, expr in pairs]
        return pairs, [e.xreplace(names) for e in reduced]

    def to_sympy(self, expr: Any):
        """The expression as a SymPy expression."""
        import sympy
        return expr if self.name == "sympy" else sympy.sympify(expr)


def available_engines() -> list[str]:
    """Names of the engines that can be imported here."""
    out = []
    for name in ENGINES:
        try:
            importlib.import_module(name)
        except ImportError:
            continue
        out.append(name)
    return out


def _not_installed(name: str) -> MachineError:
    return MachineError(f"engine {name!r} is not installed (pip install {name})")


def check_installed(name: str) -> None:
    """Check that the engine ``name`` is known and installed, without importing it.

    Raises
    ------
    MachineError
        As :func:`get_engine`.

    Examples
    --------
    >>> check_installed("sympy")
    >>> check_installed("maple")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: unknown engine 'maple': expected one of sympy, symengine
    """
    import importlib.util
    check_engine(name)
    if importlib.util.find_spec(name) is None:
        raise _not_installed(name)


def get_engine(name: str) -> Engine:
    """The engine called ``name``.

    Raises
    ------
    MachineError
        Unknown engine, or one that is not installed (one line naming it).
    """
    check_engine(name)
    try:
        module = importlib.import_module(name)
    except ImportError:
        raise _not_installed(name) from None
    return Engine(name, module)
