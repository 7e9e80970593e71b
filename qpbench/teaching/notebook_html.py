"""An executed notebook as one HTML page that needs nothing from the network.

nbconvert's ``lab`` page with three changes: its maths is MathML written here (latex2mathml;
browsers typeset MathML themselves), not MathJax from a CDN; the scripts it would fetch (RequireJS,
Mermaid, the widgets' HTML manager) are left out; and a widget's output is replaced by what its
output area held after the run (the ch. 4 sliders: the figure at their initial values). Figures are
PNG data inside the page.
"""

from __future__ import annotations

import copy
import html
import logging
import re

from jinja2 import DictLoader, pass_context
from nbconvert.exporters import HTMLExporter
from nbconvert.filters.markdown_mistune import IPythonRenderer, MarkdownWithMath
from nbformat import NotebookNode

from ..exceptions import QPBenchError

#: The ``lab`` page without the scripts it fetches from the network.
TEMPLATE = """{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js -%}{%- endblock html_head_js -%}
{%- block jupyter_widgets -%}{%- endblock jupyter_widgets -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{%- block extra_css -%}<style>{{ resources.mathml_css }}</style>{%- endblock extra_css -%}
"""

#: What MathML Core leaves to CSS: column alignment and monospace text.
MATHML_CSS = (
    'math[display="block"] { margin: 0.6em 0; } mtd[columnalign="left"] { text-align: left; } '
    'mtd[columnalign="right"] { text-align: right; } [mathvariant="monospace"] { font-family: monospace; }'
)

#: What a page would fetch from elsewhere: a script, style sheet or image by URL, an import from one.
REMOTE = re.compile(r"""(?:src|href)\s*=\s*["'](?:https?:)?//|import\s[^;]*from\s*["']https?:|url\(\s*["']?https?:""")

#: The MIME type of a widget's view in a notebook's outputs, and of the widgets' saved state.
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"


def tex_to_mathml(tex: str, display: str) -> str:
    """``tex`` as a MathML element (``display``: ``"block"`` or ``"inline"``); ``aligned`` is read as
    ``align*``, the form latex2mathml knows.

    Raises
    ------
    QPBenchError
        If latex2mathml cannot read ``tex`` (the fragment is named).
    """
    import latex2mathml.converter

    aligned = tex.replace("\\begin{aligned}", "\\begin{align*}").replace("\\end{aligned}", "\\end{align*}")
    try:
        mathml = latex2mathml.converter.convert(aligned, display=display)
    except Exception as error:  # latex2mathml raises its own and plain exceptions alike
        reason = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        raise QPBenchError(f"maths ${tex.strip()[:60]}$: not typeset ({reason})") from None
    # Text-mode escapes stay escaped in latex2mathml's text; Markdown emphasis must not see the
    # underscores and stars of the MathML's text.
    return mathml.replace("\\_", "_").replace("_", "&#x5F;").replace("*", "&#x2A;")


#: The class of maths that could not be typeset, shown as its TeX source.
UNTYPESET = "qpbench-tex"


class _MathMLRenderer(IPythonRenderer):
    """nbconvert's Markdown renderer with maths as MathML (maths it cannot read: the TeX source, in
    ``<code class="qpbench-tex">``, and a warning naming it)."""

    def block_math(self, body: str) -> str:
        return self._maths(body, "block")

    def inline_math(self, body: str) -> str:
        return self._maths(body, "inline")

    def latex_environment(self, name: str, body: str) -> str:
        return self._maths(f"\\begin{{{name}}}{body}\\end{{{name}}}", "block")

    def _maths(self, tex: str, display: str) -> str:
        try:
            return tex_to_mathml(tex, display)
        except QPBenchError as error:
            _LOG.warning("%s", error)
            return f'<code class="{UNTYPESET}">${self.escape_html(tex)}$</code>'


class OfflineHTMLExporter(HTMLExporter):
    """nbconvert's HTML exporter for pages that fetch nothing (see the module)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(
            template_name="lab",
            template_file="qpbench-offline.html.j2",
            extra_loaders=[DictLoader({"qpbench-offline.html.j2": TEMPLATE})],
            **kwargs,
        )

    @pass_context
    def markdown2html(self, context, source: str) -> str:
        """Markdown to HTML with MathML maths (nbconvert's own filter, renderer swapped)."""
        cell = context.get("cell", {})
        renderer = _MathMLRenderer(
            escape=False,
            attachments=cell.get("attachments", {}),
            embed_images=self.embed_images,
            path=context.get("resources", {}).get("metadata", {}).get("path", ""),
            anchor_link_text=self.anchor_link_text,
            exclude_anchor_links=self.exclude_anchor_links,
            **self.lexer_options,
        )
        return MarkdownWithMath(renderer=renderer).render(source)


def inline_widget_outputs(notebook: NotebookNode, note: str) -> NotebookNode:
    """A copy of ``notebook`` where each widget's output is what its output areas held after the run,
    after ``note`` (HTML); the widget state is dropped (nothing left that needs the widget scripts)."""
    notebook = copy.deepcopy(notebook)
    state = notebook.metadata.pop("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    for cell in notebook.cells:
        if cell.cell_type != "code":
            continue
        outputs = []
        for output in cell.outputs:
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view is None:
                outputs.append(output)
                continue
            outputs.append(_html_output(note))
            outputs.extend(_captured(view["model_id"], state))
        cell.outputs = outputs
    return notebook


def _captured(model_id: str, state: dict) -> list:
    """The outputs held by the output areas of widget ``model_id`` and of its children, in order."""
    model = state.get(model_id)
    if model is None:
        return []
    found = [NotebookNode(output) for output in model["state"].get("outputs", [])]
    for child in model["state"].get("children", []):
        found.extend(_captured(child.removeprefix("IPY_MODEL_"), state))
    return found


def _html_output(body: str) -> NotebookNode:
    return NotebookNode(output_type="display_data", metadata={}, data={"text/html": f"<p><em>{body}</em></p>"})


def notebook_html(notebook: NotebookNode, title: str) -> str:
    """The page of an executed ``notebook``, titled ``title`` (see the module)."""
    note = html.escape("Drawn at the sliders' initial values; they move in Jupyter, with qpbench[teaching].")
    static = inline_widget_outputs(notebook, note)
    static.metadata["title"] = title
    body, _ = OfflineHTMLExporter(log=_LOG).from_notebook_node(static, {"mathml_css": MATHML_CSS})
    if fetched := REMOTE.search(body):
        _LOG.warning("%s: the page fetches from the network (%s)", title, fetched.group(0))
    figures = iter(range(1, body.count(_NO_ALT) + 1))
    return re.sub(re.escape(_NO_ALT), lambda _: f'alt="{html.escape(title)}: figure {next(figures)}"', body)


#: What nbconvert writes where an image has no alternative text (here: the page's title and a number).
_NO_ALT = 'alt="No description has been provided for this image"'


class _NoAltWarning(logging.Filter):
    """nbconvert's warning about that text, which :func:`notebook_html` replaces."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Alternative text is missing")


_LOG = logging.getLogger(__name__)
_LOG.addFilter(_NoAltWarning())
