"""Helpers shared by the command modules."""

from __future__ import annotations

import argparse

#: Help of ``--absolute`` (run, check, baseline save).
ABSOLUTE_HELP = ("judge residuals by absolute tolerances only (eps_rel = 0, qpbenchmark's convention; "
                 "profile names get the suffix -absolute); default: eps_abs + eps_rel * scale")


def positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return value
