"""reconkin: kinematics of reconfigurable machines.

Industrial robots and CNC machine tools described by standard Denavit–Hartenberg
tables, after Filiposka, Djuric, ElMaraghy, "Complexity analysis for calculating the
Jacobian matrix of 6DOF reconfigurable machines", Procedia CIRP 17 (2014).

Examples
--------
>>> import reconkin
>>> m = reconkin.load("pa10-6c")
>>> J = m.jacobian([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
>>> J.shape
(6, 6)
"""

import importlib as _importlib

from .errors import MachineError
from .io import builtin_names, dumps, load, loads, save
from .model import Joint, Machine

__all__ = ["MachineError", "Joint", "Machine", "load", "loads", "save", "dumps",
           "builtin_names"]
__version__ = "0.1.0"

#: Submodules reachable as attributes (``reconkin.gkm``), imported on first use so
#: that ``import reconkin`` stays light (SymPy is imported only by what needs it).
SUBMODULES = ("catalogue", "cli", "codegen", "complexity", "engines", "errors", "files",
              "gkm", "io", "jacobian", "kernels", "model", "progress", "simplify",
              "singularity", "transforms")


def __getattr__(name: str):
    if name in SUBMODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(SUBMODULES))
