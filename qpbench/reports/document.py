"""A report as data (sections of text, tables, formulas and figures) and its two renderings.

The HTML page is self-contained: figures and formulas are PNG data URIs (formulas drawn by
matplotlib's mathtext, no MathJax), the style sheet is inline, nothing is fetched from the
network. The Markdown file has the same sections, with the figures written beside it as PNG
files and the formulas as ``$$ LaTeX $$``. In text, ```code```, ``[words](#anchor)`` links and
links to pages beside the report (``[words](gallery/ch4_obstacle.html)``) are understood by both.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

STYLE = """
body { font-family: system-ui, sans-serif; font-size: 16px; max-width: 1200px; margin: 0 auto; padding: 0 1em 3em;
       color: #222; line-height: 1.5; }
h1 { border-bottom: 2px solid #446; margin-top: 0.6em; } h2 { border-bottom: 1px solid #aab; margin-top: 2em; }
nav { position: sticky; top: 0; background: #fff; padding: 0.5em 0; border-bottom: 1px solid #ccd; z-index: 1;
      font-size: 0.9em; display: flex; flex-wrap: wrap; gap: 0.1em 0.9em; }
nav a { white-space: nowrap; }
div.table { max-width: 100%; overflow-x: auto; }
section { scroll-margin-top: 3.5em; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.8em 0; }
th, td { border: 1px solid #ccd; padding: 3px 7px; text-align: right; }
th { background: #eef; } td:first-child, th:first-child, td.text { text-align: left; }
table.sortable th { cursor: pointer; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #444; }
img { max-width: 100%; } img.formula { display: block; margin: 0.3em 0 0.3em 1.5em; }
code { background: #f3f3f7; padding: 0 3px; }
pre { background: #f6f6fa; padding: 0.6em; font-size: 0.9em; overflow-x: auto; }
"""

#: Background of a shaded cell from its fraction (0: red, 1: green).
SHADE = "hsl({hue:.0f}, 65%, 85%)"


@dataclass(frozen=True)
class Text:
    """A paragraph; ``code`` spans in backticks."""

    body: str


@dataclass(frozen=True)
class Code:
    """Pre-formatted text (a formulation, a command)."""

    body: str


@dataclass(frozen=True)
class Table:
    """A table with an optional caption.

    ``shade`` (same index and columns as ``frame``, values in [0, 1] or NaN) colours cells in
    the HTML rendering, from red (0) to green (1): e.g. the share of correct answers. A
    ``sortable`` table is sorted by a click on a column's head (an inline script, offline). With
    ``anchors``, the first row of each value of that column gets the anchor
    :func:`row_anchor` of the value (``#problem-ch4-random-11``).
    """

    frame: pd.DataFrame
    caption: str = ""
    shade: pd.DataFrame | None = None
    sortable: bool = False
    anchors: str | None = None


def row_anchor(column: str, value: object) -> str:
    """The anchor of a table row by the value in ``column`` (:attr:`Table.anchors`)."""
    return re.sub(r"[^a-z0-9_.-]+", "-", f"{column}-{value}".lower()).strip("-")


#: Sorts a ``table.sortable`` by a click on a column's head: numbers as numbers, the rest as text.
SORT_SCRIPT = """
for (const table of document.querySelectorAll("table.sortable")) {
  for (const th of table.tHead.rows[0].cells) {
    th.title = "sort by " + th.textContent;
    th.addEventListener("click", () => {
      const body = table.tBodies[0], k = th.cellIndex, up = th.dataset.order !== "up";
      const rows = Array.from(body.rows).sort((a, b) => {
        const x = a.cells[k].textContent, y = b.cells[k].textContent;
        const nx = Number(x), ny = Number(y);
        const order = x !== "" && y !== "" && !isNaN(nx) && !isNaN(ny) ? nx - ny : x.localeCompare(y);
        return up ? order : -order;
      });
      th.dataset.order = up ? "up" : "down";
      rows.forEach((row) => body.appendChild(row));
    });
  }
}
"""


@dataclass(frozen=True)
class Formula:
    """A displayed formula: its LaTeX (Markdown) and its image (HTML, from mathtext)."""

    tex: str
    png: bytes


@dataclass(frozen=True)
class Figure:
    """A PNG figure: ``name`` is its file name in the Markdown rendering."""

    name: str
    png: bytes
    caption: str


@dataclass
class Section:
    """A titled section of blocks."""

    title: str
    blocks: list = field(default_factory=list)

    @property
    def anchor(self) -> str:
        return re.sub(r"[^a-z0-9]+", "-", self.title.lower()).strip("-")


def _inline_html(text: str) -> str:
    escaped = re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(text))
    return re.sub(r"\[([^]]+)\]\((#[a-z0-9-]+|[A-Za-z0-9_./-]+\.html)\)", r'<a href="\2">\1</a>', escaped)


def format_cell(value: object) -> str:
    """A table cell as text: integers as integers, other numbers to 3 digits, missing as ``-``."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return str(int(number)) if number.is_integer() and abs(number) < 1e15 else f"{number:.3g}"
    return str(value)


def _table_html(table: Table) -> str:
    frame = table.frame
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    seen: set[object] = set()
    for i in range(len(frame)):
        row_id = ""
        if table.anchors is not None and frame[table.anchors].iat[i] not in seen:
            seen.add(frame[table.anchors].iat[i])
            row_id = f' id="{html.escape(row_anchor(table.anchors, frame[table.anchors].iat[i]))}"'
        cells = []
        for j in range(frame.shape[1]):
            fraction = table.shade.iat[i, j] if table.shade is not None else np.nan
            value = frame.iat[i, j]
            style = f' style="background: {SHADE.format(hue=120 * fraction)}"' if np.isfinite(fraction) else ""
            kind = ' class="text"' if isinstance(value, str) and not _numeric(value) else ""
            cells.append(f"<td{kind}{style}>{_inline_html(format_cell(value))}</td>")
        rows.append(f"<tr{row_id}>" + "".join(cells) + "</tr>")
    caption = f"<p><em>{_inline_html(table.caption)}</em></p>" if table.caption else ""
    kind = ' class="sortable"' if table.sortable else ""
    body = f"<table{kind}><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
    return f'{caption}<div class="table">{body}</div>'


def _numeric(text: str) -> bool:
    """Whether a text cell reads as a number or a count (``12/12``), which is right-aligned."""
    return bool(re.fullmatch(r"[-+<>~ ]*[0-9.eE+-]+(/[0-9]+)?", text.strip()))


def _table_markdown(table: Table) -> str:
    if table.frame.empty:
        return "(none)"
    return table.frame.map(lambda value: markdown_cell(format_cell(value))).to_markdown(
        index=False, disable_numparse=True
    )


def markdown_cell(text: str) -> str:
    """``text`` safe in a Markdown table cell: one line, no column break, no raw HTML (``<script>``)."""
    text = re.sub(r"[\x00-\x1f\x7f]+", " ", text)
    return html.escape(text, quote=False).replace("|", "\\|")


def render_html(title: str, sections: list[Section]) -> str:
    """The self-contained HTML page."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        f"<style>{STYLE}</style>",
        "</head>",
        "<body>",
        f"<h1>{html.escape(title)}</h1>",
        "<nav>" + "".join(f'<a href="#{s.anchor}">{html.escape(s.title)}</a>' for s in sections) + "</nav>",
    ]
    for section in sections:
        parts.append(f'<section id="{section.anchor}">')
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        for block in section.blocks:
            if isinstance(block, Text):
                parts.append(f"<p>{_inline_html(block.body)}</p>")
            elif isinstance(block, Code):
                parts.append(f"<pre>{html.escape(block.body)}</pre>")
            elif isinstance(block, Table):
                parts.append(_table_html(block))
            elif isinstance(block, Formula):
                data = base64.b64encode(block.png).decode("ascii")
                parts.append(f'<img class="formula" alt="{html.escape(block.tex)}" src="data:image/png;base64,{data}">')
            elif isinstance(block, Figure):
                data = base64.b64encode(block.png).decode("ascii")
                parts.append(
                    f'<figure><img alt="{html.escape(block.caption)}" src="data:image/png;base64,{data}">'
                    f"<figcaption>{_inline_html(block.caption)}</figcaption></figure>"
                )
        parts.append("</section>")
    if any(isinstance(block, Table) and block.sortable for section in sections for block in section.blocks):
        parts.append(f"<script>{SORT_SCRIPT}</script>")
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


def render_markdown(title: str, sections: list[Section], figure_dir: Path | None) -> str:
    """The Markdown report; figures are written to ``figure_dir`` and linked relatively (left out
    where ``figure_dir`` is None: a page of text and tables)."""
    if figure_dir is not None:
        figure_dir.mkdir(parents=True, exist_ok=True)
    lines = [f"# {title}", ""]
    for section in sections:
        lines += [f"## {section.title}", ""]
        for block in section.blocks:
            if isinstance(block, Text):
                lines += [block.body, ""]
            elif isinstance(block, Code):
                lines += ["```", block.body, "```", ""]
            elif isinstance(block, Table):
                if block.caption:
                    lines += [f"*{block.caption}*", ""]
                lines += [_table_markdown(block), ""]
            elif isinstance(block, Formula):
                lines += ["$$", block.tex, "$$", ""]
            elif isinstance(block, Figure) and figure_dir is not None:
                (figure_dir / block.name).write_bytes(block.png)
                lines += [f"![{block.caption}]({figure_dir.name}/{block.name})", "", f"*{block.caption}*", ""]
    return "\n".join(lines)


def write_report(title: str, sections: list[Section], out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``index.html`` and ``report.md`` (with ``figures/``) to ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    index = out / "index.html"
    index.write_text(render_html(title, sections), encoding="utf-8")
    markdown = out / "report.md"
    markdown.write_text(render_markdown(title, sections, out / "figures"), encoding="utf-8")
    return index, markdown
