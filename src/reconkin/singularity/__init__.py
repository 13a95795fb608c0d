"""Singularity analysis: symbolic singular conditions, numeric measures, maps.

- :mod:`~reconkin.singularity.conditions`: det J factored into classified conditions
  (the step the paper names as next), numeric or symbolic geometry;
- :mod:`~reconkin.singularity.polys`: the Jacobian as polynomials in sines and cosines;
- :mod:`~reconkin.singularity.measures`: manipulability, condition number, σ_min;
- :mod:`~reconkin.singularity.maps`: a measure over a grid of two joints, and its plot.
"""

from .conditions import (CLASSES, METHODS, CheckError, Condition, SingularityReport,
                         conditions, has_spherical_wrist, table_values)
from .maps import SingularityMap, map_curves, plot_map, singularity_map, write_csv
from .measures import (MEASURES, characteristic_length, condition_number, manipulability,
                       measure, scaled_jacobian, sigma_min, singular_values)

__all__ = ["conditions", "Condition", "SingularityReport", "CheckError", "table_values",
           "has_spherical_wrist", "METHODS", "CLASSES",
           "manipulability", "condition_number", "sigma_min", "singular_values",
           "scaled_jacobian", "characteristic_length", "measure", "MEASURES",
           "SingularityMap", "singularity_map", "map_curves", "plot_map", "write_csv"]
