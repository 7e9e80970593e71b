"""Regression checks: `qpbench check`, baselines, the pytest helper, user solvers as module:callable."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from qpbench.check import Finding, check_rows
from qpbench.cli import main
from qpbench.solvers import get_solver
from qpbench.testing import assert_certified, check_solver, suite_problems
from qpbench.tolerances import PROFILES

GOOD, SLOPPY = "examples.user_solver:PiqpViaQpsolvers", "examples.user_solver:Sloppy"
CHAPTER = ["--chapter", "2", "--no-progress", "--repeats", "1"]


def test_check_passes_a_good_user_solver_and_fails_a_broken_one_naming_problem_and_field(capsys):
    assert main(["check", "--solver", GOOD, *CHAPTER]) == 0
    assert "all passed" in capsys.readouterr().out
    assert main(["check", "--solver", SLOPPY, *CHAPTER]) == 1
    out = capsys.readouterr().out
    assert f"FAIL {SLOPPY} on ch2-" in out and "primal_residual" in out  # rows carry the name asked for


def test_a_user_solver_that_cannot_be_loaded_is_one_error_line(capsys):
    assert main(["check", "--solver", "no_such_module:Solver", *CHAPTER]) == 2
    assert "cannot import module 'no_such_module'" in capsys.readouterr().err
    assert main(["check", "--solver", "examples.user_solver:Missing", *CHAPTER]) == 2
    assert "has no attribute 'Missing'" in capsys.readouterr().err


def test_baseline_saved_then_checked_and_a_worse_time_ratio_fails(tmp_path, capsys):
    path = tmp_path / "baseline.json"
    assert main(["baseline", "save", str(path), "--solver", GOOD, *CHAPTER]) == 0
    baseline = json.loads(path.read_text())
    assert baseline["anchor"] == "daqp" and baseline["solvers"][GOOD]["time_ratio"] > 0
    assert main(["check", "--solver", GOOD, "--baseline", str(path), "--max-slowdown", "100", *CHAPTER]) == 0
    ratios = baseline["solvers"][GOOD]["ratios"]
    baseline["solvers"][GOOD]["ratios"] = {p: r / 1000.0 for p, r in ratios.items()}  # as if 1000 x faster then
    path.write_text(json.dumps(baseline))
    capsys.readouterr()
    assert main(["check", "--solver", GOOD, "--baseline", str(path), *CHAPTER]) == 1
    out = capsys.readouterr().out
    assert "time ratio to daqp" in out and f"{len(ratios)} problems" in out


def test_a_malformed_baseline_is_an_error(tmp_path, capsys):
    path = tmp_path / "baseline.json"
    path.write_text("{}")
    assert main(["check", "--solver", GOOD, "--baseline", str(path), *CHAPTER]) == 2
    assert "expected a qpbench baseline" in capsys.readouterr().err


def test_pytest_helper_the_way_a_user_calls_it():
    from examples.user_solver import PiqpViaQpsolvers, Sloppy

    problems = suite_problems(chapters=(4,))[:6]
    assert_certified(PiqpViaQpsolvers(), problems=problems)
    with pytest.raises(AssertionError, match="sloppy-piqp on ch4-"):
        assert_certified(Sloppy(), problems=problems)
    assert check_solver("rnn-generic", problems=problems) == []


def test_rnn_farther_than_the_profile_distance_from_a_unique_optimum_fails():
    row = {
        "solver": "rnn-x",
        "problem": "p",
        "status": "solved",
        "failed_fields": "",
        "unique_optimum": True,
        "reference_certified": True,
        "primal_distance": 1e-3,
        "reason": "",
        "objective_gap": 0.0,
        "objective": 1.0,
    }
    rows = pd.DataFrame([row, {**row, "problem": "q", "unique_optimum": False}, {**row, "solver": "osqp"}])
    findings = check_rows(rows, PROFILES["mid"], against_reference={"rnn-x"})
    assert findings == [Finding("rnn-x", "p", "primal_distance", "0.001", "0.0001")]


def test_user_solver_object_keeps_its_own_name():
    solver = get_solver(GOOD)
    qp = suite_problems(chapters=(4,))[0]
    result = solver.solve(qp, PROFILES["mid"])
    assert solver.name == result.solver == "my-piqp" and result.problem is qp and np.all(np.isfinite(result.x))


def test_the_anchor_added_for_a_baseline_is_timed_not_checked(tmp_path):
    from qpbench.check import run_checks

    problems = suite_problems(chapters=(6,))  # where DAQP itself fails certificates
    baseline = {"anchor": "daqp", "solvers": {}}
    outcome = run_checks(problems, {"my-piqp": get_solver(GOOD)}, PROFILES["mid"], baseline=baseline)
    rows, findings = outcome.rows, outcome.findings
    assert (rows["solver"] == "daqp").sum() == len(problems)  # timed beside the checked solver
    assert all(f.solver != "daqp" for f in findings)


def test_a_baseline_saved_for_another_profile_or_chapter_set_is_refused(tmp_path, capsys):
    path = tmp_path / "baseline.json"
    assert main(["baseline", "save", str(path), "--solver", GOOD, *CHAPTER]) == 0
    assert json.loads(path.read_text())["chapters"] == [2]
    capsys.readouterr()
    assert main(["check", "--solver", GOOD, "--baseline", str(path), "--chapter", "4", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "was saved for chapters [2], this check runs chapters [4]" in err
    assert main(["check", "--solver", GOOD, "--baseline", str(path), "--profile", "low", *CHAPTER]) == 2
    assert "was saved for profile mid, this check runs profile low" in capsys.readouterr().err
    assert main(["check", "--solver", GOOD, "--baseline", str(path), "--absolute", *CHAPTER]) == 2
    assert "runs profile mid-absolute" in capsys.readouterr().err


def test_unsupported_is_not_a_failure(default_suite):
    from qpbench.check import run_checks

    problems = [qp for qp in default_suite if qp.metadata.chapter == 2][:2]
    problems += [qp for qp in default_suite if qp.metadata.chapter == 4][:2]
    outcome = run_checks(problems, {"rnn-ch4-printed": get_solver("rnn-ch4-printed")}, PROFILES["mid"])
    rows, findings = outcome.rows, outcome.findings
    assert (rows["status"] == "unsupported").sum() == 2
    assert findings == []
