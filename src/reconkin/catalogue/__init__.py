"""The configuration catalogue: every structure of the CNC-R GKM analysed once, stored.

See :mod:`.structures` (enumeration, codes, geometry template), :mod:`.analysis`
(one structure), :mod:`.store` (the SQLite file; its :mod:`.schema`, the
:mod:`.integrity` checks of a file, the :mod:`.rows`), :mod:`.worker` (time-limited
worker processes) and :mod:`.sweep` (the build, on the local :mod:`.pool` or a Dask
:mod:`.cluster`); docs/catalogue.md.

Examples
--------
>>> from reconkin.catalogue import count, parse_code, structures
>>> count(), parse_code("T90.T90.T0.R-90.R90.R0").types
(3072, 'TTTRRR')
"""

from .analysis import analyse, generic_rank, jacobians, singular_conditions
from .store import Catalogue, shipped_path
from .structures import (DEFAULT_TEMPLATE, FAMILIES, TEMPLATES, Chain,
                         GeometryTemplate, count, family_of, match_types, parse_code,
                         structure_machine, structures, template_links)
from .sweep import BuildInterrupted, BuildSummary, build

__all__ = ["structures", "parse_code", "count", "family_of", "match_types", "Chain",
           "GeometryTemplate", "TEMPLATES", "DEFAULT_TEMPLATE", "FAMILIES", "template_links",
           "structure_machine", "analyse", "generic_rank", "jacobians",
           "singular_conditions", "Catalogue", "build", "BuildSummary", "BuildInterrupted",
           "shipped_path"]
