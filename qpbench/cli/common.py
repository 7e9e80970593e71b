"""Helpers shared by the command modules."""

from __future__ import annotations

import argparse
import math

#: Help of ``--absolute`` (run, check, baseline save).
ABSOLUTE_HELP = ("judge residuals by absolute tolerances only (eps_rel = 0, qpbenchmark's convention; "
                 "profile names get the suffix -absolute); default: eps_abs + eps_rel * scale")


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {text}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return value


def add_execution_options(p: argparse.ArgumentParser) -> None:
    """``--in-process`` and ``--time-limit`` (run, check, baseline save)."""
    p.add_argument("--in-process", action="store_true",
                   help="solve in this process (faster start, no protection against a solver that hangs or crashes)")
    p.add_argument("--time-limit", type=positive_float, metavar="S",
                   help="time limit of one solve in seconds (default: the profile's, 10 s); the isolated worker "
                        "is killed after (1 + repeats) x this + 2 s")


def profile_from_args(args: argparse.Namespace, name: str):
    """The profile ``name`` with ``--absolute`` and ``--time-limit`` applied."""
    from ..tolerances import get_profile

    return get_profile(name, absolute=getattr(args, "absolute", False)).with_time_limit(args.time_limit)


def load_problems(suite: str) -> tuple[list, list[tuple[str, str]]]:
    """The problems of ``suite``; a file of a suite directory that is not a valid problem is skipped
    with one warning line on stderr (it is returned among the ``(file, reason)`` pairs)."""
    import sys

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
