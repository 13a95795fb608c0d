"""Tables for people: the text and HTML display of machines and results.

A :class:`Table` is a title, a header, rows of cells and notes; it renders as aligned
text (:meth:`Table.text`, for ``print`` and the terminal) and as an HTML table
(:meth:`Table.html`, for notebooks), every cell escaped: names and values come from
files written by strangers and may hold ``<script>``, quotes or newlines. A class
that can say what its table is (``_table()``) gets ``__str__``, ``_repr_html_``
(Jupyter) and ``_repr_pretty_`` (IPython) from :class:`Tabular`.

This module is at the bottom of the package: it imports nothing but the standard
library, so that the data classes (:mod:`reconkin.model`) can use it.

Examples
--------
>>> t = Table("demo <b>", ("joint", "value"), [("1", "0.5"), ("2", "x\\ny")])
>>> print(t.text())
demo <b>
joint  value
-----  -----
1      0.5
2      x\\ny
>>> "<b>" in t.html(), "&lt;b&gt;" in t.html()
(False, True)
"""

from __future__ import annotations

import html
import numbers
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

__all__ = ["Table", "Tabular", "Records", "one_line", "figure_text", "number",
           "machine_repr", "machine_table", "MAX_ROWS", "describe_exit"]

#: Rows shown of a long table: the first and last halves, a line saying how many
#: were left out between them.
MAX_ROWS = 40


def one_line(text: Any, limit: int | None = None) -> str:
    """``text`` as one printable line: control, format and line-separator characters
    as escapes (``\\n``, ``\\x1b``, ``\\u202e``); cut to ``limit`` characters with
    ``…``.

    Examples
    --------
    >>> one_line("a\\nb\\x1b[31m"), one_line("abcdef", 4)
    ('a\\\\nb\\\\x1b[31m', 'abc…')
    """
    text = str(text)
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)
    if limit is not None and len(text) > limit:
        text = text[:limit - 1] + "…"
    return text


def figure_text(text: Any, limit: int | None = 80) -> str:
    """``text`` for a figure's title or label: :func:`one_line`, its ``$`` escaped so
    that matplotlib does not read it as maths.

    Examples
    --------
    >>> print(figure_text("arm $1\\x1b[31m"))
    arm \\$1\\x1b[31m
    """
    return one_line(text, limit).replace("$", r"\$")


def number(x: Any, digits: int = 6) -> str:
    """A number for a table: integers as written, floats to ``digits`` significant
    digits (``-0`` as ``0``); anything else as :func:`one_line` text.

    Examples
    --------
    >>> number(317), number(-0.0), number(1 / 3), number(float("inf"))
    ('317', '0', '0.333333', 'inf')
    """
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        return one_line(x)
    if isinstance(x, numbers.Integral):
        return str(int(x))
    return f"{float(x) + 0.0:.{digits}g}"


@dataclass(frozen=True)
class Table:
    """A table to show: ``title`` above, ``header`` and ``rows`` of cells (strings),
    ``notes`` below; at most ``max_rows`` rows shown (the first and last ones)."""

    title: str
    header: Sequence[str]
    rows: Sequence[Sequence[str]]
    notes: Sequence[str] = field(default_factory=tuple)
    max_rows: int = MAX_ROWS

    def _shown(self) -> tuple[list, list, int]:
        """``(head, tail, left_out)``: the rows shown before and after the gap."""
        rows = [tuple(one_line(c) for c in r) for r in self.rows]
        if len(rows) <= self.max_rows:
            return rows, [], 0
        k = self.max_rows // 2
        return rows[:k], rows[len(rows) - (self.max_rows - k):], len(rows) - self.max_rows

    def text(self) -> str:
        """Aligned text: the title, the header, a rule, the rows, the notes."""
        head, tail, left = self._shown()
        header = [one_line(h) for h in self.header]
        widths = [max([len(header[k])] + [len(r[k]) for r in head + tail])
                  for k in range(len(header))]

        def line(cells) -> str:
            return "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()

        out = [one_line(self.title)] if self.title else []
        out += [line(header), line("-" * w for w in widths)]
        out += [line(r) for r in head]
        if left:
            out.append(f"... {left} more rows ...")
            out += [line(r) for r in tail]
        out += [one_line(n) for n in self.notes]
        return "\n".join(out)

    def html(self) -> str:
        """An HTML ``<table>`` (caption the title, notes in a paragraph after it),
        every text escaped."""
        esc = html.escape
        head, tail, left = self._shown()
        cols = len(self.header)
        parts = ["<div>", "<table>"]
        if self.title:
            parts.append(f"<caption>{esc(one_line(self.title))}</caption>")
        parts.append("<thead><tr>" + "".join(f"<th>{esc(one_line(h))}</th>"
                                               for h in self.header) + "</tr></thead>")
        parts.append("<tbody>")

        def row(cells) -> str:
            return "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in cells) + "</tr>"

        parts += [row(r) for r in head]
        if left:
            parts.append(f'<tr><td colspan="{cols}">… {left} more rows …</td></tr>')
            parts += [row(r) for r in tail]
        parts += ["</tbody>", "</table>"]
        if self.notes:
            parts.append("<p>" + "<br>".join(esc(one_line(n)) for n in self.notes) + "</p>")
        parts.append("</div>")
        return "\n".join(parts)


class Tabular:
    """Display through a :class:`Table`: a subclass defines ``_table()``, and gets
    ``__str__`` (the text table), ``_repr_html_`` (notebooks) and ``_repr_pretty_``
    (IPython: the text table; ``repr`` inside a cycle)."""

    __slots__ = ()

    def _table(self) -> Table:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def __str__(self) -> str:
        return self._table().text()

    def _repr_html_(self) -> str:
        return self._table().html()

    def _repr_pretty_(self, printer, cycle: bool) -> None:
        printer.text(repr(self) if cycle else str(self))


class Records(Tabular, list):
    """A list of records (dicts, e.g. the rows of a catalogue query) that displays
    as a table: one row per record, the columns ``columns`` (default: the keys of
    the first record); values that are lists are joined with commas.

    Examples
    --------
    >>> r = Records([{"code": "R0.T0", "rank": 2, "classes": ["wrist", "elbow"]}])
    >>> print(r)
    1 record
    code   rank  classes
    -----  ----  -----------
    R0.T0  2     wrist,elbow
    """

    def __init__(self, records: Iterable[Mapping] = (), columns: Sequence[str] | None = None,
                 title: str | None = None) -> None:
        super().__init__(records)
        self.columns = tuple(columns) if columns is not None else (
            tuple(self[0]) if self else ())
        self.title = title

    def _table(self) -> Table:
        def cell(value) -> str:
            if value is None:
                return "-"
            if isinstance(value, (list, tuple)):
                return ",".join(cell(v) for v in value) or "-"
            return number(value) if isinstance(value, float) else one_line(value)
        title = self.title or f"{len(self)} record{'' if len(self) == 1 else 's'}"
        return Table(title, self.columns,
                     [tuple(cell(r.get(c)) for c in self.columns) for r in self])

    __repr__ = list.__repr__


# --- machines -----------------------------------------------------------------------

def _placement_text(placement, length_unit: str, angle_unit: str) -> str:
    """``xyz (0, 0, 120) mm, rpy (0, 0, 90) deg`` (the parts that are not zero)."""
    parts = []
    if any(placement.xyz):
        parts.append(f"xyz ({', '.join(number(v) for v in placement.xyz)})"
                     + (f" {one_line(length_unit, 20)}" if length_unit.strip() else ""))
    if any(placement.rpy):
        parts.append(f"rpy ({', '.join(number(v) for v in placement.rpy)}) {angle_unit}")
    return ", ".join(parts) or "identity"


def machine_repr(machine) -> str:
    """The one-line summary of a machine: name, joints, types, units, convention
    (when modified), base and tool.

    Examples
    --------
    >>> from reconkin import Joint, Machine
    >>> machine_repr(Machine("arm", (Joint("R"), Joint("T")), length_unit="mm"))
    "<Machine 'arm': 2 joints RT, mm/rad>"
    """
    name = repr(one_line(machine.name, 60))
    units = f"{one_line(machine.length_unit, 20) or '-'}/{machine.angle_unit}"
    joints = "1 joint" if machine.n == 1 else f"{machine.n} joints"
    out = f"<Machine {name}: {joints} {machine.types}, {units}"
    written = getattr(machine, "modified", None)        # a modified table as written
    if written is not None:
        out += ", modified DH"
    for key, placement in (("base", machine.base if written is None else written.base),
                           ("tool", machine.tool)):
        if placement is not None:
            out += f", {key} " + _placement_text(placement, machine.length_unit,
                                                 machine.angle_unit)
    return out + ">"


def _variable(offset, name: str) -> str:
    """``q3``, ``q3 + 90``, ``q3 - 90``: the joint variable (named ``name``) and the
    table's offset."""
    if not offset:
        return name
    text = number(offset)
    return f"{name} - {text[1:]}" if text.startswith("-") else f"{name} + {text}"


def machine_table(machine) -> Table:
    """The DH table of a machine: joint, type, θ, d, a, α (the joint variable where it
    enters: θ of an R joint, d of a T joint), limits of q, with units; the base and
    tool frames and the source as notes. The joint variables are the machine's
    :attr:`~reconkin.model.MachineModel.joint_names`; a joint with a name of its own
    shows it after its number in the joint column (``2 A``).

    Examples
    --------
    >>> from reconkin import Joint, Machine
    >>> m = Machine("arm", (Joint("R", d=317, alpha=-90, angle_unit="deg",
    ...                           qlim=(-170, 170)),), length_unit="mm", angle_unit="deg")
    >>> print(machine_table(m).text())
    arm: 1 joint R, standard DH
    joint  type  θ [deg]  d [mm]  a [mm]  α [deg]  q limits
    -----  ----  -------  ------  ------  -------  ---------------
    1      R     q1       317     0       -90      [-170, 170] deg
    """
    lu = one_line(machine.length_unit, 20)
    au = machine.angle_unit
    unit = f" [{lu}]" if lu.strip() else ""
    written = getattr(machine, "modified", None)        # a modified table as written
    header = ["joint", "type", f"θ [{au}]", f"d{unit}", f"a{unit}", f"α [{au}]", "q limits"]
    order = [0, 1, 2, 3, 4, 5, 6]
    if written is not None:            # Craig's order: α_{i-1}, a_{i-1}, θ_i, d_i
        header[4:6] = [f"a(i-1){unit}", f"α(i-1) [{au}]"]
        order = [0, 1, 5, 4, 2, 3, 6]
    rows = []
    names = machine.joint_names
    for k, j in enumerate(machine.joints if written is None else written.joints, start=1):
        name = names[k - 1]
        moves_theta, moves_d = (w != 0 for w in j.kind.weights)   # eq. 3
        limits = "-" if j.qlim is None else (
            f"[{number(j.qlim[0])}, {number(j.qlim[1])}]"
            + (f" {au}" if j.is_rotational else (f" {lu}" if lu.strip() else "")))
        cells = (f"{k} {name}" if j.name else str(k), j.type,
                 _variable(j.theta, name) if moves_theta else number(j.theta),
                 _variable(j.d, name) if moves_d else number(j.d), number(j.a),
                 number(j.alpha), limits)
        rows.append(tuple(cells[c] for c in order))
    base = machine.base if written is None else written.base
    notes = []
    for placement, what in ((base, "base (world <- frame 0)"),
                            (machine.tool, f"tool (frame {machine.n} -> tool)")):
        if placement is not None:
            notes.append(f"{what}: {_placement_text(placement, lu, au)}")
    if machine.source:
        notes.append(f"source: {one_line(machine.source, 200)}")
    joints = "1 joint" if machine.n == 1 else f"{machine.n} joints"
    title = (f"{one_line(machine.name, 80)}: {joints} {machine.types}, "
             f"{'standard' if written is None else 'modified'} DH")
    return Table(title, [header[c] for c in order], rows, notes, max_rows=10 ** 6)


def describe_exit(status: int | None) -> str:
    """How a child ended, from its ``returncode``: ``"was killed by signal 9 (SIGKILL)"``.

    Examples
    --------
    >>> describe_exit(-9), describe_exit(1)
    ('was killed by signal 9 (SIGKILL)', 'exited with status 1')
    """
    if status is None:
        return "stopped"
    if status < 0:
        try:
            import signal
            name = f" ({signal.Signals(-status).name})"
        except ValueError:
            name = ""
        return f"was killed by signal {-status}{name}"
    return f"exited with status {status}"
