"""The Anderson-accelerated networks: the same equilibrium as the plain Euler iteration on the
chapter 2 and 4 suites, in a fraction of the iterations; honest about networks it cannot run."""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from qpbench.reference import compute_reference
from qpbench.rnn import RNNSolver
from qpbench.solvers import get_solver
from qpbench.tolerances import CHECKS, PROFILES


@pytest.fixture(scope="module")
def feasible(default_suite):
    """The feasible problems of chapters 2 and 4, with their reference optima."""
    return [(qp, compute_reference(qp)) for qp in default_suite if qp.metadata.chapter in (2, 4)]


@pytest.mark.parametrize("network", ["rnn-generic", "rnn-lvi"])
def test_anderson_reaches_the_plain_networks_equilibrium_in_a_tenth_of_the_iterations(feasible, network):
    plain, accelerated = get_solver(network), get_solver(f"{network}-anderson")
    iterations: dict[str, list[int]] = {"plain": [], "anderson": []}
    for qp, reference in feasible:
        if not reference.certified:
            continue
        a, b = plain.solve(qp, PROFILES["mid"]), accelerated.solve(qp, PROFILES["mid"])
        assert b.status.value == "solved", (qp.problem_id, b.reason)
        assert np.max(np.abs(b.x - reference.x)) <= 10 * CHECKS["rnn_primal_distance"], qp.problem_id
        assert np.max(np.abs(b.x - a.x)) <= 20 * CHECKS["rnn_primal_distance"], qp.problem_id
        iterations["plain"].append(a.iterations)
        iterations["anderson"].append(b.iterations)
    assert len(iterations["plain"]) >= 50
    assert statistics.median(iterations["anderson"]) * 10 <= statistics.median(iterations["plain"])


def test_a_network_with_a_nonlinear_term_is_unsupported_by_anderson(default_suite):
    qp = next(qp for qp in default_suite if qp.metadata.chapter == 5)
    result = RNNSolver("rnn-ch5-printed", method="anderson").solve(qp, PROFILES["mid"])
    assert result.status.value == "unsupported" and "nonlinear term" in result.reason


@pytest.fixture(scope="module")
def hard(default_suite):
    """Where the unguarded Anderson iteration diverged: the infeasible problems and chapter 6."""
    return [qp for qp in default_suite if qp.metadata.chapter == 6 or not compute_reference(qp).certified]


@pytest.mark.parametrize("network", ["rnn-generic", "rnn-lvi"])
def test_the_safeguard_keeps_anderson_from_diverging_where_the_plain_network_does_not(hard, network):
    plain, accelerated = get_solver(network), get_solver(f"{network}-anderson")
    assert len(hard) >= 20
    rejected = []
    for qp in hard:
        b = accelerated.solve(qp, PROFILES["mid"])
        if b.status.value == "diverged":
            assert plain.solve(qp, PROFILES["mid"]).status.value == "diverged", (qp.problem_id, b.reason)
        assert b.status.value != "inaccurate", (qp.problem_id, b.reason)
        rejected.append(b.extras["anderson_rejected"])
    assert max(rejected) > 0  # the safeguard did undo mixed steps there
