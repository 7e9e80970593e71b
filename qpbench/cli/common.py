"""Helpers shared by the command modules: one way to declare a command, its options and types.

Nothing heavy is imported here or at the top of a command module (the commands import what
they need when they run), so that ``qpbench --help`` answers in a fraction of a second.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
from collections.abc import Callable

from ..defaults import DEFAULT_PROFILE, DEFAULT_REPEATS, MAX_REPEATS
from ..tolerances import PROFILES


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help with each option's default where it has one, and the example epilog kept as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            action.default not in (None, False, argparse.SUPPRESS, [])
            and "%(default)" not in text
            and action.option_strings
        ):
            text += " (default: %(default)s)"
        return text


#: What ``--suite`` takes, in every command that has it.
SUITE_HELP = "suite name (`qpbench list suites`), a directory of .npz and .mat files, or a qpbenchmark test set FILE.py"


def say(text: str, indent: int = 2) -> None:
    """Print ``text`` wrapped to the terminal width, continuation lines indented."""
    import textwrap

    from ..summary import TERMINAL_WIDTH

    print(textwrap.fill(text, width=TERMINAL_WIDTH, subsequent_indent=" " * indent, break_on_hyphens=False))


def add_command(
    sub: argparse._SubParsersAction, name: str, summary: str, example: str, func: Callable[[argparse.Namespace], int]
) -> argparse.ArgumentParser:
    """Declare the command ``name``: its one-line ``summary``, an ``example`` line and its function."""
    parser = sub.add_parser(
        name, help=summary, description=summary, epilog=f"example:\n  {example}", formatter_class=HelpFormatter
    )
    parser.set_defaults(func=func)
    return parser


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """``-v``, ``-q`` and ``--no-progress``, which every command takes."""
    group = parser.add_argument_group("output")
    group.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="more messages on stderr (-v: info, -vv: debug, solver output included)",
    )
    group.add_argument("-q", "--quiet", action="store_true", help="no progress bars; warnings and errors only")
    group.add_argument("--no-progress", action="store_true", help="no progress bars")


class _StderrHandler(logging.StreamHandler):
    """A log handler that writes to ``sys.stderr`` as it is at each message (tests replace it)."""

    @property  # type: ignore[override]
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def configure_output(args: argparse.Namespace) -> None:
    """Log level and progress bars of this process, from ``-v`` / ``-q`` / ``--no-progress``."""
    from ..progress import set_progress

    level = logging.ERROR if args.quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)]
    logger = logging.getLogger("qpbench")
    logger.setLevel(level)
    logger.propagate = False  # qpbench's messages once, here (qpbenchmark gives the root logger a handler)
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("qpbench: %(levelname)s: %(message)s"))
        logger.addHandler(handler)
    args.no_progress = args.no_progress or args.quiet
    set_progress(not args.no_progress)


def add_profile_option(p: argparse.ArgumentParser, help: str = "accuracy profile") -> None:
    """``--profile`` with the one default profile."""
    p.add_argument("--profile", choices=list(PROFILES), default=DEFAULT_PROFILE, help=help)


def add_repeats_option(p: argparse.ArgumentParser) -> None:
    """``--repeats`` with the one default number of timed solves."""
    p.add_argument(
        "--repeats",
        type=bounded_int(1, MAX_REPEATS, f"a positive integer (at most {MAX_REPEATS})"),
        default=DEFAULT_REPEATS,
        help="timed solves per result, after one warm-up solve (their median is reported)",
    )


def add_selection_options(p: argparse.ArgumentParser) -> None:
    """``--suite``, ``--chapter`` and ``--problem``: which problems a command takes (both filters apply)."""
    p.add_argument(
        "--suite",
        default="default",
        help=SUITE_HELP,
    )
    p.add_argument("--chapter", type=int, action="append", metavar="N", help="only chapter N's problems (repeat)")
    p.add_argument("--problem", action="append", metavar="ID", help="only the problem ID (repeat)")


def selected_problems(args: argparse.Namespace) -> tuple[list, list[tuple[str, str]]]:
    """The problems that ``--suite``, ``--chapter`` and ``--problem`` select, and the invalid files.

    Raises
    ------
    QPBenchError
        If the selection is empty, or names a problem the suite does not have.
    """
    from ..exceptions import ProblemNotFound

    problems, invalid = load_problems(args.suite)
    chapters, ids = getattr(args, "chapter", None), getattr(args, "problem", None)
    if ids:
        missing = sorted(set(ids) - {qp.problem_id for qp in problems})
        if missing:
            raise ProblemNotFound(f"no problem {', '.join(missing)} in suite '{args.suite}' (see `qpbench list`)")
    chosen = [
        qp for qp in problems if (not chapters or qp.metadata.chapter in chapters) and (not ids or qp.problem_id in ids)
    ]
    if not chosen:
        asked = (
            (f"chapter(s) {chapters}" if chapters else "")
            + (" and " if chapters and ids else "")
            + (f"problem(s) {ids}" if ids else "")
        )
        raise ProblemNotFound(f"no problem of suite '{args.suite}' is in {asked}")
    return chosen, invalid


#: Help of ``--absolute`` (run, check, baseline save).
ABSOLUTE_HELP = (
    "judge residuals by absolute tolerances only (eps_rel = 0, qpbenchmark's convention; "
    "profile names get the suffix -absolute); default: eps_abs + eps_rel * scale"
)


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {text}")
    return value


def _integer_at_least(minimum: int, name: str) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``, refused with ``expected NAME``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {name}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected {name}, got {text}")
        return value

    parse.__name__ = name.replace(" ", "_")
    return parse


#: An integer >= 1 (argparse type).
positive_int = _integer_at_least(1, "a positive integer")


def bounded_int(minimum: int, maximum: int, name: str) -> Callable[[str], int]:
    """An argparse type: an integer from ``minimum`` to ``maximum``, refused with ``expected NAME``."""
    at_least = _integer_at_least(minimum, name)

    def parse(text: str) -> int:
        value = at_least(text)
        if value > maximum:
            raise argparse.ArgumentTypeError(f"expected {name}, got {text}")
        return value

    parse.__name__ = name.replace(" ", "_")
    return parse


#: An integer >= 0 (argparse type).
nonnegative_int = _integer_at_least(0, "an integer >= 0")


def add_execution_options(p: argparse.ArgumentParser) -> None:
    """``--in-process`` and ``--time-limit`` (run, check, baseline save)."""
    p.add_argument(
        "--in-process",
        action="store_true",
        help="solve in this process (faster start, no protection against a solver that hangs or crashes)",
    )
    p.add_argument(
        "--time-limit",
        type=positive_float,
        metavar="S",
        help="time limit of one solve in seconds (default: the profile's, 10 s); the isolated worker "
        "is killed after (1 + repeats) x this + 2 s",
    )


def add_cluster_options(p: argparse.ArgumentParser, what: str = "solve", serial: str = "") -> None:
    """``--workers N`` and ``--scheduler ADDRESS`` (:mod:`qpbench.distributed`); ``serial`` (a help
    text) lets ``--workers 0`` mean: in this process."""
    p.add_argument(
        "--workers",
        type=nonnegative_int if serial else positive_int,
        metavar="N",
        help=f"{what} on a local Dask cluster of N single-threaded worker processes (at most one per core)"
        + (f"; 0: {serial}" if serial else ""),
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help=f"{what} on the Dask cluster of this scheduler (tcp://host:8786); see the README",
    )


def check_engine(args: argparse.Namespace) -> None:
    """Refuse ``--workers``/``--scheduler``/``--in-process`` together, and more workers than cores.

    Raises
    ------
    QPBenchError
        Naming the options that conflict, or the number of cores.
    """
    import os

    from ..exceptions import QPBenchError

    if args.scheduler is not None and not args.scheduler.strip():
        raise QPBenchError(f"--scheduler {args.scheduler!r}: expected the scheduler's address, e.g. tcp://host:8786")
    chosen = [
        flag
        for flag, value in (
            ("--in-process", getattr(args, "in_process", False)),
            ("--workers", args.workers is not None),
            ("--scheduler", args.scheduler is not None),
        )
        if value
    ]
    if len(chosen) > 1:
        raise QPBenchError(f"{' and '.join(chosen)} exclude each other: solve in one place")
    cores = os.cpu_count() or 1
    if args.workers and args.workers > cores:
        raise QPBenchError(
            f"--workers {args.workers}: this machine has {cores} cores, and a time is honest only "
            "with at most one busy worker per core"
        )


def profile_from_args(args: argparse.Namespace, name: str):
    """The profile ``name`` with ``--absolute`` and ``--time-limit`` applied."""
    from ..tolerances import get_profile

    return get_profile(name, absolute=getattr(args, "absolute", False)).with_time_limit(args.time_limit)


def load_problems(suite: str) -> tuple[list, list[tuple[str, str]]]:
    """The problems of ``suite``; a file of a suite directory that is not a valid problem is skipped
    with one warning line on stderr (it is returned among the ``(file, reason)`` pairs)."""
    from ..suites import load_suite

    invalid: list[tuple[str, str]] = []
    problems = load_suite(suite, invalid=invalid)
    for name, reason in invalid:
        print(f"qpbench: warning: skipped {name}: {reason}", file=sys.stderr)
    return problems, invalid


def writable_dir(text: str):
    """An output directory (argparse type): created if missing, refused if it cannot be written."""
    import os
    import tempfile
    from pathlib import Path

    path = Path(text)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except FileExistsError:
        raise argparse.ArgumentTypeError(f"{text} exists and is not a directory") from None
    except NotADirectoryError:
        raise argparse.ArgumentTypeError(f"{text}: a part of the path is a file, not a directory") from None
    except OSError as error:
        raise argparse.ArgumentTypeError(f"{text} cannot be written ({error.strerror or error})") from None
    if not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text} cannot be written")
    return path
