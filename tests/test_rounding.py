"""Verdicts that know their own resolution: rounding bounds, ``unresolved``, and exact arithmetic.

The QPs here are built so that the certificate's terms cancel: stationarity and feasibility
hold exactly in rational arithmetic (``x = -q - A^T y`` with a dyadic ``y``), so every exact
field is 0, while binary64 sums terms of ~1e8 and rounds them to ~1e-8.
"""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest

from qpbench import exact
from qpbench.certificate import compute_certificate
from qpbench.cli import main
from qpbench.exact import compute_exact_fields
from qpbench.io import save_qp
from qpbench.qp import QP
from qpbench.results import Journal
from qpbench.rounding import FIELDS
from qpbench.timing import incorrect_answers
from qpbench.tolerances import PROFILES

HIGH_ABSOLUTE = PROFILES["high"].absolute()


def cancelling_qp() -> tuple[QP, np.ndarray, np.ndarray]:
    """``min 1/2 |x|^2 + q^T x  s.t.  x_1 + x_2 = b`` with its exact optimum ``(x, y)``; the
    duality gap sums ``x^T x ~ 2e8`` and ``q^T x ~ -2e8``."""
    q = np.array([-10000.123456789, 9999.987654321])
    y = np.array([0.5])
    x = -q - y  # exact: 0.5 is a multiple of q's last bit
    A = np.array([[1.0, 1.0]])
    return QP(np.eye(2), q, A=A, b=A @ x), x, y  # b: a difference of nearby numbers, exact


def test_a_gap_of_cancelling_terms_is_unresolved_at_high_accuracy_and_exactly_zero():
    qp, x, y = cancelling_qp()
    cert = compute_certificate(qp, x, y, np.zeros(0), np.zeros(0))
    fields = compute_exact_fields(qp, x, y, None, None)
    assert all(value == 0 for value in fields.values())  # the exact optimum
    assert cert.bounds["duality_gap"] > 1e-8  # terms of ~1e8 times the unit roundoff
    assert abs(cert.duality_gap) <= cert.bounds["duality_gap"]
    assert [name for name, *_ in cert.unresolved(HIGH_ABSOLUTE)] == ["duality_gap"]
    assert cert.violations(HIGH_ABSOLUTE) == [] and not cert.passes(HIGH_ABSOLUTE)
    assert cert.passes(PROFILES["low"].absolute())  # 1e-3 is far above the rounding: decided


def test_a_wrong_answer_still_fails_beyond_its_rounding():
    qp, x, y = cancelling_qp()
    cert = compute_certificate(qp, x + 1e-3, y, np.zeros(0), np.zeros(0))
    assert "primal_residual" in cert.failures(HIGH_ABSOLUTE)
    assert cert.primal_residual - cert.bounds["primal_residual"] > HIGH_ABSOLUTE.primal


def _random_case(rng: np.random.Generator, n: int = 6, m_e: int = 2, m_i: int = 4):
    """A QP and a candidate (not optimal) whose entries span 1e-4 to 1e6, inequalities, box, duals."""

    def wide(*shape):
        return rng.standard_normal(shape) * 10.0 ** rng.integers(-4, 7, size=shape)

    M = wide(n, n)
    qp = QP(M @ M.T, wide(n), G=wide(m_i, n), h=wide(m_i), A=wide(m_e, n), b=wide(m_e),
            lb=np.where(rng.random(n) < 0.3, -np.inf, -np.abs(wide(n))), ub=np.abs(wide(n)))  # fmt: skip
    return qp, wide(n), wide(m_e), np.abs(wide(m_i)), wide(n)


@pytest.mark.parametrize("seed", range(20))
def test_every_binary64_field_is_within_its_bound_of_the_exact_value(seed):
    qp, x, y, z, z_box = _random_case(np.random.default_rng(seed))
    cert = compute_certificate(qp, x, y, z, z_box)
    fields = compute_exact_fields(qp, x, y, z, z_box)
    assert set(fields) == set(FIELDS)
    for name in FIELDS:
        error = abs(Fraction(getattr(cert, name)) - fields[name])
        assert error <= Fraction(cert.bounds[name]), (name, float(error), cert.bounds[name])


def test_a_primal_only_candidate_has_an_exact_primal_residual_only():
    qp, x, *_ = _random_case(np.random.default_rng(0))
    assert set(compute_exact_fields(qp, x, None, None, None)) == {"primal_residual"}


def test_exact_arithmetic_refuses_a_problem_too_large_and_a_nan(monkeypatch):
    qp, x, y = cancelling_qp()
    with pytest.raises(exact.ProblemError, match="x: has a NaN"):
        compute_exact_fields(qp, np.array([np.nan, 0.0]), y, None, None)
    monkeypatch.setattr(exact, "EXACT_TERMS", 2)
    with pytest.raises(exact.ProblemError, match="size: 4 nonzeros in P, A and G; exact arithmetic takes at most 2"):
        compute_exact_fields(qp, x, y, None, None)


@pytest.fixture(scope="module")
def cancelling_run(tmp_path_factory):
    """A run of DAQP on the cancelling QP at high accuracy, absolute (qpbenchmark's convention)."""
    root = tmp_path_factory.mktemp("cancelling")
    save_qp(cancelling_qp()[0], root / "suite" / "cancel.npz")
    args = ["run", "--suite", str(root / "suite"), "--solver", "daqp", "--profile", "high", "--absolute"]
    assert main([*args, "--out", str(root / "run"), "--repeats", "1", "--no-progress", "--in-process"]) == 0
    return root


def test_a_run_counts_the_answer_unresolved_and_says_why(cancelling_run, capsys):
    journal = Journal(cancelling_run / "run", read_only=True)
    frame = journal.frame()
    assert "answer" not in frame  # the answers stay in the journal
    row = frame.iloc[0]
    assert row["status"] == "solved" and not row["certified"] and row["unresolved_fields"] == "duality_gap"
    why = incorrect_answers(frame)
    assert list(why["outcome"]) == ["unresolved"]
    assert why["why"][0].startswith("unresolved at this tolerance: duality_gap = ")
    stored = journal.answers(row["problem"])[0]["answer"]
    assert len(stored["x"]) == 2 and stored["z"] == [] and stored["z_box"] == []


def test_show_exact_decides_what_rounding_left_unresolved(cancelling_run, capsys):
    suite, run = str(cancelling_run / "suite"), str(cancelling_run / "run")
    problem = Journal(run, read_only=True).frame()["problem"][0]
    assert main(["show", problem, "--suite", suite, "--exact", run]) == 0
    out = capsys.readouterr().out
    gap = next(line for line in out.splitlines() if line.startswith("| duality_gap"))
    assert "| unresolved" in gap and gap.rstrip().endswith("| pass      |")
    assert "decided exactly: 1 pass, 0 fail" in out


@pytest.mark.parametrize(
    "where, text",
    [
        ("missing", "no results.jsonl there"),
        ("suite", "no results.jsonl there"),
        ("empty-run", "no stored answer to"),
    ],
)
def test_show_exact_with_no_answer_to_read_is_one_error_line(cancelling_run, tmp_path, capsys, where, text):
    suite = str(cancelling_run / "suite")
    problem = Journal(cancelling_run / "run", read_only=True).frame()["problem"][0]
    if where == "empty-run":
        (tmp_path / "results.jsonl").write_text("")
    run = {"missing": str(tmp_path / "nowhere"), "suite": suite, "empty-run": str(tmp_path)}[where]
    assert main(["show", problem, "--suite", suite, "--exact", run]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err


def test_show_exact_of_another_problem_of_the_same_name_is_one_error_line(cancelling_run, tmp_path, capsys):
    qp, _, _ = cancelling_qp()
    save_qp(QP(2.0 * qp.P, qp.q, A=qp.A, b=qp.b), tmp_path / "cancel.npz")
    problem = Journal(cancelling_run / "run", read_only=True).frame()["problem"][0]
    assert main(["show", problem, "--suite", str(tmp_path), "--exact", str(cancelling_run / "run")]) == 2
    assert "content hash differs, answers of daqp" in capsys.readouterr().err


def _copy_run(cancelling_run, tmp_path, answer=None):
    """The cancelling run's journal in ``tmp_path``, its stored answer replaced by ``answer``."""
    line = json.loads((cancelling_run / "run" / "results.jsonl").read_text().splitlines()[0])
    if answer is not None:
        line["answer"] = answer
    (tmp_path / "results.jsonl").write_text(json.dumps(line) + "\n")
    return line["problem"]


@pytest.mark.parametrize(
    "answer, text",
    [
        ({"x": ["a", 1.0], "y": [0.5], "z": [], "z_box": []}, "the stored answer of daqp is not lists of numbers"),
        ({"x": None, "y": [0.5], "z": [], "z_box": []}, "the stored answer of daqp has no x"),
        ({"x": [1.0], "y": [0.5], "z": [], "z_box": []}, "x: expected shape (2,)"),
    ],
)
def test_show_exact_of_a_damaged_stored_answer_is_one_error_line(cancelling_run, tmp_path, capsys, answer, text):
    problem = _copy_run(cancelling_run, tmp_path, answer)
    assert main(["show", problem, "--suite", str(cancelling_run / "suite"), "--exact", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err


def test_show_exact_of_a_problem_too_large_is_one_error_line(cancelling_run, tmp_path, capsys, monkeypatch):
    problem = _copy_run(cancelling_run, tmp_path)
    monkeypatch.setattr(exact, "EXACT_TERMS", 2)
    assert main(["show", problem, "--suite", str(cancelling_run / "suite"), "--exact", str(tmp_path)]) == 2
    assert "size: 4 nonzeros in P, A and G" in capsys.readouterr().err


def test_an_answer_with_nan_fails_exactly_and_the_others_are_still_shown(cancelling_run, tmp_path, capsys):
    line = json.loads((cancelling_run / "run" / "results.jsonl").read_text().splitlines()[0])
    broken = dict(line, solver="broken", answer=dict(line["answer"], x=[float("nan"), 1.0]))
    (tmp_path / "results.jsonl").write_text(json.dumps(line) + "\n" + json.dumps(broken) + "\n")
    qp, _, _ = cancelling_qp()
    table = exact.exact_verdicts(qp, Journal(tmp_path, read_only=True).answers(line["problem"]))
    assert set(table.loc[table["solver"] == "broken", "verdict"]) == {"fail"}
    assert set(table.loc[table["solver"] == "daqp", "verdict"]) == {"pass"}
