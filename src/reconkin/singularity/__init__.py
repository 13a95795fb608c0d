"""Singularity analysis: symbolic singular conditions, numeric measures, maps.

- :mod:`~reconkin.singularity.conditions`: :func:`singular_conditions`, det J factored
  into classified conditions (the step the paper names as next), numeric or symbolic
  geometry; its steps live in :mod:`~reconkin.singularity.determinants` (the
  determinant strategies), :mod:`~reconkin.singularity.factoring` (factors in
  trigonometric form), :mod:`~reconkin.singularity.checks` (numeric checks),
  :mod:`~reconkin.singularity.roots` (real poses on a condition),
  :mod:`~reconkin.singularity.signs` (factors that never vanish),
  :mod:`~reconkin.singularity.classification` (wrist, elbow, shoulder, ...),
  :mod:`~reconkin.singularity.values` (table values, numeric instances) and
  :mod:`~reconkin.singularity.report` (the report types);
- :mod:`~reconkin.singularity.polys`: the Jacobian as polynomials in sines and cosines;
- :mod:`~reconkin.singularity.measures`: manipulability, condition number, σ_min;
- :mod:`~reconkin.singularity.maps`: a measure over a grid of two joints;
- :mod:`~reconkin.singularity.plots`: its image, with the singular curves.
"""

from .conditions import singular_conditions
from .determinants import has_spherical_wrist
from .maps import SingularityMap, map_curves, singularity_map, write_csv
from .measures import (MEASURES, characteristic_length, condition_number, manipulability,
                       measure, scaled_jacobian, sigma_min, singular_values)
from .plots import plot_map
from .report import (CLASSES, METHODS, CheckError, Condition, NonvanishingFactor,
                     SingularityReport)
from .values import table_values

__all__ = ["singular_conditions", "Condition", "NonvanishingFactor", "SingularityReport",
           "CheckError", "table_values", "has_spherical_wrist", "METHODS", "CLASSES",
           "manipulability", "condition_number", "sigma_min", "singular_values",
           "scaled_jacobian", "characteristic_length", "measure", "MEASURES",
           "SingularityMap", "singularity_map", "map_curves", "plot_map", "write_csv"]
