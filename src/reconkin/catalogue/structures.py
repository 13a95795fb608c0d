"""The structures a catalogue covers, their codes, filters, and the geometry template.

Two families of structures are enumerated here:

- the **CNC-R GKM** (Filiposka, Djuric, ElMaraghy 2014, Tables 1–2): its configurations
  are those of :func:`reconkin.gkm.configurations` (one source of truth),
  ``2³ · 2 · 4 · 4 · 2 · 2 · 3 = 3072`` of them;
- **general n-joint chains**, n = 1..6: every joint R or T, every twist in
  {0°, 90°, −90°, 180°} (±180° is one rotation, written 180), ``8ⁿ`` structures.

A structure's **code** names, per joint, its type letter and its twist in degrees, joined
by dots: ``R-90.R0.R90.R-90.R90.R0`` is the PA10-6C, ``T90.T90.T0.R-90.R90.R0`` the CNC
machine of Fig. 1b.

The **geometry template** (:class:`GeometryTemplate`) says which DH values of a structure
stay symbols in the analysis: every θ_DH, d and a of Table 1 is a symbol, except the wrist
lengths that make axes 4–6 meet (``a4 = a5 = d5 = 0``, as in both of the paper's
machines).

The paper's totals — ``48·47^(n−1)`` structures for the n-DOF GKM (11,008,560,336 for
n = 6) and 446,071,500 for the CNC-R GKM — follow from a counting rule the paper does not
state; neither is reproduced or re-derived here (see docs/catalogue.md).

Examples
--------
>>> from reconkin.catalogue import structures
>>> sum(1 for _ in structures())
3072
>>> sum(1 for _ in structures(types="T??", family="cnc"))
384
>>> next(iter(structures(n=2))).code
'R0.R0'
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Iterator, Sequence, Union

from .. import gkm
from ..errors import MachineError
from ..joint_types import joint_type, link_parameters
from ..machine import Machine
from ..model import Joint

if TYPE_CHECKING:  # pragma: no cover
    import sympy

__all__ = [
    "Chain", "Structure", "GeometryTemplate", "TEMPLATES", "DEFAULT_TEMPLATE",
    "CHAIN_TWISTS", "MAX_CHAIN_JOINTS", "FAMILIES", "structures", "parse_code",
    "family_of", "match_types", "count", "template_links", "template_symbols",
    "structure_machine",
]

#: Twists (degrees) of a general chain joint, in enumeration order (as in gkm).
CHAIN_TWISTS: tuple[int, ...] = (0, 90, -90, 180)
#: Longest general chain that :func:`structures` enumerates.
MAX_CHAIN_JOINTS = 6
#: The two branches of the paper's Fig. 2.
FAMILIES = ("robot", "cnc")

_PART = re.compile(r"^([RT])([+-]?\d+)$")


@dataclass(frozen=True)
class Chain:
    """A general serial chain: per joint a type (R/T) and a twist in {0, ±90, 180}°.

    Parameters
    ----------
    types : str
        One letter ``"R"``/``"T"`` per joint, 1 to :data:`MAX_CHAIN_JOINTS` joints.
    twists : tuple of int
        Twist of each joint in degrees; −180 is stored as 180.

    Examples
    --------
    >>> Chain("RT", (90, -180)).code
    'R90.T180'
    """

    types: str
    twists: tuple[int, ...]

    def __post_init__(self) -> None:
        twists = tuple(self.twists)
        if not isinstance(self.types, str) or not 1 <= len(self.types) <= MAX_CHAIN_JOINTS:
            raise MachineError(f"a chain has 1 to {MAX_CHAIN_JOINTS} joints, got types "
                               f"{self.types!r}")
        if len(twists) != len(self.types):
            raise MachineError(f"chain {self.types!r}: {len(self.types)} types but "
                               f"{len(twists)} twists")
        norm = []
        for i, (kind, twist) in enumerate(zip(self.types, twists), start=1):
            if kind not in "RT":
                raise MachineError(f"joint {i}: type must be 'R' or 'T', got {kind!r}")
            t = 180 if twist == -180 else twist
            if isinstance(t, bool) or t not in CHAIN_TWISTS:
                raise MachineError(f"joint {i}: twist {twist!r}° must be 0, 90, -90 or 180")
            norm.append(int(t))
        object.__setattr__(self, "twists", tuple(norm))

    @classmethod
    def from_code(cls, code: str) -> "Chain":
        """Parse a code such as ``"R90.T0"``."""
        types, twists = _split_code(code)
        return cls(types, twists)

    @property
    def code(self) -> str:
        """Type letter and twist in degrees per joint, joined by dots."""
        return ".".join(f"{k}{t}" for k, t in zip(self.types, self.twists))

    def __str__(self) -> str:
        return self.code


#: A structure of either kind: a CNC-R GKM configuration or a general chain.
Structure = Union[gkm.Configuration, Chain]


def _split_code(code: str) -> tuple[str, tuple[int, ...]]:
    parts = str(code).split(".")
    types, twists = [], []
    for k, part in enumerate(parts, start=1):
        m = _PART.match(part)
        if m is None:
            raise MachineError(f"structure code {code!r}: part {k} {part!r} is not a type "
                               f"letter R/T followed by a twist in degrees (like 'R-90')")
        types.append(m.group(1))
        twists.append(int(m.group(2)))
    return "".join(types), tuple(twists)


def parse_code(code: str, model: str = "cnc-r") -> Structure:
    """The structure of a code.

    Parameters
    ----------
    code : str
        Per joint a type letter and a twist in degrees, joined by dots.
    model : {"cnc-r", "chain"}
        ``"cnc-r"``: a configuration of the CNC-R GKM (Table 1 is enforced);
        ``"chain"``: a general chain.

    Raises
    ------
    MachineError
        Malformed code, or a joint outside the model.

    Examples
    --------
    >>> parse_code("R-90.R0.R90.R-90.R90.R0").types
    'RRRRRR'
    >>> parse_code("R0.T-90", model="chain").twists
    (0, -90)
    """
    if model == "cnc-r":
        return gkm.Configuration.from_code(code)
    if model == "chain":
        return Chain.from_code(code)
    raise MachineError(f"unknown model {model!r}: expected 'cnc-r' or 'chain'")


def family_of(structure: Structure) -> str | None:
    """The branch of the paper's Fig. 2 a CNC-R GKM structure belongs to.

    The paper's text names the branches but does not define them by parameters; this
    reads Fig. 2 this way: the **CNC family** branch has joints 1–3
    translational (the CNC machine of Fig. 1b), the **robot family** branch is every
    other structure (a rotational joint among joints 1–3, as the PA10-6C). General
    chains belong to neither (None).

    Examples
    --------
    >>> family_of(parse_code("T90.T90.T0.R-90.R90.R0")), family_of(parse_code("T90.R0.T0.R90.R90.R0"))
    ('cnc', 'robot')
    """
    if not isinstance(structure, gkm.Configuration):
        return None
    return "cnc" if structure.types[:3] == "TTT" else "robot"


def match_types(types: str, pattern: str) -> bool:
    """Whether joint types ``types`` match ``pattern``.

    ``pattern`` is R, T or ``?`` (either) per joint; it may be shorter than ``types``
    and then constrains the first joints only (``"T"`` = translational first joint,
    ``"RRT"`` = joints 1–3 of a CNC-R GKM structure).

    Examples
    --------
    >>> match_types("TRTRRR", "T?T"), match_types("TRTRRR", "R")
    (True, False)
    """
    if len(pattern) > len(types):
        return False
    return all(p == "?" or p == t for p, t in zip(pattern, types))


def _check_pattern(pattern: str, n: int) -> str:
    if not pattern or any(c not in "RT?" for c in pattern) or len(pattern) > n:
        raise MachineError(f"--types {pattern!r}: expected up to {n} letters R, T or ? "
                           f"(either), e.g. 'RRT' or 'T??'")
    return pattern


def structures(types: str | Sequence[str] | None = None, family: str | None = None,
               n: int | None = None) -> Iterator[Structure]:
    """Every distinct structure of the CNC-R GKM (or of a general n-joint chain).

    Parameters
    ----------
    types : str or sequence of str, optional
        Keep structures whose joint types match one of these patterns
        (:func:`match_types`: R, T or ``?`` per joint, a prefix of the joints).
    family : {"robot", "cnc"}, optional
        Keep one branch of Fig. 2 (:func:`family_of`); CNC-R GKM only.
    n : int, optional
        If given (1..6), enumerate the general n-joint chains (R or T, twist in
        {0, ±90, 180}° per joint: ``8ⁿ`` structures) instead of the CNC-R GKM.

    Yields
    ------
    gkm.Configuration or Chain
        In a fixed order: that of :func:`reconkin.gkm.configurations` for the GKM;
        joint types slowest (R before T), then twists in :data:`CHAIN_TWISTS` order.

    Examples
    --------
    >>> [s.code for s in structures(n=1)]
    ['R0', 'R90', 'R-90', 'R180', 'T0', 'T90', 'T-90', 'T180']
    >>> sum(1 for _ in structures(family="robot"))
    2688
    """
    patterns = [types] if isinstance(types, str) else list(types or [])
    if family is not None and family not in FAMILIES:
        raise MachineError(f"unknown family {family!r}: expected 'robot' or 'cnc'")
    if n is None:
        for p in patterns:
            _check_pattern(p, gkm.N_JOINTS)
        source: Iterable[Structure] = gkm.configurations()
    else:
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CHAIN_JOINTS:
            raise MachineError(f"a general chain has 1 to {MAX_CHAIN_JOINTS} joints, got {n!r}")
        if family is not None:
            raise MachineError("family (robot/cnc) is defined for the CNC-R GKM only, not "
                               "for general chains")
        for p in patterns:
            _check_pattern(p, n)
        source = _chains(n)
    for s in source:
        if patterns and not any(match_types(s.types, p) for p in patterns):
            continue
        if family is not None and family_of(s) != family:
            continue
        yield s


def _chains(n: int) -> Iterator[Chain]:
    for kinds in itertools.product("RT", repeat=n):
        for twists in itertools.product(CHAIN_TWISTS, repeat=n):
            yield Chain("".join(kinds), twists)


def count(n: int | None = None) -> int:
    """How many structures :func:`structures` yields without filters.

    ``n=None``: the CNC-R GKM, ``2³ · 2·4·4·2·2·3 = 3072``; otherwise ``(2·4)ⁿ``.

    Examples
    --------
    >>> count(), [count(k) for k in range(1, 7)]
    (3072, [8, 64, 512, 4096, 32768, 262144])
    """
    if n is None:
        return gkm.N_CONFIGURATIONS
    return (2 * len(CHAIN_TWISTS)) ** n


# --- geometry template -------------------------------------------------------------

@dataclass(frozen=True)
class GeometryTemplate:
    """Which DH values of a structure are symbols in the analysis (Table 1).

    Every value of Table 1 that is not a joint variable is a real symbol named as in
    :func:`reconkin.transforms.geometry_symbols`: ``theta{i}`` (θ_DHi of a T joint: its
    fixed angle), ``d{i}`` (d_DHi of an R joint: its fixed offset), ``a{i}``; except
    those listed in ``zero``, which are 0. The twists are the structure's, exact.

    Parameters
    ----------
    zero : tuple of str
        Names of the values that are 0. The default ``("a4", "a5", "d5")`` makes axes
        4–6 meet in one point (a spherical wrist), as in both of the paper's machines.
    theta_offsets : bool
        Whether an R joint carries a symbolic offset ``theta{i}`` added to its variable
        (θ = q + θ_DH). Default False (θ = q, the form of Table 1 rows 1–3): an offset
        only shifts the variable, ``J(q; θ) = J(q + θ; 0)``, so it changes neither the
        generic rank nor the singular set, up to that shift.
    d_offsets : bool
        Whether a T joint carries a symbolic offset ``d{i}`` added to its variable
        (d = q + d_DH). Default False (d = q, Table 1's ``T_i d_i``); for the
        Jacobian an offset is again only a shift of the variable.

    Examples
    --------
    >>> t = GeometryTemplate()
    >>> t.name, t.to_json()
    ('wrist-centre', '{"d_offsets": false, "theta_offsets": false, "zero": ["a4", "a5", "d5"]}')
    """

    zero: tuple[str, ...] = ("a4", "a5", "d5")
    theta_offsets: bool = False
    d_offsets: bool = False

    def __post_init__(self) -> None:
        zero = tuple(sorted(set(self.zero)))
        for name in zero:
            if not re.fullmatch(r"(theta|d|a)[1-9]", name):
                raise MachineError(f"geometry template: {name!r} is not a DH value name "
                                   f"like 'a4', 'd5' or 'theta2'")
        object.__setattr__(self, "zero", zero)

    @property
    def name(self) -> str:
        """The name of a built-in template (see :data:`TEMPLATES`), or ``"custom"``."""
        for key, t in TEMPLATES.items():
            if t == self:
                return key
        return "custom"

    def to_json(self) -> str:
        """A canonical JSON text of the template (stored in the catalogue's meta)."""
        import json
        return json.dumps({"zero": list(self.zero), "theta_offsets": self.theta_offsets,
                           "d_offsets": self.d_offsets}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "GeometryTemplate":
        """Inverse of :meth:`to_json`."""
        import json
        try:
            obj = json.loads(text)
            return cls(tuple(obj["zero"]), bool(obj["theta_offsets"]), bool(obj["d_offsets"]))
        except (ValueError, KeyError, TypeError, RecursionError) as exc:
            shown = repr(text) if len(repr(text)) <= 120 else repr(text)[:117] + "..."
            raise MachineError(f"geometry template {shown} is not valid: "
                               f"{str(exc)[:120]}") from None


TEMPLATES: dict[str, GeometryTemplate] = {
    "wrist-centre": GeometryTemplate(),
    "general": GeometryTemplate(zero=()),
}
DEFAULT_TEMPLATE = TEMPLATES["wrist-centre"]


def _zero_applies(template: GeometryTemplate, n: int) -> None:
    for name in template.zero:
        if int(name[-1]) > n:
            raise MachineError(f"geometry template: {name} does not exist in a "
                               f"{n}-joint structure")


def template_symbols(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE
                     ) -> list[dict[str, "sympy.Expr"]]:
    """Per joint, ``{"theta", "d", "a"}`` of the table under ``template``.

    Values are real SymPy symbols or 0; the joint variable is not included.

    Examples
    --------
    >>> rows = template_symbols(parse_code("R-90.R0.R90.R-90.R90.R0"))
    >>> rows[0], rows[4]
    ({'theta': 0, 'd': d1, 'a': a1}, {'theta': 0, 'd': 0, 'a': 0})
    """
    import sympy as sp
    from ..transforms import geometry_symbols
    _zero_applies(template, len(structure.types))
    rows = []
    for i, letter in enumerate(structure.types, start=1):
        g, (moves_theta, moves_d) = geometry_symbols(i), joint_type(letter).weights
        row = {"theta": g["theta"] if (not moves_theta or template.theta_offsets) else sp.S.Zero,
               "d": g["d"] if (not moves_d or template.d_offsets) else sp.S.Zero,
               "a": g["a"]}
        for key in row:
            if f"{key}{i}" in template.zero:
                row[key] = sp.S.Zero
        rows.append(row)
    return rows


def template_links(structure: Structure, template: GeometryTemplate = DEFAULT_TEMPLATE
                   ) -> list[tuple]:
    """The links ``(C, S, d, a, Ks, Kc)`` (the inputs of the paper's eq. 1), i = 1..n,
    under ``template``, for :mod:`reconkin.kinematics`.

    Each entry is a SymPy expression in the joint variables q1..qn
    (:func:`reconkin.transforms.joint_symbols`) and the template's symbols; the
    twists enter through exact ``K_s, K_c`` (eq. 4, 5) from :func:`gkm.control_values`.

    Examples
    --------
    >>> from reconkin.transforms import frame_matrix
    >>> from reconkin.kinematics import link_transform
    >>> from reconkin.algebra import sympy_algebra
    >>> links = template_links(parse_code("T90.T90.T0.R-90.R90.R0"))
    >>> frame_matrix(link_transform(links[0], sympy_algebra()))[:, 3].T
    Matrix([[a1*cos(theta1), a1*sin(theta1), q1, 1]])
    """
    import sympy as sp
    from ..transforms import joint_symbols
    qs = joint_symbols(len(structure.types))
    links = []
    for q, letter, twist, row in zip(qs, structure.types, structure.twists,
                                     template_symbols(structure, template)):
        Ks, Kc = gkm.control_values(twist)
        theta, d = link_parameters(joint_type(letter), row["theta"], row["d"], q)
        links.append((sp.cos(theta), sp.sin(theta), d, row["a"], Ks, Kc))
    return links


def structure_machine(structure: Structure, values: dict[str, float] | None = None,
                      name: str | None = None) -> Machine:
    """A concrete :class:`~reconkin.Machine` of a structure (radians).

    Parameters
    ----------
    structure : gkm.Configuration or Chain
    values : dict, optional
        DH values by symbol name (``"theta2"``, ``"d1"``, ``"a3"``); missing ones are 0.
        θ values in radians.
    name : str, optional
        Defaults to ``"structure <code>"``.

    Examples
    --------
    >>> m = structure_machine(parse_code("R-90.R0.R90.R-90.R90.R0"), {"d1": 317})
    >>> m.types, m.joints[0].d
    ('RRRRRR', 317)
    """
    import math
    values = values or {}
    joints = []
    for i, (kind, twist) in enumerate(zip(structure.types, structure.twists), start=1):
        joints.append(Joint(kind, theta=values.get(f"theta{i}", 0.0),
                            d=values.get(f"d{i}", 0.0), a=values.get(f"a{i}", 0.0),
                            alpha=math.radians(twist), angle_unit="rad"))
    return Machine(name or f"structure {structure.code}", joints, source="reconkin catalogue",
                   length_unit="", angle_unit="rad")
