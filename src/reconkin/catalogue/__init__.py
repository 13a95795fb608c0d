"""The configuration catalogue: every structure of the CNC-R GKM analysed once, stored.

See :mod:`.structures` (enumeration, codes, geometry template), :mod:`.analysis`
(one structure), :mod:`.store` (the SQLite file) and :mod:`.sweep` (the build).
"""

from .analysis import analyse, generic_rank, jacobians
from .structures import (DEFAULT_TEMPLATE, FAMILIES, TEMPLATES, Chain, GeometryTemplate,
                         count, family_of, match_types, parse_code, structure_machine,
                         structures, template_links)

__all__ = ["structures", "parse_code", "count", "family_of", "match_types", "Chain",
           "GeometryTemplate", "TEMPLATES", "DEFAULT_TEMPLATE", "FAMILIES", "template_links",
           "structure_machine", "analyse", "generic_rank", "jacobians"]
