"""The report's side of the notebook gallery: read what ``qpbench gallery`` wrote, copy it beside the
report, and link each page.

A run directory's ``gallery/`` holds the executed notebooks' HTML pages and ``gallery.json``, the
list of them (:mod:`qpbench.teaching.gallery` writes both).
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from qpbench.exceptions import ResultsError

from .document import Text

#: The gallery's folder in a run directory and beside the report, and its list of pages there.
GALLERY = "gallery"
MANIFEST = "gallery.json"
#: The fields of each page in the list.
PAGE_FIELDS = ("notebook", "title", "html", "seconds", "error")


@dataclass(frozen=True)
class Gallery:
    """A gallery read from a run directory: its folder, its pages (dicts of :data:`PAGE_FIELDS`)
    and whether the notebooks ran with short closed loops."""

    folder: Path
    pages: list[dict]
    fast: bool


def read_gallery(folder: Path) -> Gallery:
    """The gallery in ``folder`` (a run directory's ``gallery/``).

    Raises
    ------
    ResultsError
        If its list is unreadable, a page lacks a field, or a page's file is missing (named).
    """
    path = folder / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
        pages = manifest["pages"]
        fast = bool(manifest["fast"])
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ResultsError(f"{path}: unreadable ({type(error).__name__}: {error})") from None
    for number, page in enumerate(pages if isinstance(pages, list) else [None]):
        missing = [key for key in PAGE_FIELDS if not isinstance(page, dict) or key not in page]
        if missing:
            raise ResultsError(f"{path}: page {number} has no {', '.join(missing)} (expected {', '.join(PAGE_FIELDS)})")
        if not (folder / str(page["html"])).is_file():
            raise ResultsError(f"{path}: page {number}: {folder / str(page['html'])} is missing")
    return Gallery(folder, pages, fast)


def copy_gallery(gallery: Gallery, out_dir: Path) -> None:
    """Copy the gallery's folder to ``out_dir/gallery`` (nothing to do where it is that folder)."""
    target = out_dir / GALLERY
    if target.resolve() != gallery.folder.resolve():
        shutil.copytree(gallery.folder, target, dirs_exist_ok=True)


def gallery_blocks(gallery: Gallery) -> list:
    """A line per notebook, linking its page beside the report (with its run time or what stopped it)."""
    loops = "short closed loops (`qpbench gallery --fast`)" if gallery.fast else "the notebooks' full closed loops"
    blocks: list = [
        Text(
            f"The chapter notebooks of `examples/` as they ran, with {loops}: typeset QPs, the solve and "
            f"certificate in view, the exercises ([index]({GALLERY}/index.html)). Pages open offline."
        )
    ]
    for page in gallery.pages:
        state = f"stopped: {page['error']}" if page["error"] else f"ran in {float(page['seconds']):.1f} s"
        blocks.append(Text(f"[{page['title']}]({GALLERY}/{page['html']}): {state}."))
    return blocks
