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

:class:`Machine` is a machine's data (a frozen value) with the algorithms as its
methods (``fkine``, ``jacobian``, ``manipulability``, ...); what they make from it
and keep is its compiled state, :func:`compiled`. One pose's numbers (load, ``fkine``, ``jacobian``, the measures)
never import SymPy; symbolic results and generated batch kernels do.
"""

import importlib as _importlib

from .compiled_state import compiled
from .errors import BuildError, InternalError, MachineError
from .io import builtin_names, dumps, load, loads, save
from .machine import Machine
from .model import Joint
from .version import __version__

__all__ = ["__version__", "MachineError", "BuildError", "InternalError", "Joint", "Machine",
           "compiled", "load", "loads", "save", "dumps", "builtin_names", "from_urdf",
           "loads_urdf", "to_urdf", "from_rtb"]

#: Submodules reachable as attributes (``reconkin.gkm``), imported on first use so
#: that ``import reconkin`` stays light (SymPy is imported only by what needs it).
SUBMODULES = ("algebra", "api", "catalogue", "cli", "codegen", "compiled_state",
              "convention", "errors", "frames", "gkm", "ik", "interop", "io",
              "jacobian", "joint_types", "kernel_types", "kernels", "kinematics",
              "machine", "model", "native", "options", "path", "pictures", "poses",
              "reference", "select", "singularity", "support", "symbolic", "tasks",
              "toolpoint", "transforms", "values", "version")


#: Functions of :mod:`reconkin.interop` reachable here, imported on first use.
INTEROP = ("from_urdf", "loads_urdf", "to_urdf", "from_rtb")


def __getattr__(name: str):
    if name in SUBMODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    if name in INTEROP:
        return getattr(_importlib.import_module(f"{__name__}.interop"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(SUBMODULES) | set(INTEROP))
