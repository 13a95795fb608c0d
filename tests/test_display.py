"""Text and notebook display: Machine's repr, str, _repr_html_ and _repr_pretty_, the
singularity report, IK results, records; every text from a file escaped; the LaTeX
of ``jacobian --symbolic --latex`` complete and well formed."""

from __future__ import annotations

import html.parser
import re
import shutil
import subprocess

import numpy as np
import pytest

import reconkin
from reconkin.cli import main
from reconkin.support.display import Records, Table, machine_repr
from reconkin import Joint, Machine
from reconkin.model import Placement

HOSTILE = "<script>alert(\"x\")</script> & 'q'\n\x1b[31m\u202e"


class _Printer:
    """What IPython's pretty printer gives ``_repr_pretty_``."""

    def __init__(self):
        self.out = []

    def text(self, s):
        self.out.append(s)


class _Tags(html.parser.HTMLParser):
    """The tags of an HTML text, to check that only the table's own are there."""

    def __init__(self):
        super().__init__()
        self.tags, self.data = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)

    def handle_data(self, data):
        self.data.append(data)


def _tags(text):
    p = _Tags()
    p.feed(text)
    return set(p.tags), "".join(p.data)


def _hostile_machine():
    return Machine(HOSTILE, (Joint("R", d=317, alpha=-90, angle_unit="deg", qlim=(-170, 170)),
                             Joint("T", theta=90, d=5, angle_unit="deg")),
                   source=HOSTILE, length_unit="<b>mm</b>", angle_unit="deg",
                   base=Placement(xyz=(0, 0, 120)), tool=Placement(rpy=(0, 90, 0)))


def test_repr_is_one_compact_line():
    m = reconkin.load("pa10-6c")
    assert repr(m) == "<Machine 'Mitsubishi PA10-6C': 6 joints RRRRRR, mm/deg>"
    hh = repr(reconkin.load("five-axis-head-head"))
    assert "5 joints TTTRR" in hh and "base rpy (0, -90, 180) deg" in hh
    assert "tool xyz (0, 0, 200) mm" in hh
    r = repr(_hostile_machine())
    assert "\n" not in r and "\x1b" not in r and "\u202e" not in r and len(r) < 300


def test_str_is_the_dh_table():
    text = str(reconkin.load("pa10-6c"))
    lines = text.splitlines()
    assert lines[0].startswith("Mitsubishi PA10-6C: 6 joints RRRRRR")
    assert lines[1].split() == ["joint", "type", "θ", "[deg]", "d", "[mm]", "a", "[mm]",
                                "α", "[deg]", "q", "limits"]
    assert lines[4].split() == ["2", "R", "q2", "-", "90", "0", "450", "0", "-"]
    hh = str(reconkin.load("five-axis-head-head"))
    assert "q3 + 600" in hh and "[-450, 0] mm" in hh and "[-110, 110] deg" in hh


def test_modified_table_shown_as_written():
    m = reconkin.load("five-axis-head-head").to_convention("modified")
    text = str(m)
    assert "modified DH" in text and "α(i-1) [deg]" in text and "modified DH" in repr(m)


def test_html_escapes_everything_from_the_file():
    m = _hostile_machine()
    page = m._repr_html_()
    tags, data = _tags(page)
    assert tags <= {"div", "table", "caption", "thead", "tbody", "tr", "th", "td", "p", "br"}
    assert "<script>" not in page and "<b>" not in page
    assert "<script>" in data                       # shown as text
    assert "\x1b" not in page and "\n<" in page     # newlines only between tags
    assert page.count("<tr>") == 1 + m.n


def test_repr_pretty_is_the_text_table():
    m = reconkin.load("pa10-6c")
    p = _Printer()
    m._repr_pretty_(p, False)
    assert p.out == [str(m)]
    p = _Printer()
    m._repr_pretty_(p, True)
    assert p.out == [repr(m)]


def test_text_of_hostile_names_is_one_line_per_row():
    text = str(_hostile_machine())
    assert "\x1b" not in text and "\u202e" not in text
    assert len(text.splitlines()) == 3 + 2 + 3      # title, header, rule; rows; notes


def test_machine_repr_without_units():
    m = Machine("x", (Joint("R"),))
    assert machine_repr(m) == "<Machine 'x': 1 joint R, -/rad>"


def test_singularity_report_table():
    from reconkin.singularity import singular_conditions
    r = singular_conditions(reconkin.load("pa10-6c"))
    text = str(r)
    assert "sin(q5) = 0" in text and "wrist" in text and "elbow" in text
    page = r._repr_html_()
    assert page.count("<tr>") == 1 + len(r.factors) + len(r.nonvanishing)
    assert "det J = " in text


def test_ik_solution_and_batch_tables():
    m = reconkin.load("pa10-6c")
    Q = np.array([[0.3, 0.5, 1.0, 0.2, 0.7, 0.1], [0.1, 0.4, 1.2, -0.3, 0.6, 0.2]])
    sol = m.ikine(m.fkine(Q[0]))
    text = str(sol)
    assert text.startswith("IK solution: success (closed form), 0 iterations")
    assert len(text.splitlines()) == 3 + m.n
    text = str(m.ikine(m.fkine(Q[0]), method="numeric"))
    assert text.startswith("IK solution: success (converged)")
    batch = m.ikine_batch(m.fkine_batch(Q, backend="reference"), backend="numpy")
    assert "2 of 2 targets solved" in str(batch)
    assert batch._repr_html_().count("<tr>") == 3


def test_long_tables_are_cut_in_the_middle():
    t = Table("t", ("k",), [(str(k),) for k in range(100)], max_rows=10)
    lines = t.text().splitlines()
    assert lines[3:8] == ["0", "1", "2", "3", "4"] and "... 90 more rows ..." in lines
    assert lines[-1] == "99" and "90 more rows" in t.html()


def test_records_display_a_list_of_dicts():
    rows = Records([{"code": HOSTILE, "rank": 6, "classes": ["wrist", "elbow"], "x": None}])
    assert rows[0]["rank"] == 6 and len(rows) == 1
    assert "wrist,elbow" in str(rows) and "<script>" not in rows._repr_html_()
    assert repr(rows).startswith("[{")


# --- LaTeX -----------------------------------------------------------------------------

def _latex(argv, capsys):
    assert main(argv) == 0
    return capsys.readouterr().out


def _check_latex(text: str, columns: int) -> None:
    assert text.startswith("% ") and text.rstrip().endswith("\\end{document}")
    for env in ("document", "bmatrix", "aligned"):
        assert text.count(f"\\begin{{{env}}}") == text.count(f"\\end{{{env}}}")
    assert text.count("\\[") == text.count("\\]")
    body = text[text.index("\\begin{bmatrix}") + len("\\begin{bmatrix}"):
                text.index("\\end{bmatrix}")]
    rows = body.strip().split("\\\\\n")
    assert len(rows) == 6
    for row in rows:
        assert row.count("&") == columns - 1
    for raw in ("sin(", "cos(", "**", "sqrt("):
        assert raw not in text.split("\n", 1)[1]       # below the comment line
    depth = 0
    for ch in re.sub(r"\\[{}]", "", text.split("\n", 1)[1]):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        assert depth >= 0
    assert depth == 0


def test_latex_of_a_machine(capsys):
    text = _latex(["jacobian", "cnc-fig1b", "--symbolic", "--latex"], capsys)
    _check_latex(text, 6)
    assert "\\begin{aligned}" not in text              # no CSE for one machine
    assert "\\usepackage{amsmath}" in text


def test_latex_of_the_gkm_with_temporaries(capsys):
    text = _latex(["jacobian", "gkm", "--symbolic", "--latex"], capsys)
    _check_latex(text, 6)
    assert text.index("\\begin{aligned}") < text.index("\\begin{bmatrix}")
    assert "x_{0} &= " in text


def test_latex_title_is_escaped(tmp_path, capsys):
    m = Machine("a_b & c % {d} $e$ #f ^g ~h \\i é Ж", (Joint("R", a=1.0), Joint("R", a=1.0)),
                length_unit="m")
    path = tmp_path / "m.toml"
    reconkin.save(m, path)
    text = _latex(["jacobian", str(path), "--symbolic", "--latex"], capsys)
    _check_latex(text, 2)
    sentence = [ln for ln in text.splitlines() if ln.startswith("\\noindent")][0]
    assert "a\\_b \\& c \\% \\{d\\} \\$e\\$ \\#f" in sentence and "Ж" not in sentence


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex not installed")
def test_latex_compiles(tmp_path, capsys):
    text = _latex(["jacobian", "pa10-6c", "--symbolic", "--latex"], capsys)
    (tmp_path / "j.tex").write_text(text)
    r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "j.tex"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:]


def test_catalogue_rows_display_as_a_table():
    """A catalogue query is a list of dicts that prints (and renders in a notebook)
    as a table of its main columns."""
    import json

    from reconkin.catalogue import shipped_path
    from reconkin.catalogue.store import ROW_COLUMNS, Catalogue
    with Catalogue.open(shipped_path()) as cat:
        rows = cat.query(types=["TTT"], limit=2)
    assert isinstance(rows, list) and len(rows) == 2 and rows[0]["types"].startswith("TTT")
    text = str(rows)
    assert all(c in text for c in ROW_COLUMNS) and rows[0]["code"] in text
    html = rows._repr_html_()
    assert "<table>" in html and rows[1]["code"] in html
    assert json.loads(json.dumps(rows))[0]["code"] == rows[0]["code"]
