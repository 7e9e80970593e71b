"""``qpbench report``: the HTML and Markdown report of what the experiments wrote; ``qpbench gallery``: the
chapter notebooks executed, as HTML pages for the report to link."""

from __future__ import annotations

import argparse
import time

from .common import add_command, writable_dir


def cmd_report(args: argparse.Namespace) -> int:
    """Write ``index.html``, ``report.md`` and ``findings.md`` from the artefacts of the run directories; exit 1 when
    a damaged artefact was left out (each named in one line)."""
    import sys

    from ..reports import build_report
    from ..reports.build import FINDINGS_FILE

    start = time.perf_counter()
    index, markdown, left_out = build_report(args.results, args.out)
    for line in left_out:
        print(f"qpbench report: left out {line}", file=sys.stderr)
    size = index.stat().st_size / 1e6
    findings = markdown.with_name(FINDINGS_FILE)
    print(
        f"wrote {index} ({size:.1f} MB, self-contained), {markdown} and {findings} "
        f"in {time.perf_counter() - start:.1f} s"
    )
    return 1 if left_out else 0


def cmd_gallery(args: argparse.Namespace) -> int:
    """Execute the chapter notebooks and write their pages to ``OUT/gallery``; exit 1 when one stopped on an
    error (each named in one line; its page shows the error)."""
    import importlib.util
    import sys
    from pathlib import Path

    from ..exceptions import QPBenchError

    needed = ("jupytext", "nbclient", "nbconvert", "ipykernel", "latex2mathml")
    missing = [name for name in needed if importlib.util.find_spec(name) is None]
    if missing:
        raise QPBenchError(f"gallery: {', '.join(missing)} not installed (pip install 'qpbench[teaching]')")
    from ..teaching.gallery import EXAMPLES, GALLERY, write_gallery

    start = time.perf_counter()
    examples = Path(args.examples) if args.examples else EXAMPLES
    pages = write_gallery(examples, Path(args.out), args.notebook, fast=args.fast)
    for page in pages:
        if page.error:
            print(f"qpbench gallery: {page.notebook} stopped: {page.error}", file=sys.stderr)
    failed = sum(page.error is not None for page in pages)
    print(
        f"wrote {Path(args.out) / GALLERY / 'index.html'}: {len(pages) - failed} of {len(pages)} notebooks ran "
        f"in {time.perf_counter() - start:.1f} s"
    )
    return 1 if failed else 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``report`` and ``gallery``."""
    p = add_command(
        sub,
        "report",
        "self-contained HTML and Markdown report of what the experiments wrote (exit 1: a damaged artefact "
        "was left out)",
        "qpbench report results/default --out results/report",
        cmd_report,
    )
    p.add_argument(
        "results",
        nargs="*",
        default=["results/default"],
        help="directories written by `qpbench run / claims / verify-rnn / simulate / errata --out DIR` "
        "(default: results/default)",
    )
    p.add_argument(
        "--out",
        type=writable_dir,
        default="results/report",
        help="output directory (index.html, report.md, figures/, findings.md)",
    )

    p = add_command(
        sub,
        "gallery",
        "execute the chapter notebooks and write them as offline HTML pages to OUT/gallery, which the report "
        "links (exit 1: a notebook stopped on an error; needs qpbench[teaching])",
        "qpbench gallery --out results/default",
        cmd_gallery,
    )
    p.add_argument(
        "--examples",
        help="folder of the notebooks (ch*_*.py, jupytext scripts; default: the checkout's examples/)",
    )
    p.add_argument(
        "--notebook",
        action="append",
        default=[],
        metavar="NAME",
        help="only this notebook (its file name's start, e.g. ch4; repeatable)",
    )
    p.add_argument("--fast", action="store_true", help="short closed loops (as the tests run them)")
    p.add_argument(
        "--out", type=writable_dir, default="results/default", help="run directory; the pages go to OUT/gallery"
    )
