"""``qpbench report``: the HTML and Markdown report of one or more runs."""

from __future__ import annotations

import argparse
import time

from .common import add_command, writable_dir


def cmd_report(args: argparse.Namespace) -> int:
    """Write ``index.html`` and ``report.md`` for the results of ``qpbench run``."""
    from ..reports import ReportOptions, build_report

    start = time.perf_counter()
    index, markdown = build_report(args.results, args.out, ReportOptions(args.quick, args.loop_solver, args.suite))
    size = index.stat().st_size / 1e6
    print(f"wrote {index} ({size:.1f} MB, self-contained) and {markdown} in {time.perf_counter() - start:.0f} s")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``report``."""
    p = add_command(
        sub,
        "report",
        "self-contained HTML and Markdown report of runs",
        "qpbench report results/default --out results/report",
        cmd_report,
    )
    p.add_argument(
        "results",
        nargs="*",
        default=["results/default"],
        help="run directories of `qpbench run` (default: results/default)",
    )
    p.add_argument(
        "--out", type=writable_dir, default="results/report", help="output directory (index.html, report.md, figures/)"
    )
    p.add_argument("--suite", default="default", help="suite the RNN curves and verdicts use")
    p.add_argument("--loop-solver", default="daqp", help="solver in the closed loops")
    p.add_argument("--quick", action="store_true", help="1 s closed loops, verdicts on 3 problems/chapter, no claims")
