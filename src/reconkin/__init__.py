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

from .errors import MachineError
from .io import builtin_names, dumps, load, loads, save
from .model import Joint, Machine

__all__ = ["MachineError", "Joint", "Machine", "load", "loads", "save", "dumps",
           "builtin_names"]
__version__ = "0.1.0"
