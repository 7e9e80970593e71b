"""What the command line prints: quick help, -q/-v, captured solver banners, 100-column tables,
the --chapter/--problem selection."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.summary import TERMINAL_WIDTH, terminal_table

HEAVY = ("pandas", "scipy", "cvxpy", "qpsolvers", "pinocchio", "numba", "matplotlib", "qpbench.problems", "qpbench.rnn")


def test_help_imports_nothing_heavy():
    code = (
        "import sys; from qpbench.cli import build_parser; build_parser(); "
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == "[]"  # so that `qpbench --help` answers at once


@pytest.mark.parametrize("command", ["run", "check", "simulate", "report", "list", "errata", "verify-rnn"])
def test_every_command_has_an_example_and_shows_defaults(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    assert "example:\n  qpbench " + command.split("-")[0] in text
    assert "-q, --quiet" in text and "-v, --verbose" in text
    if command in ("run", "check"):
        assert "(default: 5)" in text  # one default number of repeats everywhere


def test_solver_banners_are_captured_and_shown_with_vv(capfd):
    args = ["check", "--solver", "tests.faulty_solvers:Chatty", "--chapter", "2", "--repeats", "1", "--in-process"]
    assert main(args) == 0
    out, err = capfd.readouterr()
    assert "chatty" not in out + err  # qpbench's output stays readable
    assert main([*args, "-vv"]) == 0
    out, err = capfd.readouterr()
    assert "chatty" not in out
    assert "chatty banner on fd 1" in err and "chatty banner on fd 2" in err and "via print" in err


def test_quiet_prints_no_progress_and_verbose_counts(capsys):
    from qpbench import progress

    main(["list", "suites", "-q"])
    assert progress._enabled is False
    main(["list", "suites"])
    assert progress._enabled is True


def test_terminal_tables_fit_100_columns_and_say_what_was_cut():
    wide = pd.DataFrame(
        {"problem": ["ch4-single-obstacle-t00.000"], "reason": ["x" * 300], **{f"c{i}": [1.5] for i in range(3)}}
    )
    text = terminal_table(wide, full="summary.md")
    assert max(len(line) for line in text.splitlines()) <= TERMINAL_WIDTH
    assert "ch4-single-obstacle-t00.000" in text  # the first column is never cut
    assert "full table: summary.md" in text
    narrow = pd.DataFrame({"a": [1, 2]})
    assert terminal_table(narrow) == narrow.to_markdown(index=False, floatfmt=".3g")


def test_commands_print_within_100_columns(capsys, default_suite):
    for args in (["list"], ["errata"], ["show", "ch4-single-obstacle-t00.600"]):
        assert main(args) == 0
        wide = [line for line in capsys.readouterr().out.splitlines() if len(line) > TERMINAL_WIDTH]
        assert not wide, (args, wide[:2])


def test_run_takes_chapter_and_problem(tmp_path, default_suite, capsys):
    common = ["run", "--solver", "daqp", "--profile", "mid", "--repeats", "1", "--in-process", "-q"]
    assert main([*common, "--chapter", "3", "--out", str(tmp_path / "ch3")]) == 0
    rows = pd.read_parquet(tmp_path / "ch3" / "results.parquet")
    assert set(rows["problem"]) == {qp.problem_id for qp in default_suite if qp.metadata.chapter == 3}
    one = "ch4-single-obstacle-t00.600"
    assert main([*common, "--chapter", "4", "--problem", one, "--out", str(tmp_path / "one")]) == 0
    assert set(pd.read_parquet(tmp_path / "one" / "results.parquet")["problem"]) == {one}
    assert main([*common, "--chapter", "3", "--problem", one, "--out", str(tmp_path / "none")]) == 2
    assert "is in chapter(s) [3] and problem(s)" in capsys.readouterr().err  # both filters apply


def test_unknown_problem_is_one_error_line(tmp_path, capsys, default_suite):
    assert main(["run", "--solver", "daqp", "--problem", "no-such-problem", "--out", str(tmp_path), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qpbench: error: no problem no-such-problem in suite 'default'")
    assert not (tmp_path / "results.parquet").exists()
