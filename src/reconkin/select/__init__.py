"""Choosing the structure for a task: evaluate structures of the CNC-R GKM on a path, rank them.

The CNC-R GKM (Filiposka, Djuric, ElMaraghy 2014, Tables 1 and 2) holds 3,072
structures, and its stated purpose is a design tool for the optimal selection of the
kinematic structure. Given the fixed geometry of the modules (a geometry file,
:mod:`reconkin.gkm.geometry_file`) and a task (a path of poses), this package answers
which structures can do the task, and how well:

* :func:`evaluate` (:mod:`.evaluation`) follows the path with one concrete machine and
  measures the result (:class:`Evaluation`): reach within the joint limits, condition
  number, σ_min and manipulability along the path, joint travel, the use of each
  joint's range, the machine's size, jumps between branches, the path's events;
* :func:`rank` (:mod:`.ranking`) does that for many structure codes under one
  geometry in this process and orders them (:func:`order`): feasible structures
  first, then by the criteria chosen (``rank_by``, :mod:`.criteria`; by default
  reach, worst condition, travel, jumps), ties sharing a rank; the Pareto front over
  the chosen criteria (by default reach fraction, worst condition, joint travel) is
  marked (:func:`pareto_front`);
* :func:`sweep` (:mod:`.sweep`) runs the same evaluations on worker processes or Dask,
  resumably, into a results database (:mod:`.store`); :func:`plot_ranking`
  (:mod:`.plots`) draws them.

A structure is **feasible** for a path when it reaches every pose within its joint
limits and without a jump. Every pose counted as reached is checked again, apart
from the solver, by the forward kinematics of the joint values found.

Examples
--------
>>> from reconkin.select import sort_key
>>> best = {"code": "A", "feasible": True, "reach_fraction": 1.0, "worst_condition": 3.0,
...         "travel": 1.0, "jumps": []}
>>> sorted([dict(best, code="B", feasible=False), best], key=sort_key)[0]["code"]
'A'
"""

from .evaluation import VERIFY_ANGLE, VERIFY_RTOL, Evaluation, evaluate
from .plots import plot_ranking
from .criteria import CRITERIA, DEFAULT_RANK_BY, RANK_RTOL
from .ranking import compare, order, pareto_front, rank, sort_key
from .sweep import SweepInterrupted, SweepResult, sweep

__all__ = ["Evaluation", "evaluate", "rank", "sort_key", "compare", "order",
           "pareto_front", "CRITERIA", "DEFAULT_RANK_BY", "RANK_RTOL", "sweep",
           "SweepResult", "SweepInterrupted", "plot_ranking", "VERIFY_RTOL",
           "VERIFY_ANGLE"]
