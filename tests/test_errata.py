"""The errata ledger: every row's demonstration runs and finds what the ledger says."""

from __future__ import annotations

import pytest

from qpbench.cli import main
from qpbench.problems.experiments.errata import ERRATA, OUTCOMES


def test_the_ledger_lists_each_equation_once_with_its_command(capsys):
    keys = [e.key for e in ERRATA]
    assert len(keys) == len(set(keys)) and all(e.outcome in OUTCOMES for e in ERRATA)
    assert main(["errata"]) == 0
    out = capsys.readouterr().out
    assert all(e.command in out for e in ERRATA)


@pytest.mark.parametrize("erratum", ERRATA, ids=lambda e: e.key)
def test_each_demonstration_finds_what_the_ledger_says(erratum):
    demonstration = erratum.demonstrate(fast=True)
    assert demonstration.outcome == erratum.outcome, demonstration


def test_an_unknown_row_is_one_error_line(capsys):
    assert main(["errata", "--demo", "9.99", "--no-progress"]) == 2
    assert "no erratum '9.99'" in capsys.readouterr().err
    assert main(["errata", "--demo", "6.16", "--no-progress"]) == 0
    assert "undefined" in capsys.readouterr().out
