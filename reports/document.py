"""A report as data (sections of text, tables and figures) and its two renderings: HTML and Markdown.

The HTML page is self-contained: figures are PNG data URIs, the style sheet is inline, nothing
is fetched from the network. The Markdown file has the same sections, with the figures written
beside it as PNG files.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1150px; margin: 2em auto; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #446; } h2 { border-bottom: 1px solid #aab; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.8em; margin: 0.8em 0; }
th, td { border: 1px solid #ccd; padding: 2px 6px; text-align: right; }
th { background: #eef; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; } figcaption { font-size: 0.85em; color: #555; }
img { max-width: 100%; } code { background: #f3f3f7; padding: 0 3px; }
pre { background: #f6f6fa; padding: 0.6em; font-size: 0.85em; overflow-x: auto; }
nav a { margin-right: 1em; }
"""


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
    """A table with an optional caption."""

    frame: pd.DataFrame
    caption: str = ""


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
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(text))


def _table_html(table: Table) -> str:
    body = table.frame.to_html(index=False, float_format=lambda v: f"{v:.3g}", border=0, na_rep="-")
    caption = f"<p><em>{_inline_html(table.caption)}</em></p>" if table.caption else ""
    return caption + body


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
            elif isinstance(block, Figure):
                data = base64.b64encode(block.png).decode("ascii")
                parts.append(
                    f'<figure><img alt="{html.escape(block.caption)}" src="data:image/png;base64,{data}">'
                    f"<figcaption>{_inline_html(block.caption)}</figcaption></figure>"
                )
        parts.append("</section>")
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


def render_markdown(title: str, sections: list[Section], figure_dir: Path) -> str:
    """The Markdown report; figures are written to ``figure_dir`` and linked relatively."""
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
                lines += [
                    block.frame.to_markdown(index=False, floatfmt=".3g") if not block.frame.empty else "(none)",
                    "",
                ]
            elif isinstance(block, Figure):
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
