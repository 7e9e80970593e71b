"""Verdicts you can trust: each wrong verdict found by hand has a test that fails on the old code."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.certificate import compute_certificate
from qpbench.check import run_checks
from qpbench.cli import main
from qpbench.diagnostics import compute_diagnostics
from qpbench.exceptions import ProblemFileError
from qpbench.io import save_qp
from qpbench.qp import QP, Metadata
from qpbench.reference import compute_reference
from qpbench.result import SolveStatus
from qpbench.rnn.variants import build_generic
from qpbench.runner import RunConfig, run
from qpbench.solvers import QpsolversSolver, get_solver, registry
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES

MID = PROFILES["mid"]


def _asymmetric_pair() -> tuple[QP, QP]:
    """One QP given with a symmetric P0 and with P0 + K - K^T (the same problem)."""
    rng = np.random.default_rng(3)
    M = rng.normal(size=(3, 3))
    P0 = M @ M.T + 0.5 * np.eye(3)
    K = rng.normal(size=(3, 3))
    q = np.array([1.0, -2.0, 0.5])
    G, h = np.array([[1.0, 1.0, 1.0]]), np.array([0.3])
    lb, ub = -np.ones(3), np.ones(3)
    return (
        QP(P0, q, G, h, lb=lb, ub=ub, metadata=Metadata("sym")),
        QP(P0 + K - K.T, q, G, h, lb=lb, ub=ub, metadata=Metadata("asym")),
    )


def test_a_non_symmetric_p_is_one_problem_for_solvers_certificate_and_networks():
    symmetric, asymmetric = _asymmetric_pair()
    assert np.allclose(asymmetric.P, symmetric.P, rtol=0, atol=1e-14) and asymmetric.P_asymmetry > 0.1
    diagnostics = compute_diagnostics(asymmetric)
    assert not diagnostics.P_symmetric and any("symmetric part" in w for w in diagnostics.warnings)
    x_star = compute_reference(symmetric).x
    for name in ("daqp", "rnn-generic"):
        result = get_solver(name).solve(asymmetric, MID)
        cert = compute_certificate(asymmetric, result.x, result.y, result.z, result.z_box, x_ref=x_star)
        assert result.status is SolveStatus.SOLVED and cert.passes(MID), (name, cert.failures(MID))
        assert cert.primal_distance < 1e-4 and abs(cert.objective_gap) < 1e-6, name


def test_a_non_convex_qp_is_never_certified_nor_a_reference_and_refusing_it_is_no_failure(tmp_path):
    qp = QP(-np.eye(2), np.array([0.1, -0.2]), lb=-np.ones(2), ub=np.ones(2), metadata=Metadata("concave"))
    assert not qp.is_convex
    assert any("not convex" in w for w in compute_diagnostics(qp).warnings)
    reference = compute_reference(qp)
    assert reference.x is None and not reference.certified and "not convex" in reference.status
    solvers = {name: get_solver(name) for name in ("daqp", "proxqp", "clarabel", "rnn-generic")}
    outcome = run_checks([qp], solvers, MID)
    rows, findings = outcome.rows, outcome.findings
    assert not rows["certified"].any()
    assert (rows.loc[rows["status"] == "solved", "failed_fields"].str.contains("convexity")).all()
    assert findings == []  # DAQP refusing it is right; the others' KKT points are not judged optimal


def test_psd_is_judged_relative_to_the_norm_of_p():
    big = QP(np.diag([1e6, -2.7e-5]), np.zeros(2))
    assert big.is_convex and not big.is_strictly_convex
    assert not QP(np.diag([1.0, -2.7e-5]), np.zeros(2)).is_convex


class MutatingSolver(QpsolversSolver):
    """DAQP that first tries to shift the problem's right-hand sides (a solver bug)."""

    def solve(self, qp, profile):
        qp.h[:] += 100.0
        return super().solve(qp, profile)


def test_the_problem_cannot_be_changed_by_a_solver(tmp_path, default_suite, monkeypatch):
    qp = default_suite[0]
    with pytest.raises(ValueError, match="read-only"):
        qp.b[0] = 1.0
    with pytest.raises(AttributeError, match="immutable"):
        qp.h = qp.h + 1.0
    given = np.ones(3)
    own = QP(np.eye(3), given)
    given[0] = 5.0  # the caller's array stays the caller's
    assert own.q[0] == 1.0
    monkeypatch.setitem(registry._REGISTERED, "mutating", lambda: MutatingSolver("daqp"))
    problems = default_suite[:3]
    frame = run(problems, RunConfig(("mutating", "daqp"), ("mid",), repeats=1), tmp_path, progress=False).frame()
    mutating, daqp = frame[frame["solver"] == "mutating"], frame[frame["solver"] == "daqp"]
    assert (mutating["status"] == "solver_error").all() and mutating["reason"].str.contains("read-only").all()
    assert daqp["certified"].all()


def test_a_network_is_solved_only_when_its_certificate_passes(default_suite):
    chapter6 = [qp for qp in default_suite if qp.metadata.chapter == 6]
    statuses = []
    for name in ("rnn-generic-equilibrated", "rnn-lvi-equilibrated"):
        solver = get_solver(name)
        for qp in chapter6:
            result = solver.solve(qp, MID)
            statuses.append(result.status)
            if result.status in (SolveStatus.SOLVED, SolveStatus.INACCURATE):
                passes = compute_certificate(qp, result.x, result.y, result.z, result.z_box).passes(MID)
                assert passes == (result.status is SolveStatus.SOLVED), (name, qp.problem_id, result.reason)
            if result.status is SolveStatus.INACCURATE:
                assert result.reason.startswith("certificate fails at mid:")
    assert SolveStatus.INACCURATE in statuses and SolveStatus.SOLVED in statuses


def test_box_multipliers_are_recovered_only_on_active_bounds():
    c = np.array([0.3, -0.2, 5.0])  # the third coordinate presses on its bound 1
    qp = QP(np.eye(3), -c, lb=np.array([-1e4, -1e4, -1.0]), ub=np.array([1e4, 1e4, 1.0]))
    network = build_generic(qp)
    x, y, z, z_box = network.split(network.initial_state(np.array([0.3, -0.2, 1.0])))
    assert z_box[0] == 0.0 and z_box[1] == 0.0 and z_box[2] == pytest.approx(4.0)
    cert = compute_certificate(qp, x, y, z, z_box)
    assert cert.complementarity == 0.0 and cert.passes(PROFILES["high"])


def test_duplicate_problem_ids_in_a_suite_directory_are_an_error(tmp_path, default_suite, capsys):
    save_qp(default_suite[0], tmp_path / "a.npz")
    save_qp(default_suite[0], tmp_path / "b.npz")
    with pytest.raises(ProblemFileError, match="used by both a.npz and b.npz"):
        load_suite(str(tmp_path))
    assert main(["list", "problems", "--suite", str(tmp_path)]) == 2
    assert "ids must be unique" in capsys.readouterr().err


def test_relative_certificate_accepts_daqp_on_stiff_rows_that_the_absolute_rule_rejects(default_suite):
    stiff = next(qp for qp in default_suite if qp.problem_id == "ch6-random-00")  # k_f = 1e6 N/m rows
    result = get_solver("daqp").solve(stiff, MID)
    cert = compute_certificate(stiff, result.x, result.y, result.z, result.z_box)
    assert cert.passes(MID) and not cert.passes(MID.absolute())
    assert cert.dual_residual > MID.dual and cert.scales["dual_residual"] > 1e9
    assert MID.absolute().name == "mid-absolute" and MID.absolute().eps_rel == 0.0


def _chapter_cases(default_suite):
    """Per chapter, a problem whose reference has a nonzero multiplier, and an inactive row or bound.

    The inactive one is ``("z", row)`` or ``("z_box", coordinate)`` (an upper bound far from
    ``x``), or ``(None, -1)`` in chapter 1, whose QP has equality rows only.
    """
    cases = {}
    for qp in default_suite:
        reference, chapter = compute_reference(qp), qp.metadata.chapter
        if chapter in cases or not reference.certified:
            continue
        duals = np.concatenate([d for d in (reference.y, reference.z, reference.z_box) if d is not None])
        slack = {
            "z": qp.h - qp.G @ reference.x if qp.G is not None else np.zeros(0),
            "z_box": qp.ub - reference.x if qp.lb is not None else np.zeros(0),
        }
        kind = max(slack, key=lambda k: np.max(slack[k], initial=-np.inf))
        if np.max(np.abs(duals)) < 1e-3:
            continue
        if np.max(slack[kind], initial=-np.inf) > 1e-2:
            cases[chapter] = (qp, reference, kind, int(np.argmax(slack[kind])))
        elif qp.G is None and qp.lb is None:
            cases[chapter] = (qp, reference, None, -1)
    return cases


def test_deliberately_wrong_answers_fail_on_every_chapter(default_suite):
    cases = _chapter_cases(default_suite)
    assert sorted(cases) == [1, 2, 3, 4, 5, 6]
    for chapter, (qp, ref, kind, inactive) in cases.items():
        exact = compute_certificate(qp, ref.x, ref.y, ref.z, ref.z_box)
        assert exact.passes(MID), (qp.problem_id, exact.failures(MID))
        negate = [None if d is None else -d for d in (ref.y, ref.z, ref.z_box)]
        wrong = {
            "x + 1e-4": compute_certificate(qp, ref.x + 1e-4, ref.y, ref.z, ref.z_box),
            "flipped duals": compute_certificate(qp, ref.x, *negate),
        }
        if kind is not None:
            duals = {"y": ref.y, "z": ref.z, "z_box": ref.z_box}
            duals[kind] = duals[kind].copy()
            duals[kind][inactive] = max(1.0, float(np.max(np.abs(duals[kind]))))
            wrong["dual on an inactive row"] = compute_certificate(qp, ref.x, **duals)
        for name, cert in wrong.items():
            assert not cert.passes(MID), (chapter, qp.problem_id, name)


def test_check_is_green_for_daqp_on_the_whole_default_suite_and_red_for_the_sloppy_example(capsys):
    assert main(["check", "--solver", "daqp", "--no-progress", "--repeats", "1"]) == 0
    assert main(["check", "--solver", "daqp", "--chapter", "6", "--absolute", "--no-progress", "--repeats", "1"]) == 1
    capsys.readouterr()
    assert main(["check", "--solver", "examples.user_solver:Sloppy", "--no-progress", "--repeats", "1"]) == 1
    failing = {line.split(" on ch")[1][0] for line in capsys.readouterr().out.splitlines() if line.startswith("FAIL")}
    assert failing == {"1", "2", "3", "4", "5", "6"}
