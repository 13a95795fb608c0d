"""The small Markdown subset of the complexity report, written as HTML.

:func:`reconkin.symbolic.complexity_report.write_report` writes its report as Markdown or, for an
``.html`` file, converts the same text with the two functions here: the report's
introduction (headings and paragraphs separated by blank lines) and its Table 3
(pipe tables, ``###`` headings, paragraphs, ``**bold**`` markers dropped). Every piece
of text is HTML-escaped.
"""

from __future__ import annotations

import html

__all__ = ["paragraphs_html", "tables_html"]


def paragraphs_html(text: str) -> str:
    """Blocks separated by blank lines as ``<h1>`` (a ``# `` heading) or ``<p>``.

    Examples
    --------
    >>> paragraphs_html("# Title\\n\\nSome <text>.\\n")
    '<h1>Title</h1><p>Some &lt;text&gt;.</p>'
    """
    out = []
    for block in text.strip().split("\n\n"):
        if block.startswith("# "):
            out.append(f"<h1>{html.escape(block[2:])}</h1>")
        else:
            out.append(f"<p>{html.escape(block)}</p>")
    return "".join(out)


def _row_html(cells: list[str], tag: str) -> str:
    return "<tr>" + "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in cells) + "</tr>"


def tables_html(md: str) -> str:
    """Markdown pipe tables (first row the header), ``###`` headings and lines as HTML.

    Examples
    --------
    >>> tables_html("| a |\\n|---|\\n| 1 |")
    "<table border='1' cellpadding='4'><tr><th>a</th></tr><tr><td>1</td></tr></table>"
    >>> tables_html("### T\\n**x** < y")
    '<h3>T</h3><p>x &lt; y</p>'
    """
    out, in_table = [], False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                out.append("<table border='1' cellpadding='4'>")
                in_table = True
                out.append(_row_html(cells, "th"))
            else:
                out.append(_row_html(cells, "td"))
        else:
            if in_table:
                out.append("</table>")
                in_table = False
            if line.startswith("### "):
                out.append(f"<h3>{html.escape(line[4:])}</h3>")
            elif line.strip():
                out.append(f"<p>{html.escape(line.replace('**', ''))}</p>")
    if in_table:
        out.append("</table>")
    return "".join(out)
