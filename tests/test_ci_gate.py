"""The CI gate: JUnit and JSON verdicts, exit codes, baselines that know what they measured, the
paired speed check, the Python API and the pytest plugin."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from qpbench.cli import main
from qpbench.speed import estimate_ratio
from qpbench.testing import suite_problems

GOOD, SLOPPY = "examples.user_solver:PiqpViaQpsolvers", "examples.user_solver:Sloppy"
CHAPTER = ["--chapter", "2", "--no-progress", "--repeats", "1", "--rounds", "3"]


def test_junit_and_json_name_every_answer_and_each_failure_field_value_and_limit(tmp_path, capsys):
    junit, document = tmp_path / "check.xml", tmp_path / "check.json"
    args = ["check", "--solver", GOOD, "--solver", SLOPPY, *CHAPTER, "--junit", str(junit), "--json", str(document)]
    assert main(args) == 1
    out, err = capsys.readouterr()
    chapter_2 = len(suite_problems(chapters=(2,)))
    assert "FAIL examples.user_solver:Sloppy on ch2-" in out and f"2 solver(s) x {chapter_2} problems" in out
    assert "qpbench check" not in err  # one stream
    suite = ET.parse(junit).getroot()
    cases = suite.findall("testcase")
    assert suite.tag == "testsuite" and int(suite.get("tests")) == len(cases) == 2 * chapter_2
    failed = [c for c in cases if c.find("failure") is not None]
    assert int(suite.get("failures")) == len(failed) > 0
    assert {c.get("classname") for c in failed} == {SLOPPY}
    message = failed[0].find("failure").get("message")
    assert " = " in message and "(limit " in message
    assert all(c.get("name").endswith("[mid]") for c in cases)
    verdicts = json.loads(document.read_text())
    assert verdicts["verdict"] == "fail" and verdicts["exit_code"] == 1 and len(verdicts["cases"]) == 2 * chapter_2
    assert {f["solver"] for f in verdicts["findings"]} == {SLOPPY}
    assert {"field", "value", "limit"} <= set(verdicts["findings"][0])
    assert main(["check", "--solver", GOOD, *CHAPTER, "--json", str(document)]) == 0
    assert json.loads(document.read_text())["verdict"] == "pass"


@pytest.mark.parametrize("flag", ["--junit", "--json"])
def test_an_unwritable_verdict_file_is_refused_before_any_solve(tmp_path, capsys, flag):
    assert main(["check", "--solver", GOOD, *CHAPTER, flag, str(tmp_path / "no" / "such" / "dir.xml")]) == 2
    assert f"{flag} " in (err := capsys.readouterr().err) and "no directory" in err
    assert main(["check", "--solver", GOOD, *CHAPTER, flag, str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_bench_gate_refuses_bad_runs_and_a_suite_without_chapter_4(tmp_path, capsys, default_suite):
    from qpbench.io import save_qp

    for value in ("0", "1001", "99999999999999999999999"):
        with pytest.raises(SystemExit) as exit_:
            main(["bench", "gate", "--runs", value])
        assert exit_.value.code == 2 and "--runs: expected an integer from 1 to 1000" in capsys.readouterr().err
    qp = next(qp for qp in default_suite if qp.metadata.chapter == 2)
    save_qp(qp, tmp_path / qp.problem_id)
    assert main(["bench", "gate", "--suite", str(tmp_path), "--no-progress"]) == 2
    assert "has no chapter-4 problem" in capsys.readouterr().err
    assert main(["bench", "gate", "--solver", "daqp", "--no-progress"]) == 2
    assert "timed against daqp; name another solver" in capsys.readouterr().err
    assert main(["bench", "gate", "--solver", "no-such-solver", "--no-progress"]) == 2
    assert "no-such-solver" in capsys.readouterr().err


def test_a_baseline_records_what_it_measured_and_refuses_another_solver_set(tmp_path, capsys):
    path = tmp_path / "baseline.json"
    assert main(["baseline", "save", str(path), "--solver", GOOD, *CHAPTER]) == 0
    baseline = json.loads(path.read_text())
    assert baseline["solver_set"] == sorted([GOOD, "daqp"]) and baseline["rounds"] == 3
    assert {"suite_hash", "cpu", "qpbench_version", "chapters", "profile"} <= set(baseline)
    assert len(baseline["solvers"][GOOD]["ratios"]) == baseline["solvers"][GOOD]["certified"] > 0
    capsys.readouterr()
    assert main(["check", "--solver", GOOD, "--solver", "osqp", "--baseline", str(path), *CHAPTER]) == 2
    assert "was saved for solvers" in capsys.readouterr().err
    assert main(["check", "--solver", GOOD, "--baseline", str(path), *CHAPTER[:-1], "5"]) == 2
    assert "was saved for rounds 3, this check runs rounds 5" in capsys.readouterr().err
    junit = tmp_path / "check.xml"
    assert main(["check", "--solver", GOOD, "--baseline", str(path), *CHAPTER, "--junit", str(junit)]) == 0
    assert "against the baseline" in capsys.readouterr().out
    speed = [c for c in ET.parse(junit).getroot().findall("testcase") if c.get("name") == "speed [mid]"]
    assert [c.get("classname") for c in speed] == [GOOD] and speed[0].find("failure") is None


def test_a_failing_solver_is_not_baselined_unless_allowed(tmp_path, capsys):
    path = tmp_path / "baseline.json"
    assert main(["baseline", "save", str(path), "--solver", SLOPPY, *CHAPTER]) == 1
    assert "not written" in capsys.readouterr().out and not path.exists()
    assert main(["baseline", "save", str(path), "--solver", SLOPPY, *CHAPTER, "--allow-failing"]) == 0
    assert json.loads(path.read_text())["solvers"][SLOPPY]["certified"] == 0


@pytest.mark.parametrize(
    "where, text",
    [("dir", "is a directory"), ("missing", "no directory"), ("/proc/qpbench-baseline.json", "cannot write there")],
)
def test_a_baseline_destination_is_checked_before_any_solve(tmp_path, capsys, monkeypatch, where, text):
    import qpbench.check

    path = {"dir": str(tmp_path), "missing": str(tmp_path / "no" / "b.json")}.get(where, where)
    monkeypatch.setattr(qpbench.check, "collect_rows", lambda *a, **k: pytest.fail("solved before checking"))
    assert main(["baseline", "save", path, "--solver", GOOD, *CHAPTER]) == 2
    assert f"baseline {path}: {text}" in capsys.readouterr().err


def test_bad_rounds_are_one_error_line(capsys):
    for value in ("0", "1001", "99999999999999999999999", "many"):
        with pytest.raises(SystemExit) as exit_:
            main(["check", "--solver", GOOD, "--rounds", value])
        assert exit_.value.code == 2
        assert "--rounds: expected an integer from 1 to 1000" in capsys.readouterr().err


def test_the_bootstrap_interval_holds_the_ratio_and_is_reproducible():
    rng = np.random.default_rng(0)
    ratios = {f"p{i}": float(r) for i, r in enumerate(np.exp(rng.normal(0.0, 0.1, 40)))}
    estimate = estimate_ratio(ratios, rounds=5)
    assert estimate.low < estimate.ratio < estimate.high and estimate == estimate_ratio(ratios, rounds=5)
    assert estimate.high / estimate.low < 1.2  # 40 problems of 10 % spread
    assert np.isnan(estimate_ratio({}, rounds=5).ratio)


def test_a_slowed_solver_fails_the_speed_check_and_the_unchanged_one_passes(default_suite):
    """The gate's experiment in miniature: bench gate's Slowed stand-in, 3x, on chapter 2."""
    from qpbench.baseline import describe_measurement, make_baseline, measure_ratios
    from qpbench.bench.gate import Slowed
    from qpbench.check import run_checks
    from qpbench.solvers import get_solver
    from qpbench.tolerances import PROFILES

    problems = [qp for qp in default_suite if qp.metadata.chapter == 2][:10]
    solver, anchor = get_solver("osqp"), get_solver("daqp")
    rows = run_checks(problems, {"osqp": solver, "daqp": anchor}, PROFILES["mid"], in_process=True).rows
    estimates = measure_ratios(rows, problems, {"osqp": solver}, anchor, PROFILES["mid"], rounds=5)
    measurement = describe_measurement("default", problems, PROFILES["mid"], ["osqp"], [2], None, 5)
    baseline = make_baseline(rows, estimates, measurement)
    for candidate, passes in ((solver, True), (Slowed(solver, 3.0), False)):
        outcome = run_checks(problems, {"osqp": candidate}, PROFILES["mid"], baseline=baseline, rounds=5,
                             in_process=True)  # fmt: skip
        assert outcome.passed == passes, outcome.slowdowns["osqp"]
    assert outcome.findings[0].field == "time ratio to daqp / baseline's"


def test_the_pytest_plugin_parametrises_per_problem_and_hides_qpbench_frames(pytester, monkeypatch):
    from pathlib import Path

    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).resolve().parents[1]))  # examples/
    pytester.makepyfile(
        """
        import pytest
        from qpbench.testing import assert_certified
        from examples.user_solver import PiqpViaQpsolvers, Sloppy

        @pytest.mark.qpbench_problems(chapters=(2,), ids=("ch2-circle-t00.500", "ch2-random-00"))
        def test_good(qpbench_problem, qpbench_profile):
            assert_certified(PiqpViaQpsolvers(), [qpbench_problem], profile=qpbench_profile)

        @pytest.mark.qpbench_problems(ids=("ch2-circle-t00.500",))
        def test_sloppy(qpbench_problem):
            assert_certified(Sloppy(), [qpbench_problem])
        """
    )
    pytester.makepyfile(
        test_misspelt="""
        import pytest

        @pytest.mark.qpbench_problems(chapter=4)
        def test_misspelt(qpbench_problem):
            pass
        """,
        test_empty="""
        import pytest

        @pytest.mark.qpbench_problems(chapters=(99,))
        def test_nothing(qpbench_problem):
            pass
        """,
        test_no_suite="""
        import pytest

        @pytest.mark.qpbench_problems(suite="no-such-suite")
        def test_nothing(qpbench_problem):
            pass
        """,
    )
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-v", "--continue-on-collection-errors")
    result.stdout.fnmatch_lines(["*test_good?ch2-circle-t00.500? PASSED*", "*test_good?ch2-random-00? PASSED*"])
    result.stdout.fnmatch_lines(["*sloppy-piqp: 3 failed check(s) at profile mid*", "*primal_residual = *(limit*"])
    result.stdout.fnmatch_lines(["*unknown argument(s)*chapter*takes suite, chapters, ids*"])
    result.stdout.fnmatch_lines(["*qpbench_problems(chapters=(99,)) selects no problem*"])
    result.stdout.fnmatch_lines(["*qpbench_problems: unknown suite 'no-such-suite'*"])
    assert "SKIPPED" not in result.stdout.str()
    assert "qpbench/testing.py" not in result.stdout.str()
