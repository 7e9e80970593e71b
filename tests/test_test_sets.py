"""qpbenchmark test sets as suites (``--suite FILE.py``): problems, known issues and timeouts honoured."""

from __future__ import annotations

import sys
import textwrap

import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.exceptions import SuiteError
from qpbench.suites import load_suite
from qpbench.test_sets import known_issues
from qpbench.tolerances import PROFILES

#: A test set as a qpbenchmark user writes one: two problems, a known issue, a known timeout.
TOY_SET = """
import numpy as np
import qpbenchmark


class ToySet(qpbenchmark.TestSet):
    @property
    def description(self):
        return "two toy problems"

    @property
    def title(self):
        return "Toy test set"

    @property
    def sparse_only(self):
        return False

    def __init__(self):
        super().__init__()
        self.known_solver_issues.add(("TOY1", "osqp"))
        self.known_solver_timeouts.update({("TOY2", "osqp", "*"): 60.0, ("TOY2", "daqp", "high_accuracy"): 60.0})

    def __iter__(self):
        yield qpbenchmark.Problem(np.eye(2), np.array([1.0, -1.0]), np.array([[1.0, 1.0]]), np.array([1.0]),
                                  None, None, None, None, name="TOY1")
        yield qpbenchmark.Problem(np.eye(3), np.ones(3), None, None, np.ones((1, 3)), np.array([1.0]),
                                  -np.ones(3), np.ones(3), name="TOY2")
"""


@pytest.fixture
def toy_set(tmp_path):
    path = tmp_path / "toy_set.py"
    path.write_text(textwrap.dedent(TOY_SET))
    return path


def test_a_test_set_file_is_a_suite_of_its_problems(toy_set):
    problems = load_suite(str(toy_set))
    assert [qp.problem_id for qp in problems] == ["TOY1", "TOY2"]
    assert problems[0].n_ineq == 1 and problems[1].n_eq == 1 and problems[1].lb is not None
    assert problems[0].metadata.description == "Toy test set: TOY1"


def test_known_issues_and_timeouts_say_why_a_solve_is_not_run(toy_set):
    known = known_issues(str(toy_set))
    assert "known issue of ToySet (toy_set.py)" in known.reason("TOY1", "osqp", PROFILES["mid"])
    assert "known to take 60 s > the 10 s limit" in known.reason("TOY2", "osqp", PROFILES["low"])  # '*': all
    assert known.reason("TOY2", "daqp", PROFILES["mid"]) is None  # its timeout is at high_accuracy only
    assert known.reason("TOY2", "daqp", PROFILES["high"].absolute()) is not None
    assert known.reason("TOY1", "daqp", PROFILES["mid"]) is None


def test_a_run_on_a_test_set_honours_and_reports_what_it_does_not_run(toy_set, tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--suite", str(toy_set), "--solver", "daqp", "--solver", "osqp", "--profile", "mid",
                 "--repeats", "1", "--in-process", "-q", "--out", str(out)]) == 0  # fmt: skip
    rows = pd.read_parquet(out / "results.parquet").set_index(["problem", "solver"])
    assert rows.loc[("TOY1", "osqp"), "status"] == "not_solved"
    assert rows.loc[("TOY1", "osqp"), "reason"].startswith("not run: a known issue of ToySet")
    assert rows.loc[("TOY2", "osqp"), "reason"].startswith("not run: known to take 60 s")
    assert rows.loc[("TOY1", "daqp"), "certified"] and rows.loc[("TOY2", "daqp"), "certified"]
    csv = pd.read_csv(out / "results.csv").set_index(["problem", "solver"])
    assert not csv.loc[("TOY1", "osqp"), "found"]  # as qpbenchmark records a skipped solve


def test_a_file_without_its_test_set_class_is_one_error_line(tmp_path, capsys):
    path = tmp_path / "my_set.py"
    path.write_text("class Other:\n    pass\n")
    with pytest.raises(SuiteError, match=r"my_set.py: no class 'MySet' \(qpbenchmark names a test set's class"):
        load_suite(str(path))
    broken = tmp_path / "broken_set.py"
    broken.write_text("raise RuntimeError('boom')\n")
    assert main(["list", "problems", "--suite", str(broken)]) == 2
    err = capsys.readouterr().err
    assert "broken_set.py: cannot load the test set (RuntimeError: boom)" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("        return iter([])", r"EmptySet holds no problem"),
        (
            "        yield qpbenchmark.Problem(np.ones((2, 3)), np.ones(2), *[None] * 6, name='X')",
            r"a problem of EmptySet is not a QP \(ProblemError: ",
        ),
    ],
    ids=["no problem", "not a QP"],
)
def test_a_test_set_without_valid_problems_is_one_error_line(tmp_path, capsys, body, message):
    source = TOY_SET.replace("class ToySet", "class EmptySet")
    source = source[: source.index("    def __iter__(self):")] + "    def __iter__(self):\n" + body + "\n"
    path = tmp_path / "empty_set.py"
    path.write_text(textwrap.dedent(source))
    with pytest.raises(SuiteError, match=message):
        load_suite(str(path))
    assert main(["list", "problems", "--suite", str(path)]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_a_test_set_that_subclasses_its_sibling_loads_as_qpbenchmark_loads_it(toy_set):
    """qpbenchmark's ``maros_meszaros_dense.py`` imports ``maros_meszaros`` from its own folder."""
    subset = toy_set.parent / "toy_subset.py"
    subset.write_text(
        textwrap.dedent(
            """
            from toy_set import ToySet


            class ToySubset(ToySet):
                def __iter__(self):
                    for problem in super().__iter__():
                        if problem.name == "TOY2":
                            yield problem
            """
        )
    )
    before = list(sys.path)
    assert [qp.problem_id for qp in load_suite(str(subset))] == ["TOY2"]
    assert sys.path == before  # the folder was on it for the import only
