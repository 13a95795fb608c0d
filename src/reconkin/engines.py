"""Symbolic engines: SymPy always, SymEngine (a C++ engine) when it is installed.

An :class:`Engine` gives the few operations the GKM derivation needs — symbols,
``sin``/``cos``, exact replacement, common-subexpression elimination — so the same
derivation code (:mod:`reconkin.gkm`) runs on either engine and the complexity
analysis (:mod:`reconkin.complexity`) can compare them. SymEngine is imported only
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

from .errors import MachineError
from .options import ENGINES, check_engine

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
        """Exact structural replacement (``xreplace``) in every expression."""
        return [e.xreplace(mapping) if hasattr(e, "xreplace") else e for e in exprs]

    def cse(self, exprs: Sequence[Any]) -> tuple[list[tuple[Any, Any]], list]:
        """Common subexpressions: ``(temporaries, reduced)``, temporaries in order."""
        pairs, reduced = self.module.cse(list(exprs))
        return list(pairs), list(reduced)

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
        raise MachineError(f"engine {name!r} is not installed (pip install {name})") from None
    return Engine(name, module)
