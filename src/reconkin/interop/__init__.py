"""Interchange with other tools: URDF files, the Robotics Toolbox for Python, Pinocchio.

* :func:`to_urdf` / :func:`from_urdf` (:mod:`reconkin.interop.urdf`, the standard
  library only): a machine as a URDF robot in SI units, and back; the DH table of a
  URDF serial chain is recovered with base and tool frames, nearly exact angles made
  exact (``angle_tol``), and its residual against the file's own forward kinematics
  reported (refused above ``residual_tol``).
* :func:`to_rtb` / :func:`from_rtb` (:mod:`reconkin.interop.rtb`, :mod:`~reconkin.interop.rtb_read`, the ``rtb`` extra):
  a ``DHRobot`` of the Robotics Toolbox (standard or modified DH classes), and back.
* :func:`to_pinocchio` (:mod:`reconkin.interop.pinocchio`, the ``pinocchio`` extra):
  a Pinocchio model and the frame id of the tool.

``to_urdf``, ``to_rtb`` and ``to_pinocchio`` are also methods of
:class:`~reconkin.Machine`. A peer library that is not installed gives a
one-line :class:`~reconkin.errors.MachineError` naming the extra to install.

Examples
--------
>>> import numpy as np, reconkin
>>> m = reconkin.load("puma560")
>>> back = reconkin.loads_urdf(m.to_urdf(), length_unit="mm")
>>> q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
>>> bool(np.allclose(back.fkine(q), m.fkine(q), atol=1e-9))
True
"""

from __future__ import annotations

from .urdf import from_urdf, loads_urdf, to_urdf, urdf_scale

__all__ = ["to_urdf", "from_urdf", "loads_urdf", "urdf_scale", "to_rtb", "from_rtb",
           "to_pinocchio"]


def to_rtb(machine, *args, **kwargs):
    """See :func:`reconkin.interop.rtb.to_rtb`."""
    from .rtb import to_rtb as convert
    return convert(machine, *args, **kwargs)


def from_rtb(robot, *args, **kwargs):
    """See :func:`reconkin.interop.rtb_read.from_rtb`."""
    from .rtb_read import from_rtb as convert
    return convert(robot, *args, **kwargs)


def to_pinocchio(machine, *args, **kwargs):
    """See :func:`reconkin.interop.pinocchio.to_pinocchio`."""
    from .pinocchio import to_pinocchio as convert
    return convert(machine, *args, **kwargs)
