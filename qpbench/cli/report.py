"""``qpbench report``: the HTML and Markdown report of what the experiments wrote."""

from __future__ import annotations

import argparse
import time

from .common import add_command, writable_dir


def cmd_report(args: argparse.Namespace) -> int:
    """Write ``index.html`` and ``report.md`` from the artefacts of the run directories."""
    from ..reports import build_report

    start = time.perf_counter()
    index, markdown = build_report(args.results, args.out)
    size = index.stat().st_size / 1e6
    print(f"wrote {index} ({size:.1f} MB, self-contained) and {markdown} in {time.perf_counter() - start:.1f} s")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``report``."""
    p = add_command(
        sub,
        "report",
        "self-contained HTML and Markdown report of what the experiments wrote",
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
        "--out", type=writable_dir, default="results/report", help="output directory (index.html, report.md, figures/)"
    )
