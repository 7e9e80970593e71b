"""The equilibrated networks' compiled path and the polished solvers (:mod:`qpbench.rnn.polish`):
the same equilibration and trajectory as the Python builders, to rounding; every answer judged by
the certificate on the QP as stated, never by the polish."""

from __future__ import annotations

import time

import numpy as np
import pytest

from qpbench.certificate import compute_certificate, kernel_arrays
from qpbench.rnn.compiled_cold import CompiledNetwork
from qpbench.rnn.compiled_equilibration import equilibrate_arrays
from qpbench.rnn.equilibration import equilibrate
from qpbench.rnn.polish import kkt_point
from qpbench.rnn.static import CHUNK_WORK, POLISH_FROM, IntegratedNetwork, RNNSolver
from qpbench.rnn.variants import VARIANTS
from qpbench.solvers import get_solver
from qpbench.tolerances import PROFILES

MID = PROFILES["mid"]


@pytest.fixture(scope="module")
def chapter6(default_suite):
    """Chapter 6's feasible default-suite problems and DAQP's optimum of each."""
    daqp = get_solver("daqp")
    solved = [(qp, daqp.solve(qp, MID)) for qp in default_suite if qp.metadata.chapter == 6]
    return [(qp, optimum) for qp, optimum in solved if optimum.found]


def test_a_cost_that_is_rounding_is_dropped(default_suite):
    """Where the cost an augmented term leaves on the feasible set is rounding of ``q`` (ch6-random-02,
    -03, -06, -07: 2e-16 to 3e-15 of it), the copy keeps the augmented term alone, unscaled; where it
    is a cost (the other chapter-6 problems: 3e-9 of ``q`` and more), it is scaled to unit size."""
    dropped = []
    for qp in [qp for qp in default_suite if qp.metadata.chapter == 6]:
        scaled, scales = equilibrate(qp)
        assert scales.augmented is not None, qp.problem_id
        cost = scaled.q + scales.rho * scaled.A.T @ scaled.b  # the copy's cost on the feasible set
        if scales.objective == 1.0 and not cost.any():
            dropped.append(qp.problem_id)
        else:
            assert np.abs(cost).max() == pytest.approx(1.0), qp.problem_id
    assert sorted(dropped) == ["ch6-random-02", "ch6-random-03", "ch6-random-06", "ch6-random-07"]


def test_the_compiled_equilibration_is_the_python_one_to_rounding(default_suite):
    """Arrays, dual scales and the dual shift of an objective that is an augmented term (ch. 6), and
    of one scaled only (the other chapters)."""
    shifted = 0
    problems = [qp for qp in default_suite if qp.metadata.chapter in (2, 4)][::4]
    for qp in problems + [qp for qp in default_suite if qp.metadata.chapter == 6]:
        P, q, A, b, G, h, *_ = kernel_arrays(qp)
        network, y_scale, z_scale, T, t = equilibrate_arrays(P, q, A, b, G, h)
        scaled, scales = equilibrate(qp)
        expected = kernel_arrays(scaled)[:6]
        for name, mine, theirs in zip("PqAbGh", network, expected):
            atol = 1e-13 * max(1.0, np.abs(theirs).max(initial=0))
            np.testing.assert_allclose(mine, theirs, rtol=1e-11, atol=atol, err_msg=f"{qp.problem_id}: {name}")
        y_expected, z_expected = scales.dual_scales()
        np.testing.assert_allclose(y_scale, y_expected, rtol=1e-12)
        np.testing.assert_allclose(z_scale, z_expected, rtol=1e-12)
        shift = scales.dual_shift(scaled)
        assert (T.shape[0] > 0) == (shift is not None), qp.problem_id
        if shift is not None:
            shifted += 1
            scale = np.abs(shift[0]).max()
            np.testing.assert_allclose(T, shift[0], atol=1e-10 * scale)
            np.testing.assert_allclose(t, shift[1], atol=1e-10 * max(1.0, np.abs(shift[1]).max()))
    assert shifted >= 2  # chapter 6's objectives are augmented terms


def test_the_compiled_equilibrated_network_follows_the_python_one(chapter6):
    """200 Euler steps from zero on each path: the same state and answer to the rounding of the
    equilibration (chapter 6's cost on the feasible set is a difference of numbers near 1e10: some
    1e-6 of it is rounding, which each path rounds its own way)."""
    variant = VARIANTS["rnn-generic-equilibrated"]
    for qp in [qp for qp, _ in chapter6][:4]:
        compiled = CompiledNetwork(variant.array_form, "euler", MID, equilibrated=True)
        python = IntegratedNetwork(variant.build(qp), "euler", "numba", MID)
        assert compiled.stable_step(qp) == pytest.approx(python.stable_step(), rel=1e-9)
        tau = python.stable_step()
        mine, theirs = np.zeros(python.size), python.initial_state()
        run = compiled.solve(qp, tau, 200, 1e5, np.zeros(1), CHUNK_WORK, time.perf_counter(), xi=mine)
        python.advance(theirs, tau, 200, 0.0)
        assert run is not None and (run.outcome, run.steps) == ("budget", 200)
        np.testing.assert_allclose(mine, theirs, rtol=1e-5, atol=1e-7 * np.abs(theirs).max())
        for a, b in zip(compiled.certify(qp, mine)[1], python.certify(theirs)[0]):
            np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5 * max(1.0, np.abs(b).max()))


@pytest.mark.parametrize(
    "name", ["rnn-generic-equilibrated", "rnn-generic-equilibrated-polish", "rnn-generic-equilibrated-anderson-polish"]
)
def test_every_feasible_ch6_problem_is_certified_at_its_optimum(chapter6, name):
    """Each answer passes the certificate computed anew on the QP as stated, at DAQP's objective
    (the optimum need not be unique: chapter 6's QPs are LPs on their feasible sets)."""
    solver = get_solver(name)
    polished, early = 0, 0
    for qp, optimum in chapter6:
        result = solver.solve(qp, MID)
        assert result.status.value == "solved", (qp.problem_id, result.reason)
        assert compute_certificate(qp, result.x, result.y, result.z, result.z_box).passes(MID), qp.problem_id
        assert qp.objective(result.x) == pytest.approx(qp.objective(optimum.x), rel=MID.gap, abs=MID.gap)
        polished += bool(result.extras.get("polished"))
        early += result.iterations <= POLISH_FROM
    if name.endswith("polish"):
        # polished or converged by the first polish (Anderson: in 5-6 steps where the cost is rounding)
        assert polished >= 2 and early >= len(chapter6) // 2
    else:
        assert polished == 0  # a network that does not polish says nothing of it


def test_polishing_ends_a_solve_early(chapter6):
    """The polished solver stops at its first certified polish: on most chapter-6 problems before
    the first step (the KKT point of the equality rows alone, where no inequality is active at an
    optimum) or after :data:`POLISH_FROM` steps, where the network alone needs hundreds or thousands."""
    plain, polishing = get_solver("rnn-generic-equilibrated"), get_solver("rnn-generic-equilibrated-polish")
    early, at_start = 0, set()
    for qp, _ in chapter6:
        mine, theirs = polishing.solve(qp, MID), plain.solve(qp, MID)
        if mine.extras["polished"]:
            assert mine.iterations < theirs.iterations, qp.problem_id
            early += mine.iterations in (0, POLISH_FROM)
            if mine.iterations == 0:
                at_start.add(qp.problem_id)
    assert early >= len(chapter6) // 2
    # where every feasible point is optimal (test_a_cost_that_is_rounding_is_dropped), before any step
    assert {"ch6-random-02", "ch6-random-03", "ch6-random-06", "ch6-random-07"} <= at_start


def test_a_wrong_active_set_is_not_certified(chapter6):
    """Polishing proposes; the certificate decides. The KKT point of the optimum's active set plus a
    row inactive at the optimum fails the certificate on the QP."""
    qp, optimum = chapter6[0]
    variant = VARIANTS["rnn-generic-equilibrated"]
    network = CompiledNetwork(variant.array_form, "euler", MID, equilibrated=True)
    scaled, _ = network.network_arrays(qp)
    slack = qp.h - qp.G @ optimum.x
    rows = slack < 1e-9 * np.abs(qp.h).max()
    lb, ub = kernel_arrays(qp)[6:8]
    bounds = (np.abs(optimum.x - lb) < 1e-9) | (np.abs(optimum.x - ub) < 1e-9)
    at_bound = np.where(np.abs(optimum.x - lb) < 1e-9, lb, ub)
    m = qp.n_eq
    for extra in [None, int(np.argmax(slack))]:
        wrong = rows.copy()
        if extra is not None:
            wrong[extra] = True  # the row with most slack at the optimum, forced active
        x, multipliers = kkt_point(*scaled, wrong, bounds, at_bound)
        state = np.concatenate([x, multipliers[:m] / -1.0, multipliers[m : m + qp.n_ineq]])
        passed, answer = network.certify(qp, state)
        independent = compute_certificate(qp, *answer).passes(MID)
        assert passed == independent
        assert passed is (extra is None), extra


def test_polishing_without_the_compiled_path_is_unsupported(chapter6):
    qp, _ = chapter6[0]
    result = RNNSolver("rnn-generic-equilibrated", backend="python", polish=True).solve(qp, MID)
    assert result.status.value == "unsupported" and "polishing runs in the compiled path" in result.reason
