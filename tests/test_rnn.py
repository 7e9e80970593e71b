"""The book's networks: convergence verdicts, compiled vs reference paths, tracking mode."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.exceptions import ProblemError
from qpbench.problems.book import Ch4SingleObstacle
from qpbench.problems.loop.simulation import simulate
from qpbench.qp import QP, Constraint
from qpbench.reference import compute_reference
from qpbench.result import SolveStatus
from qpbench.rnn import RNNSolver, TrackingRNN
from qpbench.rnn.batch import solve_batch, solve_batch_anderson
from qpbench.rnn.integrators import integrate
from qpbench.rnn.network import spectral_norm, stable_step, stable_step_of_rate
from qpbench.rnn.saddle import saddle_squares
from qpbench.rnn.variants import VARIANTS, build_generic
from qpbench.rnn.verification import VERDICTS, judge
from qpbench.solvers import get_solver, list_solvers
from qpbench.tolerances import CHECKS, PROFILES


@pytest.fixture(scope="module")
def feasible(default_suite):
    """Feasible suite problems with their reference optimum, by chapter."""
    by_chapter: dict[int, list] = {}
    for qp in default_suite:
        reference = compute_reference(qp)
        if reference.certified:
            by_chapter.setdefault(qp.metadata.chapter, []).append((qp, reference.x))
    return by_chapter


def test_rnn_solvers_are_registered():
    assert {
        "rnn-generic",
        "rnn-lvi",
        "rnn-ch2-printed",
        "rnn-ch3-printed",
        "rnn-ch3-corrected",
        "rnn-ch4-printed",
        "rnn-ch4-424-printed",
        "rnn-ch5-printed",
        "rnn-ch5-corrected",
        "rnn-ch6-printed",
        "rnn-ch6-corrected",
        "rnn-generic-equilibrated",
        "rnn-lvi-equilibrated",
    } <= set(list_solvers())
    assert get_solver("rnn-generic-rk4").name == "rnn-generic-rk4"


@pytest.mark.parametrize(
    "chapter, variant",
    [
        (2, "rnn-generic"),
        (2, "rnn-ch2-printed"),
        (2, "rnn-lvi"),
        (3, "rnn-ch3-corrected"),
        (4, "rnn-generic"),
        (4, "rnn-ch4-printed"),
        (4, "rnn-lvi"),
        (5, "rnn-ch5-corrected"),
        (4, "rnn-generic-equilibrated"),
    ],
)
def test_networks_reach_the_reference_optimum_on_their_chapter_suite(feasible, chapter, variant):
    for qp, x_ref in feasible[chapter]:
        verdict = judge(variant, qp, x_ref)
        assert verdict.verdict == VERDICTS[0], (qp.problem_id, verdict)
        assert verdict.primal_distance <= CHECKS["rnn_primal_distance"]


@pytest.mark.parametrize("chapter, variant", [(4, "rnn-ch4-424-printed"), (3, "rnn-ch3-printed")])
def test_suspected_misprints_do_not_reach_the_optimum(feasible, chapter, variant):
    qp, x_ref = feasible[chapter][0]
    assert judge(variant, qp, x_ref).verdict != VERDICTS[0]


def test_ch5_network_as_printed_is_undefined_at_its_own_start(feasible):
    """(5.15a) divides by ||theta_dot||^2, and Algorithm 4 starts from theta_dot = 0."""
    for qp, x_ref in feasible[5]:
        assert judge("rnn-ch5-printed", qp, x_ref).verdict == "undefined at the start", qp.problem_id


def test_equilibration_keeps_the_minimizer_and_maps_the_duals_back(feasible):
    from qpbench.certificate import compute_certificate
    from qpbench.rnn.equilibration import equilibrate

    qp, x_ref = feasible[6][0]
    scaled, scales = equilibrate(qp)
    assert np.allclose(np.linalg.norm(scaled.A, axis=1)[np.linalg.norm(qp.A, axis=1) > 0], 1.0)
    assert np.linalg.norm(scaled.P, 2) <= 2.0 + 1e-12  # 2: the unit augmented term (ch. 6's P = A^T S A)
    reference = compute_reference(scaled)
    assert np.max(np.abs(reference.x - x_ref)) < 1e-6 or abs(
        qp.objective(reference.x) - qp.objective(x_ref)
    ) < 1e-6 * abs(qp.objective(x_ref))
    # the state of a network built on the scaled copy, read as duals of the original, is stationary there
    network = VARIANTS["rnn-generic-equilibrated"].build(qp)
    xi = network.initial_state()
    integrate(network, xi, stable_step(network), 20_000, 1e-10)
    x, y, z, z_box = network.split(xi)
    certificate = compute_certificate(qp, x, y, z, z_box)
    assert certificate.dual_residual <= 1e-6 * certificate.scales["dual_residual"]  # rounding of P x ~ 1e12
    assert certificate.passes(PROFILES["mid"])


def test_both_networks_reach_the_optimum_of_every_equilibrated_ch6_problem(default_suite):
    """Merely PSD P that is an augmented term (chapter 6): with its unit replacement both networks
    reach every random problem's optimum (with the objective only scaled, the projection network
    needed over 5x LVI-PDNN's steps, and half the problems were out of reach)."""
    from qpbench.rnn.verification import verify

    ch6 = [qp for qp in default_suite if qp.problem_id.startswith("ch6-random")]
    detail, _ = verify(ch6, ["rnn-generic-equilibrated", "rnn-lvi-equilibrated"])
    pairs = detail.pivot(index="problem", columns="variant", values="verdict")
    assert pairs["rnn-lvi-equilibrated"].str.startswith("converges to").all()
    assert (pairs["rnn-generic-equilibrated"] == pairs["rnn-lvi-equilibrated"]).all()


def test_cold_solve_is_certified_at_every_profile(feasible):
    qp, _ = feasible[4][5]
    solver = RNNSolver("rnn-generic")
    for profile in PROFILES.values():
        result = solver.solve(qp, profile)
        assert result.status is SolveStatus.SOLVED and result.iterations > 0
        assert result.extras["time_eps"] == pytest.approx(result.iterations * result.extras["tau"])


def test_chapter_network_on_another_chapter_is_unsupported(feasible):
    qp, _ = feasible[4][0]
    result = RNNSolver("rnn-ch2-printed").solve(qp, PROFILES["mid"])
    assert result.status is SolveStatus.UNSUPPORTED and "blocks" in result.reason


@pytest.mark.parametrize("rk4", [False, True])
def test_compiled_and_python_paths_give_the_same_trajectory(feasible, rk4):
    network = build_generic(feasible[4][3][0])
    tau = stable_step(network)
    method = "rk4" if rk4 else "euler"
    compiled, python = network.initial_state(), network.initial_state()
    a = integrate(network, compiled, tau, 40, 0.0, method, "numba")
    b = integrate(network, python, tau, 40, 0.0, method, "python")
    assert a.steps == b.steps == 40
    assert np.max(np.abs(compiled - python)) < CHECKS["compiled_vs_python"]


def test_batch_mode_matches_single_solves(feasible):
    problems = [qp for qp, _ in feasible[4] if (qp.n, qp.n_eq, qp.n_ineq) == (4, 2, 7)][:6]
    networks, states, outcomes, steps = solve_batch(problems, tol=1e-8)
    assert outcomes == ["converged"] * len(problems)
    for network, state, count in zip(networks, states, steps):
        xi = network.initial_state()
        single = integrate(network, xi, stable_step(network), 100_000, 1e-8)
        assert single.steps == count and np.max(np.abs(xi - state)) < CHECKS["compiled_vs_python"]


@pytest.mark.parametrize("name", ["rnn-generic-rk4", "rnn-generic-lsoda"])
def test_reference_integrators_reach_the_same_optimum(feasible, name):
    qp, x_ref = feasible[4][2]
    result = get_solver(name).solve(qp, PROFILES["mid"])
    assert result.status is SolveStatus.SOLVED, result.reason
    assert np.max(np.abs(result.x - x_ref)) < 1e3 * PROFILES["mid"].primal


def test_too_large_step_is_reported_as_divergence(feasible):
    qp, _ = feasible[4][0]
    result = RNNSolver("rnn-generic", tau=50.0).solve(qp, PROFILES["mid"])
    assert result.status is SolveStatus.DIVERGED and "1e12" in result.reason


def test_infeasible_problem_spends_the_budget_without_raising(default_suite):
    qp = next(p for p in default_suite if not compute_reference(p).certified)
    result = RNNSolver("rnn-generic").solve(qp, PROFILES["mid"])
    assert result.status in (SolveStatus.MAX_ITER, SolveStatus.DIVERGED) and result.reason


def test_stable_step_rule():
    qp = QP.from_blocks(
        np.eye(2), np.zeros(2), equalities=[Constraint("task", np.array([[3.0, 4.0]]), np.array([1.0]))]
    )
    tau = stable_step(build_generic(qp))
    # eigenvalues of [[I, -A^T], [A, 0]] with |A| = 5: 1 and (1 +- sqrt(1 - 100)) / 2
    assert tau == pytest.approx(0.9 * 2 * 0.5 / 25.0)


def test_the_saddle_step_rule_is_the_eigendecompositions(default_suite):
    """Where ``W (K - I)`` is ``[[-I, B], [-B^T, 0]]`` (chapters 2 and 4 as printed, the generic
    network on ``P = I``) the step from ``B B^T`` equals the one from all eigenvalues, to rounding."""
    saddles: set[str] = set()
    for qp in default_suite[::2]:
        for variant in VARIANTS.values():
            network, _ = variant.try_build(qp)
            if network is None:
                continue
            rate = np.ascontiguousarray(network.linear_rate())
            if saddle_squares(rate, network.n).shape[0]:
                saddles.add(variant.name)
                general = stable_step_of_rate(rate)
                assert stable_step_of_rate(rate, n=network.n) == pytest.approx(general, rel=1e-13, abs=0.0)
    assert {"rnn-ch2-printed", "rnn-ch4-printed", "rnn-generic"} <= saddles
    assert not saddles & {"rnn-lvi", "rnn-ch6-printed"}  # W != I, or P != I: the general rule
    rate = -np.eye(3)
    rate[0, 2], rate[2, 0] = 2.0, -2.0
    assert saddle_squares(rate, 2).shape == (0,)  # -1 in the multipliers' block
    rate[2, 2] = 0.0
    assert saddle_squares(rate, 2).tolist() == [0.0, 4.0]  # B = [[2], [0]]: B B^T has 0 and 4
    rate[2, 0] = -1.0  # not -B^T
    assert saddle_squares(rate, 2).shape == (0,)


def test_the_spectral_norm_is_numpys_bit_for_bit(default_suite):
    """The step rule's ``||W (K - I)||_2`` from LAPACK directly equals ``np.linalg.norm(rate, 2)``."""
    compared = 0
    for qp in default_suite[::4]:
        for variant in VARIANTS.values():
            network, _ = variant.try_build(qp)
            if network is not None:
                rate = network.linear_rate()
                assert spectral_norm(rate) == float(np.linalg.norm(rate, 2)), (qp.problem_id, variant.name)
                compared += 1
    assert compared > 100


def test_tracking_carries_state_and_copes_with_rows_that_appear(feasible):
    qp, x_ref = feasible[4][0]
    tracker = TrackingRNN("rnn-generic", eps=1e-3)
    tracker.start_episode(dt=1e-2)
    for _ in range(200):  # a fixed QP: the carried state converges to the optimum
        result = tracker.solve(qp, PROFILES["mid"])
    assert np.max(np.abs(result.x - x_ref)) < CHECKS["rnn_primal_distance"]
    doubled = QP.from_blocks(
        qp.P,
        qp.q,
        equalities=[Constraint("task", qp.A, qp.b)],
        inequalities=[Constraint("obstacle", np.vstack([qp.G, qp.G]), np.concatenate([qp.h, qp.h]))],
        lb=qp.lb,
        ub=qp.ub,
    )
    result = tracker.solve(doubled, PROFILES["mid"])  # obstacle rows doubled: their multipliers restart
    assert result.status is SolveStatus.SOLVED and result.z.shape == (2 * qp.n_ineq,)
    assert np.max(np.abs(result.x - x_ref)) < 0.1  # x was carried, not reset


def test_ch4_closed_loop_with_rnn_tracking_reproduces_the_book():
    """Sect. 4.4.2 with (4.15) in the loop: steady error < 1e-4 m, distance held at 0.1 m within mm."""
    scenario = Ch4SingleObstacle()
    trajectory = simulate(scenario, TrackingRNN("rnn-ch4-printed", eps=scenario.eps), PROFILES["mid"])
    assert trajectory.failures == 0
    steady = trajectory.measures["tracking_error"][trajectory.t > 5.0]
    assert steady.max() < CHECKS["ch4_steady_tracking_error"]
    assert trajectory.measures["min_distance"].min() >= 0.1 - CHECKS["ch4_rnn_distance_dip"]


def test_every_variant_has_equations_and_a_note():
    for variant in VARIANTS.values():
        assert variant.equations and variant.note


def test_psd_objective_with_a_set_of_optima_is_judged_by_the_certificate(feasible):
    """A chapter-6-like objective ||J x - b||^2 (rank-2 P): optima form a set, not a point."""
    qp, _ = feasible[4][1]
    psd = QP(2 * qp.A.T @ qp.A, -2 * qp.A.T @ qp.b, qp.G, qp.h, None, None, qp.lb, qp.ub)
    reference = compute_reference(psd)
    for variant in ("rnn-generic", "rnn-lvi"):
        verdict = judge(variant, psd, reference.x)
        assert verdict.verdict in VERDICTS[:2] and verdict.certified_high, verdict


def test_residual_history_for_convergence_plots(feasible):
    qp, _ = feasible[4][1]
    plain = RNNSolver("rnn-generic").solve(qp, PROFILES["mid"])
    traced = RNNSolver("rnn-generic", history_every=10).solve(qp, PROFILES["mid"])
    history = traced.extras["history"]
    assert history.shape[1] == 3 and len(history) >= traced.iterations // 10
    assert np.all(np.diff(history[:, 0]) > 0) and history[-1, 1] <= PROFILES["mid"].primal
    assert traced.iterations == plain.iterations and np.allclose(traced.x, plain.x)


@pytest.mark.parametrize(
    "scenario_name, variant, seconds",
    [
        ("ch2-fixed-point", "rnn-ch2-printed", 4.0),  # (2.9) adapts the link lengths alongside (2.12)
        ("ch3-fixed-points", "rnn-ch3-corrected", 2.0),  # (3.11c-d) alongside (3.11a-b)
        ("ch5-wall-uncertain", "rnn-ch5-corrected", 2.0),  # the interaction update of Sect. 5.4.4
    ],
)
def test_tracking_network_runs_alongside_the_adaptation_laws(scenario_name, variant, seconds):
    """The closed loop with the network in tracking mode and the chapter's estimator updating each tick."""
    from qpbench.problems.book import get_scenario
    from qpbench.problems.loop.simulation import loop_solver

    scenario = get_scenario(scenario_name, duration=seconds)
    trajectory = simulate(scenario, loop_solver(variant, scenario), PROFILES["mid"], reference=get_solver("daqp"))
    assert trajectory.failures == 0 and all(np.isfinite(trajectory.u).ravel())
    error = trajectory.measures["tracking_error"]
    assert error[-1] < 0.1 * error[0]
    if "K_p_hat" in trajectory.measures:
        K_p_hat = trajectory.measures["K_p_hat"]
        assert K_p_hat[-1] != K_p_hat[0] and abs(K_p_hat[-1] - scenario.K_p) < abs(K_p_hat[0] - scenario.K_p)
    assert np.isfinite(trajectory.measures["gap"]).any()  # the per-tick gap to the exact optimum is logged


@pytest.mark.parametrize("variant", ["rnn-generic", "rnn-lvi"])
def test_the_anderson_batch_certifies_what_the_single_solves_certify(feasible, variant):
    pairs = [(qp, x_ref) for qp, x_ref in feasible[4] if (qp.n, qp.n_eq, qp.n_ineq) == (4, 2, 7)][:8]
    problems = [qp for qp, _ in pairs]
    solved = solve_batch_anderson(problems, variant, PROFILES["mid"])
    single = get_solver(f"{variant}-anderson")
    for k, (qp, x_ref) in enumerate(pairs):
        assert solved.certified[k] == (single.solve(qp, PROFILES["mid"]).status is SolveStatus.SOLVED), qp.problem_id
        assert solved.outcomes[k] == "converged" and solved.rejected[k] >= 0
        assert np.max(np.abs(solved.states[k, : qp.n] - x_ref)) < 1e3 * PROFILES["mid"].primal, qp.problem_id


def test_an_anderson_batch_of_mixed_shapes_or_of_a_network_without_array_form_is_refused(feasible):
    shapes = {(qp.n, qp.n_eq, qp.n_ineq): qp for qp, _ in feasible[4]}
    with pytest.raises(ProblemError, match="problems: a batch needs one size and block layout, got 2"):
        solve_batch_anderson(list(shapes.values())[:2], "rnn-generic", PROFILES["mid"])
    with pytest.raises(ProblemError, match="variant: rnn-ch3-printed has no array form"):
        solve_batch_anderson([feasible[4][0][0]], "rnn-ch3-printed", PROFILES["mid"])
