"""Command line: ``qpbench list | show | run | export | check | baseline | report | gallery | simulate |
claims | errata | verify-rnn | bench | sweep``.

One module per group of commands; each declares its commands with
:func:`~qpbench.cli.common.add_command` in ``add_parsers`` and imports what a command needs
only when it runs.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from importlib import metadata

from ..exceptions import QPBenchError
from . import book, regression, report, study, suite
from .common import HelpFormatter, add_output_options, configure_output

EXAMPLES = """examples:
  qpbench run --suite default --out results/default      # every solver, every profile
  qpbench report results/default --out results/report    # HTML and Markdown report
  qpbench check --solver daqp --chapter 4                 # exit 1 on an uncertified answer
  qpbench sweep studies/ch4_monte_carlo.toml              # closed loops over random obstacles
  qpbench COMMAND --help                                  # options, defaults and an example"""


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the ``qpbench`` command."""
    parser = argparse.ArgumentParser(
        prog="qpbench",
        description="Build, solve, certify and time the velocity-level QPs of redundant-arm control "
        "(the book's six chapters), with reference solvers and the book's RNNs.",
        epilog=EXAMPLES,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"qpbench {metadata.version('qpbench')}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (suite, regression, report, book, study):
        module.add_parsers(sub)
    for command in sub.choices.values():
        add_output_options(command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qpbench`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    configure_output(args)
    try:
        return args.func(args)
    except QPBenchError as error:
        print(f"qpbench: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`qpbench list | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
