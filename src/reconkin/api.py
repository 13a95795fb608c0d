"""The methods of :class:`reconkin.Machine` as functions of a machine.

``api.jacobian(m, q)`` is ``m.jacobian(q)``: each name here is the method itself
(documented on :class:`~reconkin.machine.Machine`), for code that passes the
algorithm around as a function.

Examples
--------
>>> import reconkin
>>> from reconkin import api
>>> m = reconkin.load("pa10-6c")
>>> bool((api.jacobian(m, [0.1] * 6) == m.jacobian([0.1] * 6)).all())
True
"""

from __future__ import annotations

from .machine import METHOD_NAMES, Machine

__all__ = list(METHOD_NAMES) + ["METHOD_NAMES"]

fkine = Machine.fkine
fkine_all = Machine.fkine_all
fkine_batch = Machine.fkine_batch
jacobian = Machine.jacobian
jacobian_batch = Machine.jacobian_batch
manipulability = Machine.manipulability
condition_number = Machine.condition_number
sigma_min = Machine.sigma_min
singular_values = Machine.singular_values
symbolic_fkine = Machine.symbolic_fkine
symbolic_jacobian = Machine.symbolic_jacobian
ikine = Machine.ikine
ikine_batch = Machine.ikine_batch
ikine_all = Machine.ikine_all
ikine_all_batch = Machine.ikine_all_batch
plot = Machine.plot
to_convention = Machine.to_convention
to_urdf = Machine.to_urdf
to_rtb = Machine.to_rtb
to_pinocchio = Machine.to_pinocchio
