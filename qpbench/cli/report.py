"""``qpbench report``: the HTML and Markdown report of what the experiments wrote."""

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


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``report``."""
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
