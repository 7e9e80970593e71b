"""Runner: timing, certificate columns, resumable journal, parquet with environment, summary."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from qpbenchmark.shgeom import shgeom

from qpbench.results import JOURNAL, Journal, load_results, write_results
from qpbench.runner import RunConfig, run
from qpbench.solvers import QpsolversSolver, registry
from qpbench.summary import flagged, render_markdown, summarize


class CountingSolver(QpsolversSolver):
    """osqp that counts its calls."""

    calls = 0

    def solve(self, qp, profile):
        CountingSolver.calls += 1
        return super().solve(qp, profile)


class SloppySolver(QpsolversSolver):
    """Says solved, returns an answer off by 1e-3: the certificate must catch it."""

    def solve(self, qp, profile):
        result = super().solve(qp, profile)
        if result.found:
            result.x = result.x + 1e-3
        return result


@pytest.fixture
def custom_solvers(monkeypatch):
    monkeypatch.setitem(registry._REGISTERED, "counting", lambda: CountingSolver("osqp"))
    monkeypatch.setitem(registry._REGISTERED, "sloppy", lambda: SloppySolver("proxqp"))


def test_run_records_certified_results_and_resumes(tmp_path, default_suite, custom_solvers):
    problems = default_suite[:3]
    config = RunConfig(("daqp", "counting"), ("mid",), repeats=2, in_process=True)  # counts calls here
    CountingSolver.calls = 0
    journal = run(problems, config, tmp_path, progress=False)
    assert CountingSolver.calls == 3 * (1 + 2)  # warm-up + 2 timed solves per problem
    frame = journal.frame()
    assert len(frame) == 6 and frame["certified"].all()
    assert {"primal_residual.task", "primal_residual.obstacle", "complementarity.escape_velocity"} <= set(frame)
    assert (frame["wall_time_min"] <= frame["wall_time"]).all() and (frame["wall_time"] <= frame["wall_time_max"]).all()
    assert (frame["primal_distance"] < 1e-5).all()

    # Interrupted run: drop the last result and leave a half-written line, then resume.
    lines = (tmp_path / JOURNAL).read_text().splitlines()
    assert json.loads(lines[-1])["solver"] == "counting"
    (tmp_path / JOURNAL).write_text("\n".join(lines[:-1]) + '\n{"problem": "trunc')
    CountingSolver.calls = 0
    resumed = run(problems, config, tmp_path, progress=False)
    assert len(resumed.frame()) == 6 and len((tmp_path / JOURNAL).read_text().splitlines()) == 6
    assert CountingSolver.calls == 1 + 2  # only the lost result is redone


def test_journal_rejects_corruption_before_the_last_line(tmp_path):
    (tmp_path / JOURNAL).write_text('not json\n{"problem": "a", "solver": "b", "profile": "c"}\n')
    from qpbench.exceptions import ResultsError

    with pytest.raises(ResultsError, match="line 1"):
        Journal(tmp_path)


def test_parquet_carries_environment_and_loads_with_pandas(tmp_path, default_suite):
    journal = run(default_suite[:2], RunConfig(("quadprog",), ("low",), repeats=1), tmp_path, progress=False)
    path = write_results(journal.frame(), tmp_path)
    frame = pd.read_parquet(path)
    assert list(frame["problem"]) == [qp.problem_id for qp in default_suite[:2]]
    loaded = load_results(tmp_path)
    environment = loaded.attrs["environment"]
    assert environment["packages"]["quadprog"] and environment["cores"] >= 1
    assert json.loads((tmp_path / "environment.json").read_text())["python"] == environment["python"]


def test_summary_flags_solved_but_uncertified_answers(tmp_path, default_suite, custom_solvers):
    problems = [qp for qp in default_suite if qp.metadata.scenario == "ch4-single-obstacle"][:3]
    frame = run(problems, RunConfig(("proxqp", "sloppy"), ("mid",), repeats=1), tmp_path, progress=False).frame()
    summary = summarize(frame).set_index("solver")
    assert summary.loc["proxqp", "success_%"] == 100.0 and summary.loc["sloppy", "success_%"] == 0.0
    assert summary.loc["sloppy", "wrong"] == 3
    assert summary.loc["proxqp", "sgm_time"] == 1.0 and summary.loc["sloppy", "sgm_time"] > 1.0
    assert set(flagged(frame)["solver"]) == {"sloppy"}
    assert "primal_residual" in flagged(frame)["failed_fields"].iloc[0]
    assert "sloppy" in render_markdown(frame, {"packages": {}})


def test_shifted_geometric_mean_is_qpbenchmarks():
    values = np.array([1e-3, 2e-3, 10.0])
    assert shgeom(values, 10.0) == pytest.approx(np.exp(np.mean(np.log(values + 10.0))) - 10.0)


def _row(solver, problem, status, certified, wall_time=1e-3, **extra):
    return {
        "solver": solver,
        "problem": problem,
        "profile": "mid",
        "status": status,
        "certified": certified,
        "wall_time": wall_time,
        "primal_feasible": True,
        "convex": True,
        "reference_certified": True,
        **extra,
    }


def test_answers_count_as_correct_wrong_no_answer_or_unsupported():
    from qpbench.summary import classify_answers

    frame = pd.DataFrame(
        [
            _row("s", "ok", "solved", True),
            _row("s", "infeasible", "primal_infeasible", False, primal_feasible=False, reference_certified=False),
            _row("s", "feasible", "primal_infeasible", False),
            _row("s", "uncertified", "solved", False),
            _row("s", "limit", "max_iter", False),
            _row("s", "outside", "unsupported", False),
            _row("s", "concave", "solved", False, convex=False),
            _row("s", "unknown", "primal_infeasible", False, primal_feasible=None, reference_certified=False),
        ]
    )
    assert list(classify_answers(frame)) == [
        "correct",
        "correct",
        "wrong",
        "wrong",
        "no_answer",
        "unsupported",
        "unsupported",
        "no_answer",
    ]
    summary = summarize(frame).iloc[0]
    assert (summary["correct"], summary["wrong"], summary["no_answer"], summary["unsupported"]) == (2, 2, 2, 2)
    assert summary["success_%"] == pytest.approx(100 * 2 / 6)


def test_time_is_averaged_over_the_problems_a_solver_applies_to():
    frame = pd.DataFrame(
        [_row("all", p, "solved", True) for p in "abc"]
        + [_row("chapter", "a", "solved", True)]
        + [_row("chapter", p, "unsupported", False) for p in "bc"]
    )
    summary = summarize(frame).set_index("solver")
    assert summary.loc["chapter", "sgm_time"] == summary.loc["all", "sgm_time"] == 1.0
    assert summary.loc["chapter", "success_%"] == 100.0


def test_a_second_run_on_the_same_directory_is_refused(tmp_path, default_suite, capsys):
    from qpbench.cli import main
    from qpbench.exceptions import ResultsError
    from qpbench.results import locked

    with locked(tmp_path):
        with pytest.raises(ResultsError, match="another qpbench run is writing there"):
            run(default_suite[:1], RunConfig(("daqp",), ("mid",), repeats=1), tmp_path, progress=False)
        assert main(["run", "--solver", "daqp", "--profile", "mid", "--out", str(tmp_path), "--no-progress"]) == 2
    assert "another qpbench run" in capsys.readouterr().err
    assert len(run(default_suite[:1], RunConfig(("daqp",), ("mid",), repeats=1), tmp_path, progress=False).rows) == 1


def test_a_kill_during_journal_repair_leaves_the_journal_whole(tmp_path, monkeypatch):
    import os

    good = '{"problem": "a", "solver": "s", "profile": "mid"}\n{"problem": "b", "solver": "s", "profile": "mid"}\n'
    (tmp_path / JOURNAL).write_text(good + '{"problem": "trunc')
    before = (tmp_path / JOURNAL).read_bytes()

    def killed(*args):
        raise KeyboardInterrupt  # as if the process died before the repaired file took the journal's place

    monkeypatch.setattr(os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        Journal(tmp_path)
    assert (tmp_path / JOURNAL).read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [JOURNAL]  # no stray temporary file
    monkeypatch.undo()
    assert len(Journal(tmp_path).rows) == 2 and (tmp_path / JOURNAL).read_text() == good
