"""The CNC-R Global Kinematic Model (GKM): one symbolic family of 6-joint machines.

Filiposka, Djuric, ElMaraghy 2014, Tables 1 and 2 and Fig. 2. Joints 1–3 are
rotational or translational (the paper's ``R_i``, ``T_i``, eq. 3, with
``R_i + T_i = 1``); joints 4–6 are rotational. Every twist is written through its
control values ``K_si = sin α_i``, ``K_ci = cos α_i`` (eq. 4, 5), restricted by
Table 1 to

====  =====================  ==========================================
joint  α_i (degrees)          (K_s, K_c)
====  =====================  ==========================================
1      ±90                    (±1, 0)
2, 3   0, 90, −90, 180        (0, 1), (1, 0), (−1, 0), (0, −1)
4, 5   ±90                    (±1, 0)
6      0, ±90                 (0, 1), (±1, 0)
====  =====================  ==========================================

(+180° and −180° are one rotation, written 180). That gives
``2³ · 2 · 4 · 4 · 2 · 2 · 3 = 3072`` structures, each a :class:`Configuration`.
The geometry of a structure (θ_DHi, d_DHi, a_i of every row) is a
:class:`Geometry`; :func:`specialise` joins the two into a concrete
:class:`~reconkin.Machine`, and :func:`configuration_of` /
:func:`geometry_of` take a machine apart again.

Examples
--------
>>> import reconkin
>>> from reconkin import gkm
>>> c = gkm.configuration_of(reconkin.load("pa10-6c"))
>>> c.code
'R-90.R0.R90.R-90.R90.R0'
>>> gkm.configuration_of(reconkin.load("cnc-fig1b")).code
'T90.T90.T0.R-90.R90.R0'
>>> len(gkm.configurations()) == gkm.N_CONFIGURATIONS == 3072
True
"""


from .configurations import (N_CONFIGURATIONS, N_JOINTS, TWIST_CHOICES, TYPE_CHOICES,
                             Configuration, Geometry, configuration_of, configurations,
                             control_values, geometry_of, specialise)
from .geometry_file import (GKMGeometry, builtin_geometries, builtin_geometry_path,
                            concrete_machine, dumps_geometry, load_geometry,
                            loads_geometry, save_geometry)
from .unified import (METHOD_FRAME, GKMSymbols, derive, gkm_identities, gkm_symbols,
                      raw_link_parameters, sampler, specialised_jacobian, substitution,
                      unified_form, unified_jacobian, unified_rotation)

__all__ = [
    "Configuration", "Geometry", "TWIST_CHOICES", "TYPE_CHOICES", "N_JOINTS",
    "N_CONFIGURATIONS", "configurations", "configuration_of", "geometry_of", "specialise",
    "control_values", "GKMSymbols", "gkm_symbols", "raw_link_parameters", "derive",
    "sampler", "substitution", "unified_form", "unified_jacobian", "unified_rotation",
    "specialised_jacobian", "METHOD_FRAME", "gkm_identities",
    "GKMGeometry", "load_geometry", "loads_geometry", "save_geometry", "dumps_geometry",
    "concrete_machine", "builtin_geometries", "builtin_geometry_path",
]
