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

from __future__ import annotations

import importlib as _importlib

from .measures import (MEASURES, characteristic_length, condition_number,
                       manipulability, measure, scaled_jacobian, sigma_min,
                       singular_values)

#: The names of the symbolic part, each imported from its module on first use, so that
#: the numeric measures (imported above) never import SymPy.
_LAZY = {
    "singular_conditions": "conditions", "has_spherical_wrist": "determinants",
    "SingularityMap": "maps", "map_curves": "maps", "singularity_map": "maps",
    "write_csv": "maps", "plot_map": "plots", "CLASSES": "report", "METHODS": "report",
    "CheckError": "report", "Condition": "report", "NonvanishingFactor": "report",
    "SingularityReport": "report", "table_values": "values",
}

__all__ = ["singular_conditions", "Condition", "NonvanishingFactor", "SingularityReport",
           "CheckError", "table_values", "has_spherical_wrist", "METHODS", "CLASSES",
           "manipulability", "condition_number", "sigma_min", "singular_values",
           "scaled_jacobian", "characteristic_length", "measure", "MEASURES",
           "SingularityMap", "singularity_map", "map_curves", "plot_map", "write_csv"]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(_importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
