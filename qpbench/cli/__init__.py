"""Command line: ``qpbench list | show | run | check | baseline | report | export | simulate | claims | verify-rnn | bench``.

One module per group of commands; each registers its sub-commands with ``add_parsers``.
"""

from __future__ import annotations

import argparse
import sys
from importlib import metadata
from typing import Sequence

from ..exceptions import QPBenchError
from . import book, regression, report, suite


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the ``qpbench`` command."""
    parser = argparse.ArgumentParser(
        prog="qpbench",
        description="Build, solve, certify and time the velocity-level QPs of redundant-arm control "
                    "(the book's six chapters), with reference solvers and the book's RNNs.",
    )
    parser.add_argument("--version", action="version", version=f"qpbench {metadata.version('qpbench')}")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in (suite, regression, report, book):
        module.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qpbench`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except QPBenchError as error:
        print(f"qpbench: error: {error}", file=sys.stderr)
        return 2
