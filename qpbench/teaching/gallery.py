"""The gallery: the chapter notebooks executed and rendered as HTML pages that work offline.

``qpbench gallery --out DIR`` runs each notebook of ``examples/`` (the jupytext scripts
``ch*_*.py``) in a fresh kernel and writes ``DIR/gallery/``: one page per notebook
(:mod:`~qpbench.teaching.notebook_html`), the figures they saved (``figures/``), ``index.html``
and ``gallery.json``, the list the report links (``qpbench report DIR`` copies the folder beside
itself). A notebook that stops on an error still gets its page, up to the error and with it; the
list says which cell's error stopped it.
"""

from __future__ import annotations

import functools
import html
import json
import logging
import os
import subprocess
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from ..exceptions import QPBenchError
from ..progress import progress_bar
from ..reports.document import STYLE
from ..reports.gallery import GALLERY, MANIFEST

#: The notebooks of an examples folder.
PATTERN = "ch*_*.py"
#: The examples of this checkout (a package installed from a wheel has none: pass the folder).
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
_LOG = logging.getLogger(__name__)
#: Longest a cell may run (s) before the notebook is stopped as failed.
CELL_TIMEOUT = 600.0


@dataclass(frozen=True)
class Page:
    """One notebook's page in the gallery."""

    notebook: str  #: the notebook's file name in the examples folder
    title: str  #: its first heading
    html: str  #: the page's file name in the gallery folder
    seconds: float  #: time to execute it (s)
    error: str | None  #: what stopped it (``ename: evalue`` of the failing cell); None: every cell ran


def find_notebooks(examples: Path, names: Sequence[str] = ()) -> list[Path]:
    """The notebooks of ``examples`` (all, or those whose file stem starts with one of ``names``).

    Raises
    ------
    QPBenchError
        If the folder has no notebook, or a name matches none (the known names are listed).
    """
    found = sorted(examples.glob(PATTERN)) if examples.is_dir() else []
    if not found:
        raise QPBenchError(f"--examples {examples}: no notebooks ({PATTERN}, the examples/ folder of a checkout)")
    chosen = [path for path in found if not names or any(path.stem.startswith(name) for name in names)]
    unknown = [name for name in names if not any(path.stem.startswith(name) for path in found)]
    if unknown:
        known = ", ".join(path.stem for path in found)
        raise QPBenchError(f"--notebook {unknown[0]}: no such notebook in {examples} (known: {known})")
    return chosen


def notebook_client(notebook, folder: Path, timeout: float = CELL_TIMEOUT):
    """An nbclient client that runs ``notebook`` in a python3 kernel working in ``folder``, each cell
    given ``timeout`` s, and whose Output widgets keep what they capture without writing it back.

    nbclient plays the Output widget's front end and sends the kernel the widget's outputs on the
    shell channel at each output, while it waits on that channel for the cell's reply; where the
    reply comes in just then it is only read when the wait times out (nbclient issue 312). A cell
    of the chapter-4 notebook whose sliders draw into such a widget waited 600 s, then went on
    with no error, in 1 of 15 gallery runs; of 230 cells printing 50 times into a widget, 22
    waited their whole timeout, and none without the write-back. The page needs only what the
    widget captured, which nbclient keeps itself.
    """
    from nbclient import NotebookClient

    client = NotebookClient(
        notebook,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(folder)}},
        log=_LOG,
    )
    client.widget_registry = {"@jupyter-widgets/output": {"OutputModel": _capturing_output_widget()}}
    return client


@functools.cache
def _capturing_output_widget() -> type:
    """nbclient's Output widget front end, without sending its state back to the kernel."""
    from nbclient.output_widget import OutputWidget

    class CapturingOutputWidget(OutputWidget):
        def sync_state(self) -> None:
            """Nothing back to the kernel: it never reads the outputs, and a write races the reply."""

    return CapturingOutputWidget


def execute_notebook(path: Path, figures: Path, *, fast: bool, log: Path):
    """Run the notebook ``path`` in a fresh kernel whose working directory is its folder.

    Its figures are saved to ``figures``; ``fast`` shortens the closed loops as the tests do; the
    kernel's own messages go to the file ``log``. Returns the executed notebook (its outputs up
    to the error, if one stopped it) and the error's one line, or None.
    """
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    notebook = read_notebook(path)
    env = {**os.environ, "QPBENCH_EXAMPLES_OUT": str(figures.resolve()), "QPBENCH_EXAMPLES_FAST": "1" if fast else "0"}
    client = notebook_client(notebook, path.parent)
    with log.open("a", encoding="utf-8") as stream:
        stream.write(f"--- {path.name}\n")
        stream.flush()
        try:
            client.execute(env=env, stderr=stream, stdout=subprocess.DEVNULL)
        except CellExecutionError as error:
            return notebook, f"{error.ename}: {error.evalue}"
        except (CellTimeoutError, DeadKernelError) as error:
            return notebook, _one_line(error)
        except Exception as error:  # noqa: BLE001 - a kernel that does not start is this page's failure
            return notebook, _one_line(error)
    return notebook, None


def _one_line(error: Exception) -> str:
    text = str(error).strip()
    return f"{type(error).__name__}: {text.splitlines()[0]}" if text else type(error).__name__


def read_notebook(path: Path):
    """The notebook of the jupytext script ``path``.

    Raises
    ------
    QPBenchError
        If it cannot be read as one (named, with why).
    """
    import jupytext

    try:
        return jupytext.read(path)
    except Exception as error:  # noqa: BLE001 - jupytext and the file system raise their own kinds
        raise QPBenchError(f"{path}: not a readable notebook ({_one_line(error)})") from None


def notebook_title(notebook, fallback: str) -> str:
    """The text of the notebook's first Markdown heading (``fallback`` if it has none)."""
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return fallback


def write_gallery(examples: Path, out_dir: Path, names: Sequence[str] = (), *, fast: bool = False) -> list[Page]:
    """Execute and render the notebooks of ``examples`` (all, or ``names``: see :func:`find_notebooks`)
    into ``out_dir/gallery``; return their pages (a failed notebook is a page with its error).

    Raises
    ------
    QPBenchError
        If there is nothing to run (:func:`find_notebooks`).
    """
    from .notebook_html import notebook_html

    notebooks = find_notebooks(examples, names)
    for path in notebooks:  # each one readable before any runs: a bad file costs no work
        read_notebook(path)
    folder = out_dir / GALLERY
    figures = folder / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    log = folder / "kernels.log"
    log.write_text("", encoding="utf-8")
    pages = []
    for path in progress_bar(notebooks, desc="gallery", unit="notebook"):
        start = time.perf_counter()
        notebook, error = execute_notebook(path, figures, fast=fast, log=log)
        seconds = time.perf_counter() - start
        title = notebook_title(notebook, path.stem)
        page = Page(path.name, title, f"{path.stem}.html", round(seconds, 1), error)
        (folder / page.html).write_text(notebook_html(notebook, title), encoding="utf-8")
        pages.append(page)
        _LOG.info("%s: %s in %.1f s", path.name, error or "ran", seconds)
    (folder / "index.html").write_text(render_index(pages, fast=fast), encoding="utf-8")
    manifest = {"fast": fast, "pages": [asdict(page) for page in pages]}
    (folder / MANIFEST).write_text(json.dumps(manifest, indent=1), encoding="utf-8")
    return pages


def render_index(pages: Sequence[Page], *, fast: bool) -> str:
    """The gallery's index page: a link per notebook, with its run time or the error that stopped it."""
    rows = []
    for page in pages:
        state = f"stopped: {html.escape(page.error)}" if page.error else f"ran in {page.seconds:.1f} s"
        rows.append(f'<li><a href="{html.escape(page.html)}">{html.escape(page.title)}</a> ({state})</li>')
    runs = "short closed loops (<code>--fast</code>)" if fast else "the notebooks' full closed loops"
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>qpbench notebooks</title>'
        f"<style>{STYLE}</style></head><body><h1>The chapter notebooks, executed</h1>"
        f"<p>Each page is a notebook of <code>examples/</code> as it ran, with {runs}; it needs no network. "
        "Open the notebook itself (<code>jupyter lab examples/</code>, with jupytext) to change and rerun it.</p>"
        f"<ul>{''.join(rows)}</ul></body></html>"
    )
