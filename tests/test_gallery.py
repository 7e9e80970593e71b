"""The gallery: notebooks executed into HTML pages that fetch nothing, listed for the report, which
links them; a notebook that stops on an error is a page with its error, not a lost gallery."""

from __future__ import annotations

import json

import pytest

from qpbench.cli import main
from qpbench.exceptions import QPBenchError
from qpbench.teaching.notebook_html import REMOTE, UNTYPESET, tex_to_mathml

DEMO = """\
# %% [markdown]
# # Demo chapter
# The QP
# $$
# \\begin{aligned}
# \\min_x\\ & \\tfrac12 \\|x\\|^2 && \\text{(1.1)}\\\\
# \\text{s.t.}\\ & A x = b && \\text{block } \\texttt{task\\_rows}
# \\end{aligned}
# $$
# with $x \\in \\mathbb{R}^n$.

# %%
import base64
from IPython.display import Image, display
from ipywidgets import IntSlider, interact

PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5ErkJggg=="
)
display(Image(data=PNG))
print("certified: True")


# %%
def redraw(k=3):
    print(f"redrawn with k = {k}")
    display(Image(data=PNG))


interact(redraw, k=IntSlider(value=3, min=0, max=5))
"""

BROKEN = """\
# %% [markdown]
# # Broken chapter

# %%
print("before the error")

# %%
raise ValueError("planted")

# %%
print("never reached")
"""


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    """A two-notebook examples folder (one runs, one raises), rendered by ``qpbench gallery``."""
    root = tmp_path_factory.mktemp("gallery")
    examples = root / "examples"
    examples.mkdir()
    (examples / "ch1_demo.py").write_text(DEMO)
    (examples / "ch2_broken.py").write_text(BROKEN)
    code = main(["gallery", "--examples", str(examples), "--out", str(root / "run"), "-q"])
    return root, code


def test_a_notebook_that_raises_is_a_page_with_its_error_and_exit_1(gallery, capsys):
    root, code = gallery
    assert code == 1
    manifest = json.loads((root / "run" / "gallery" / "gallery.json").read_text())
    pages = {page["notebook"]: page for page in manifest["pages"]}
    assert pages["ch1_demo.py"]["error"] is None and pages["ch1_demo.py"]["title"] == "Demo chapter"
    assert pages["ch2_broken.py"]["error"] == "ValueError: planted"
    broken = (root / "run" / "gallery" / "ch2_broken.html").read_text()
    assert "<pre>before the error" in broken and "ValueError" in broken and "<pre>never reached" not in broken
    index = (root / "run" / "gallery" / "index.html").read_text()
    assert 'href="ch1_demo.html"' in index and "stopped: ValueError: planted" in index


def test_a_page_typesets_its_maths_as_mathml_and_fetches_nothing(gallery):
    root, _ = gallery
    page = (root / "run" / "gallery" / "ch1_demo.html").read_text()
    assert not REMOTE.search(page), REMOTE.search(page)
    assert "<script src" not in page and "mathjax" not in page.lower()
    assert page.count("<math ") == 2 and "$$" not in page and UNTYPESET not in page.replace(f".{UNTYPESET}", "")
    assert "<mtable" in page  # aligned: rows and columns
    assert 'mathvariant="monospace">task_rows<' in page  # \texttt{task\_rows}, the block's name
    assert page.count('src="data:image/png;base64,') == 2  # the figure, and the widget's figure
    assert 'alt="Demo chapter: figure 1"' in page and "No description" not in page


def test_the_stock_lab_page_of_the_same_notebook_would_fetch_scripts(gallery):
    """What the offline page leaves out is there in nbconvert's own page (the check can fail)."""
    import jupytext
    from nbconvert.exporters import HTMLExporter

    root, _ = gallery
    stock, _ = HTMLExporter(template_name="lab").from_notebook_node(jupytext.read(root / "examples" / "ch1_demo.py"))
    assert REMOTE.search(stock) and "$$" in stock


def test_a_widget_is_drawn_as_its_output_held_after_the_run(gallery):
    root, _ = gallery
    page = (root / "run" / "gallery" / "ch1_demo.html").read_text()
    assert "redrawn with k = 3" in page and "initial values" in page
    assert "widget-view+json" not in page and "widget-state+json" not in page


def test_output_widgets_send_nothing_to_the_kernel_while_their_cells_run(tmp_path, monkeypatch):
    """nbclient's Output widget front end writes each captured output back on the shell channel,
    which it polls for the cell's reply at the same time: a reply that arrives then is read only
    when the cell's timeout runs out (a 600 s stall of the ch. 4 notebook). The gallery's client
    keeps the captured outputs and writes nothing back."""
    import nbformat
    from jupyter_client.channels import ZMQSocketChannel

    from qpbench.teaching.gallery import notebook_client

    sent = []
    send = ZMQSocketChannel.send
    monkeypatch.setattr(ZMQSocketChannel, "send", lambda channel, msg: sent.append(msg) or send(channel, msg))
    cell = "out = Output()\ndisplay(out)\nfor i in range(20):\n    with out:\n        print(i)"
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell("from ipywidgets import Output\nfrom IPython.display import display")]
        + [nbformat.v4.new_code_cell(cell) for _ in range(3)]
    )
    client = notebook_client(notebook, tmp_path, timeout=60)
    client.execute()
    assert [msg["header"]["msg_type"] for msg in sent].count("execute_request") == 4
    assert not [msg for msg in sent if msg["header"]["msg_type"].startswith("comm")]
    widgets = [state for state in client.widget_state.values() if state.get("_model_name") == "OutputModel"]
    printed = "".join(f"{i}\n" for i in range(20))
    assert len(widgets) == 3 and all("".join(o["text"] for o in w["outputs"]) == printed for w in widgets)


def test_the_report_copies_the_gallery_beside_itself_and_links_each_page(gallery):
    root, _ = gallery
    assert main(["report", str(root / "run"), "--out", str(root / "report"), "-q"]) == 0
    index = (root / "report" / "index.html").read_text()
    assert '<a href="gallery/ch1_demo.html">Demo chapter</a>' in index
    assert "stopped: ValueError: planted" in index
    assert (root / "report" / "gallery" / "ch1_demo.html").is_file()
    assert "](gallery/ch2_broken.html)" in (root / "report" / "report.md").read_text()


@pytest.mark.parametrize(
    "damage, text",
    [
        (lambda m: "{not json", "gallery.json: unreadable"),
        (lambda m: json.dumps({"fast": False, "pages": [{"notebook": "x.py"}]}), "page 0 has no title, html"),
        (
            lambda m: json.dumps({**m, "pages": [{**m["pages"][0], "html": "gone.html"}]}),
            "gone.html is missing",
        ),
    ],
    ids=["not json", "page without fields", "page file missing"],
)
def test_a_damaged_gallery_is_left_out_of_the_report_and_named(gallery, tmp_path, capsys, damage, text):
    import shutil

    root, _ = gallery
    run = tmp_path / "run"
    shutil.copytree(root / "run", run)
    manifest = run / "gallery" / "gallery.json"
    manifest.write_text(damage(json.loads(manifest.read_text())))
    (run / "claims.csv").write_text("claim\n")  # another artefact, so the directory is a run's
    assert main(["report", str(run), "--out", str(tmp_path / "report"), "-q"]) == 1
    assert text in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, text",
    [
        (["--notebook", "ch9"], "--notebook ch9: no such notebook"),
        (["--examples", "EMPTY"], "no notebooks (ch*_*.py"),
    ],
)
def test_bad_gallery_command_lines_are_one_error_and_exit_2(tmp_path, capsys, args, text):
    (tmp_path / "EMPTY").mkdir()
    args = [str(tmp_path / "EMPTY") if arg == "EMPTY" else arg for arg in args]
    assert main(["gallery", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1


def test_an_unreadable_notebook_is_refused_before_any_runs(tmp_path, capsys):
    examples = tmp_path / "examples"
    examples.mkdir()
    (examples / "ch1_fine.py").write_text(BROKEN)
    (examples / "ch2_bad.py").write_bytes(b"\xff\xfe not utf-8 \x00")
    assert main(["gallery", "--examples", str(examples), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "ch2_bad.py: not a readable notebook" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "gallery").exists()  # nothing ran, nothing half-written


def test_a_kernel_that_does_not_start_is_that_page_s_failure(tmp_path, monkeypatch):
    import nbclient

    def no_kernel(self, **kwargs):
        raise RuntimeError("Kernel didn't respond in 60 seconds")

    monkeypatch.setattr(nbclient.NotebookClient, "execute", no_kernel)
    examples = tmp_path / "examples"
    examples.mkdir()
    (examples / "ch1_demo.py").write_text(BROKEN)
    assert main(["gallery", "--examples", str(examples), "--out", str(tmp_path / "out"), "-q"]) == 1
    manifest = json.loads((tmp_path / "out" / "gallery" / "gallery.json").read_text())
    assert manifest["pages"][0]["error"] == "RuntimeError: Kernel didn't respond in 60 seconds"


def test_the_gallery_without_the_teaching_extra_says_what_to_install(tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "nbconvert" else real(name, *a))
    assert main(["gallery", "--out", str(tmp_path)]) == 2
    assert "nbconvert not installed (pip install 'qpbench[teaching]')" in capsys.readouterr().err


def test_maths_latex2mathml_cannot_read_is_named():
    with pytest.raises(QPBenchError, match=r"maths \$x\^\$: not typeset"):
        tex_to_mathml("x^", "inline")
