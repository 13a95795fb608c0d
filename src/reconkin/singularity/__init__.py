"""Singularity analysis: symbolic singular conditions, numeric measures, maps.

- :mod:`~reconkin.singularity.conditions`: det J factored into classified conditions
  (the step the paper names as next), numeric or symbolic geometry;
- :mod:`~reconkin.singularity.polys`: the Jacobian as polynomials in sines and cosines;
- :mod:`~reconkin.singularity.measures`: manipulability, condition number, σ_min;
- :mod:`~reconkin.singularity.maps`: a measure over a grid of two joints, and its plot.
"""

from .conditions import (CLASSES, METHODS, CheckError, Condition, SingularityReport,
                         conditions, has_spherical_wrist, table_values)

__all__ = ["conditions", "Condition", "SingularityReport", "CheckError", "table_values",
           "has_spherical_wrist", "METHODS", "CLASSES"]
