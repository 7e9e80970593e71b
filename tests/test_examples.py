"""The teaching examples (one per chapter) run end to end with short closed loops, so they never rot:
as scripts, and as the notebooks that Jupyter opens them as (jupytext, executed by nbclient)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

from qpbench.teaching.gallery import notebook_client
from qpbench.teaching.notebook_html import REMOTE, UNTYPESET, notebook_html

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CHAPTERS = sorted(EXAMPLES.glob("ch*_*.py"))


def test_there_is_one_example_per_chapter():
    assert [p.name[:3] for p in CHAPTERS] == [f"ch{i}" for i in range(1, 7)]


@pytest.mark.parametrize("script", CHAPTERS, ids=lambda p: p.stem)
def test_example_runs_and_draws_its_figure(script, tmp_path):
    env = {**os.environ, "QPBENCH_EXAMPLES_FAST": "1", "QPBENCH_EXAMPLES_OUT": str(tmp_path), "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, script.name], cwd=EXAMPLES, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "daqp: solved, certified at" in done.stdout  # a reference solver certified on the chapter's QP
    figures = list(tmp_path.glob("*.png"))
    assert len(figures) == 1 and figures[0].read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize("script", CHAPTERS, ids=lambda p: p.stem)
def test_example_executes_as_a_notebook_with_its_figure_inline(script, tmp_path, monkeypatch):
    monkeypatch.setenv("QPBENCH_EXAMPLES_FAST", "1")
    monkeypatch.setenv("QPBENCH_EXAMPLES_OUT", str(tmp_path))
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the notebook must not need one
    notebook = jupytext.read(script)
    assert notebook.metadata["kernelspec"]["name"] == "python3"
    notebook_client(notebook, EXAMPLES, timeout=300).execute()  # the gallery's client
    outputs = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs]
    text = "".join(output.get("text", "") for output in outputs if output.output_type == "stream")
    assert "daqp: solved, certified at" in text
    images = [output for output in outputs if "image/png" in output.get("data", {})]
    assert len(images) == 1  # the chapter's figure, shown inline
    assert not [output for output in outputs if output.output_type == "error"]
    results = [output["data"].get("text/plain", "") for output in outputs if output.output_type == "execute_result"]
    assert not [r for r in results if "PosixPath(" in r]  # no cell ends by showing a path
    # Its gallery page: every formula typeset as MathML, nothing fetched, the figures inside.
    page = notebook_html(notebook, script.stem)
    markdown = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "markdown")
    formulas = len(re.findall(r"\$\$.+?\$\$|\$[^$]+?\$", markdown, re.S))
    assert page.count("<math ") == formulas and f'class="{UNTYPESET}"' not in page
    assert "<mi>\\" not in page  # no TeX command latex2mathml does not know, shown as its name
    assert not REMOTE.search(page)
    assert page.count('src="data:image/png;base64,') >= len(images)


@pytest.mark.parametrize("script", CHAPTERS, ids=lambda p: p.stem)
def test_a_notebook_typesets_its_qp_names_its_blocks_certifies_and_poses_graded_exercises(script, default_suite):
    notebook = jupytext.read(script)
    markdown = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "markdown")
    code = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "code")
    assert "$$" in markdown and "\\text{(" in markdown  # display maths with the book's equation numbers
    chapter = int(script.name[2])
    qp = next(qp for qp in default_suite if qp.metadata.chapter == chapter)
    for block in qp.blocks:
        assert "\\texttt{" + block.name.replace("_", "\\_") + "}" in markdown, block.name
    assert "compute_certificate(qp" in code  # the certificate in the notebook, not in a helper
    assert "grade(" in code and f'"ch{chapter}-euler-step"' in code and f'"ch{chapter}-empty-box"' in code
