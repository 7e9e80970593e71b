"""The errata ledger: every equation whose form in qpbench differs from the book's print.

Each :class:`Erratum` names the equation, the form as printed and as used, why, and runs a
demonstration (:meth:`Erratum.demonstrate`): the printed form side by side with the used one,
and what the printed form does (:data:`OUTCOMES`). ``qpbench errata`` prints the ledger;
``qpbench errata --demo KEY`` runs one row's demonstration. Equations the code implements as
printed are not listed (the audit covered the formulations, constraints, networks and
adaptation laws of Sects. 1.2-1.3, 2.2-2.3, 3.2-3.3, 4.2-4.3, 5.2-5.3 and 6.2-6.4; differences
of notation alone, e.g. ``J`` for ``J_hat`` where the text says which, are not listed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from qpbench.diagnostics import compute_feasibility
from qpbench.exceptions import ProblemError, ScenarioError
from qpbench.problems.blocks.limits import JointLimits, compute_escape_velocity_box
from qpbench.problems.book import Ch5Compliance, get_scenario
from qpbench.problems.ch6.motion_force import compute_task_matrix
from qpbench.problems.loop.simulation import simulate
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.solvers import get_solver
from qpbench.tolerances import PROFILES

#: Verdicts of a network that does not reach the optimum (:mod:`~qpbench.rnn.verification`).
NOT_AT_OPTIMUM = ("does not converge within budget", "converges elsewhere", "diverges")
#: What the printed form does in its demonstration.
OUTCOMES = (
    "diverges",
    "does not converge",
    "infeasible",
    "undefined",
    "wrong sign of the effect",
    "loses the effect",
    "no difference",
)


@dataclass(frozen=True)
class Demonstration:
    """The printed and the used form run side by side: what each gave, and the outcome."""

    printed: str
    used: str
    outcome: str


@dataclass(frozen=True)
class Erratum:
    """One ledger row.

    Attributes
    ----------
    key :
        Short name (``1.26d``), for ``qpbench errata --demo KEY``.
    equations, section :
        Book equations and section.
    printed, used :
        The form as printed and as qpbench uses it.
    why :
        Why the used form differs.
    outcome :
        What the demonstration finds the printed form does (one of :data:`OUTCOMES`).
    run :
        The demonstration: ``run(fast)`` (``fast`` shortens closed loops for the tests).
    """

    key: str
    equations: str
    section: str
    printed: str
    used: str
    why: str
    outcome: str
    run: Callable[[bool], Demonstration]

    @property
    def command(self) -> str:
        """The command that shows the difference."""
        return f"qpbench errata --demo {self.key}"

    def demonstrate(self, fast: bool = False) -> Demonstration:
        """Run the printed and the used form side by side."""
        return self.run(fast)


def _simulate(name: str, duration: float, **overrides):
    scenario = get_scenario(name, duration=duration, **overrides)
    return simulate(scenario, get_solver("daqp"), PROFILES["high"])


def _final(trajectory, measure: str) -> float:
    return float(trajectory.measures[measure][-1])


def _suite_problem(chapter: int) -> tuple[QP, np.ndarray]:
    from qpbench.suites import load_suite

    for qp in load_suite("default"):
        reference = compute_reference(qp)
        if qp.metadata.chapter == chapter and reference.certified and reference.x is not None:
            return qp, reference.x
    raise ScenarioError(f"no certified chapter-{chapter} problem in the default suite")


def _verdicts(printed: str, used: str, chapter: int, expected_printed: tuple[str, ...], outcome: str) -> Demonstration:
    from qpbench.rnn.verification import VERDICTS, judge

    qp, x_ref = _suite_problem(chapter)
    a, b = judge(printed, qp, x_ref), judge(used, qp, x_ref)
    found = outcome if a.verdict in expected_printed and b.verdict == VERDICTS[0] else "no difference"
    return Demonstration(f"{printed} on {qp.problem_id}: {a.verdict}", f"{used}: {b.verdict}", found)


def _ch1_adaptation(fast: bool) -> Demonstration:
    duration = 1.0 if fast else 3 * np.pi
    printed = _simulate("ch1-circle-estimation", duration)
    used = _simulate("ch1-circle-estimation-filter-only", duration)
    start = float(printed.measures["parameter_error"][0])
    a, b = _final(printed, "parameter_error"), _final(used, "parameter_error")
    outcome = "diverges" if not a <= 2 * start and b < start else "no difference"
    return Demonstration(
        f"length error {start:.3g} -> {a:.3g} m in {duration:.3g} s", f"{start:.3g} -> {b:.3g} m", outcome
    )


def _drift_at_period(**overrides) -> float:
    trajectory = _simulate("ch1-circle-repeatability-corrected", np.pi + 0.01, **overrides)
    return float(trajectory.measures["joint_drift"][int(round(np.pi / 1e-3))])


def _ch1_damping(fast: bool) -> Demonstration:
    a, b = _drift_at_period(damp_theta_dot_j=False), _drift_at_period()
    outcome = "loses the effect" if a > 10 * b else "no difference"
    return Demonstration(f"||theta - theta_ini|| at T = {a:.3g} rad", f"{b:.3g} rad", outcome)


def _ch1_gain(fast: bool) -> Demonstration:
    a, b = _drift_at_period(K_constant=1.0), _drift_at_period()
    outcome = "loses the effect" if a > 10 * b else "no difference"
    return Demonstration(f"||theta - theta_ini|| at T = {a:.3g} rad (gain 1)", f"{b:.3g} rad (K(t) of (1.27))", outcome)


def _objective_scale(fast: bool) -> Demonstration:
    qp, _ = _suite_problem(2)
    doubled = QP(2.0 * qp.P, 2.0 * qp.q, qp.G, qp.h, qp.A, qp.b, qp.lb, qp.ub)
    solver = get_solver("daqp")
    a, b = solver.solve(doubled, PROFILES["high"]), solver.solve(qp, PROFILES["high"])
    if a.x is None or b.x is None or a.y is None or b.y is None:
        raise ScenarioError(f"daqp found no solution on {qp.problem_id}: {a.reason or b.reason}")
    distance = float(np.max(np.abs(a.x - b.x)))
    ratio = float(np.max(np.abs(a.y)) / np.max(np.abs(b.y)))
    outcome = "no difference" if distance < 1e-9 else "wrong sign of the effect"
    return Demonstration(
        f"u^T u on {qp.problem_id}: |u - u'| = {distance:.1g}, multipliers x {ratio:.3g}", "1/2 u^T u", outcome
    )


def _empty_box(fast: bool) -> Demonstration:
    limits = JointLimits.symmetric(1, 1.0, 2.0)
    theta, alpha = np.array([1.5]), 8.0  # 0.5 rad past the limit, more than dtheta_max / alpha
    lb_printed = np.maximum(alpha * (limits.theta_min - theta), limits.dtheta_min)
    ub_printed = np.minimum(alpha * (limits.theta_max - theta), limits.dtheta_max)
    try:
        QP(np.eye(1), np.zeros(1), lb=lb_printed, ub=ub_printed)
        printed, outcome = f"[{lb_printed[0]:g}, {ub_printed[0]:g}]", "no difference"
    except ProblemError:
        printed, outcome = f"empty box [{lb_printed[0]:g}, {ub_printed[0]:g}]: no QP", "infeasible"
    lb, ub = compute_escape_velocity_box(theta, limits, alpha)
    return Demonstration(printed, f"[{lb[0]:g}, {ub[0]:g}] rad/s: back at full speed", outcome)


def _ch3_inputs():
    scenario = get_scenario("ch3-fixed-points")
    return scenario._inputs(scenario.initial_state(), 0.0)


def _admittance_sign(fast: bool) -> Demonstration:
    from qpbench.problems.ch3.admittance import compute_admittance_velocity

    inputs = _ch3_inputs()
    n = inputs.normal
    inputs = replace(inputs, x_d=inputs.x - 1e-3 * n, xd_dot=np.zeros(3), F_d=0.0)  # 1 mm off along the normal
    e = n @ (inputs.x - inputs.x_d)
    printed = n @ ((-inputs.K_p * (inputs.x_d - inputs.x)) / inputs.K_d)  # (3.5): K_d^{-1} K_p (x_d - x) with a minus
    used = n @ compute_admittance_velocity(inputs)[:3]
    outcome = "wrong sign of the effect" if printed * e > 0 > used * e else "no difference"
    return Demonstration(
        f"normal error {e:.3g} m, normal velocity {printed:.3g} m/s (error grows)",
        f"{used:.3g} m/s (error shrinks)",
        outcome,
    )


def _late_failures(trajectory, after: float) -> int:
    """Ticks after ``after`` seconds on which the solver found no solution."""
    return sum(s.value != "solved" for t, s in zip(trajectory.t, trajectory.status) if t >= after)


def _tangent_law(fast: bool) -> Demonstration:
    duration = 2.0 if fast else 5.0
    printed = _simulate("ch3-fixed-points", duration, k_position=None)
    used = _simulate("ch3-fixed-points", duration)
    a, b = _late_failures(printed, duration / 2), _late_failures(used, duration / 2)
    outcome = "infeasible" if a > 2 * b + 10 else "no difference"
    ticks = int(round(duration / 2 / 1e-3))
    return Demonstration(
        f"{a} of the last {ticks} ticks infeasible (tangential gain K_p/K_d = 300 1/s)", f"{b} (gain 8 1/s)", outcome
    )


def _orientation(fast: bool) -> Demonstration:
    duration = 1.0 if fast else 3.0
    a = _final(_simulate("ch3-fixed-points", duration, orientation=False), "orientation_error")
    b = _final(_simulate("ch3-fixed-points", duration), "orientation_error")
    outcome = "loses the effect" if a > 10 * b else "no difference"
    return Demonstration(f"orientation error {a:.3g} rad after {duration:g} s", f"{b:.3g} rad", outcome)


def _angle_limits(fast: bool) -> Demonstration:
    limits, dt = JointLimits.symmetric(1, 2.0, 2.0), 1e-3
    theta = np.array([2.0 - 1e-3])
    printed_theta = theta + dt * limits.dtheta_max  # (3.10d) alone: full speed towards the limit
    _, ub = compute_escape_velocity_box(theta, limits, 8.0)
    used_theta = theta + dt * ub
    outcome = "loses the effect" if printed_theta[0] > 2.0 >= used_theta[0] else "no difference"
    return Demonstration(
        f"one 1 ms tick from 1.999 rad: {printed_theta[0]:.4g} rad (past the 2 rad limit)",
        f"{used_theta[0]:.4g} rad",
        outcome,
    )


def _ch3_projection(fast: bool) -> Demonstration:
    duration = 0.5 if fast else 2.0
    unbounded = ((-np.inf, -np.inf), (np.inf, np.inf))
    b = _final(_simulate("ch3-fixed-points", duration), "K_d_hat")
    unprojected = _simulate("ch3-fixed-points", duration, W_bounds=unbounded)
    if unprojected.divergence is not None:  # the estimate left (0, inf): (3.9) divides by it
        a, printed = np.inf, f"the run stops: {unprojected.divergence}"
    else:
        a = _final(unprojected, "K_d_hat")
        printed = f"K_d estimate {a:.3g} after {duration:g} s (true 20)"
    outcome = "diverges" if not 0 < a < 1e4 and 5 <= b <= 100 else "no difference"
    return Demonstration(printed, f"{b:.3g}", outcome)


def _ch5_rows(fast: bool) -> Demonstration:
    settle = 1.0
    scenario = get_scenario("ch5-wall")
    assert isinstance(scenario, Ch5Compliance)  # the wall scenario of chapter 5
    state = {**scenario.initial_state(), "theta": _simulate("ch5-wall", settle).theta[-1]}
    qp = scenario.build_qp(state, settle, "ch5-wall-settled")
    key_points, _ = scenario.robot.compute_key_points(state["theta"])
    D = key_points @ scenario.obstacles[0].normal - scenario.obstacles[0].point @ scenario.obstacles[0].normal
    k = scenario.g.gain
    assert qp.h is not None  # the wall is an inequality block
    h = qp.h.copy()
    rows = qp.block("obstacle").rows
    h[rows] = -k * (D**2 - scenario.d)  # (5.10): n^T J theta_dot >= k (||AB||^2 - d), static wall
    printed = QP(qp.P, qp.q, qp.G, h, qp.A, qp.b, qp.lb, qp.ub)
    a, b = compute_feasibility(printed), compute_feasibility(qp)
    outcome = "infeasible" if a is False and b is True else "no difference"
    return Demonstration(
        f"after {settle:g} s ({D.min():.3g} m from the wall): feasible = {a}", f"feasible = {b}", outcome
    )


def _ch5_force(fast: bool) -> Demonstration:
    duration = 1.0 if fast else 5.0
    a = _final(_simulate("ch5-wall", duration, task_force="measured"), "force_error")
    b = _final(_simulate("ch5-wall", duration), "force_error")
    outcome = "loses the effect" if a > 10 * b and a > 1.0 else "no difference"
    return Demonstration(f"force error {a:.3g} N after {duration:g} s", f"{b:.3g} N", outcome)


def _ch6_state():
    scenario = get_scenario("ch6-fixed-point")
    state = scenario.initial_state()
    return scenario, state, scenario.build_qp(state, 0.0, "ch6-start")


def _ch6_reference_rate(fast: bool) -> Demonstration:
    scenario, state, qp = _ch6_state()
    robot = scenario.robot
    A = compute_task_matrix(np.eye(2), scenario.k_f)
    x, x_d = robot.compute_position(state["theta"]), scenario.path(0.0)[0]
    try:
        A @ x - x_d  # (6.16) as printed: k (A f(theta) - x_d)
        printed, outcome = "evaluates", "no difference"
    except ValueError:
        printed, outcome = f"A f(theta) has {A.shape[0]} rows, x_d {x_d.shape[0]}: not defined", "undefined"
    return Demonstration(printed, "k (A (f(theta) - x_d) - r_d), the error of (6.14)", outcome)


def _ch6_torque_rows(fast: bool) -> Demonstration:
    scenario, state, qp = _ch6_state()
    n = qp.n
    J = scenario.robot.compute_jacobian(state["theta"])
    tau, H = J.T @ state["F"], np.zeros((n, n))
    try:  # (6.18) as printed: H omega - beta (tau_max - tau) J^T + F_d'
        H @ np.zeros(n) - scenario.beta * (10.0 - tau) * J.T + np.zeros(2)
        printed, outcome = "evaluates", "no difference"
    except ValueError:
        printed, outcome = (
            f"beta (tau_max - tau) J^T is {n} x {J.shape[0]}, H omega has {n} rows: not defined",
            "undefined",
        )
    return Demonstration(printed, "H omega + J^T F_d' - beta (tau_max - tau) <= 0 (rows torque_rate)", outcome)


def _ch6_half_gradient(fast: bool) -> Demonstration:
    from qpbench.rnn.variants import build_ch6_corrected, build_generic

    qp, _ = _suite_problem(6)
    reference = compute_reference(qp)
    assert reference.x is not None and reference.y is not None and reference.z is not None  # certified
    residuals = []
    for build in (build_ch6_corrected, build_generic):
        network = build(qp)
        xi = np.concatenate([reference.x, network.y_sign * reference.y, network.z_sign * reference.z])
        residuals.append(network.natural_residual(xi) / max(1.0, float(np.max(np.abs(network.c)))))
    outcome = "no difference" if max(residuals) < 1e-6 else "does not converge"
    return Demonstration(
        f"relative natural residual at the optimum {residuals[0]:.2g}", f"{residuals[1]:.2g} (full gradient)", outcome
    )


def _ch6_multiplier_sign(fast: bool) -> Demonstration:
    from qpbench.rnn.variants import build_ch6_corrected, build_ch6_printed

    qp, _ = _suite_problem(6)
    growth = [
        float(np.max(np.linalg.eigvals(build(qp).linear_rate()).real))
        for build in (build_ch6_printed, build_ch6_corrected)
    ]
    outcome = "diverges" if growth[0] > 1e-9 >= growth[1] else "no difference"
    return Demonstration(
        f"largest real part of the linearised rate {growth[0]:.3g} (unstable)", f"{growth[1]:.3g}", outcome
    )


def _ch6_stiffness(fast: bool) -> Demonstration:
    duration = 3.0 if fast else 10.0
    a = _final(_simulate("ch6-fixed-point-kf-as-printed", duration), "force_error")
    b = _final(_simulate("ch6-fixed-point", duration), "force_error")
    outcome = "does not converge" if a > 1.0 and b < 0.1 * a else "no difference"
    return Demonstration(f"force error {a:.3g} N after {duration:g} s (k_f = 1e6 N/m)", f"{b:.3g} N (1e3 N/m)", outcome)


ERRATA: tuple[Erratum, ...] = (
    Erratum(
        "1.25",
        "(1.24)-(1.26c)",
        "1.3.1 (3)",
        "alpha = theta_ini - theta (1.25) and theta_n' = (I - J^+ J)(theta_ini - theta) (1.26c): no K",
        "theta_n' = (I - J^+ J) K(t) (theta_ini - theta), K(t) of (1.27)",
        "(1.23)-(1.24) define alpha as the gradient of F = -K |theta - theta_ini|^2 / 2, and (1.27) "
        "sets K over time: (1.25) drops the K that (1.27) schedules",
        "loses the effect",
        _ch1_gain,
    ),
    Erratum(
        "1.26b",
        "(1.26b)",
        "1.3.1 (3)",
        "theta_j' = int [J^+ (...) - (k1 + k2) theta_dot] dt: damps the whole theta_dot",
        "damps theta_dot_j only",
        "theta_dot includes the null-space term (1.26c), which the integrator then cancels: the arm "
        "does not return to theta_ini",
        "loses the effect",
        _ch1_damping,
    ),
    Erratum(
        "1.26d",
        "(1.15), (1.26d)",
        "1.3.1 (2)",
        "a_hat' = k1 Y^T (dx_hat + k1 e) + k3 Y^T e - W^T Gamma (W a_hat - y)",
        "a_hat' = -W^T Gamma (W a_hat - y) (filter term only)",
        "the proof (1.20) takes d(a_tilde)/dt = +d(a_hat)/dt with a_tilde = a - a_hat; with either "
        "sign the error terms drive the estimates away",
        "diverges",
        _ch1_adaptation,
    ),
    Erratum(
        "2.10a",
        "(2.10a), (3.7a), (3.10a), (5.11a)",
        "2.3.2, 3.3, 5.2",
        "min u^T u (chapter 4 prints 1/2 u^T u, and so do the Lagrangians (2.11), (4.12))",
        "min 1/2 u^T u (P = I) in every chapter",
        "one canonical form; the same minimizer, multipliers half of those of u^T u",
        "no difference",
        _objective_scale,
    ),
    Erratum(
        "2.10c",
        "(2.10c), (4.11c), (5.11c), (6.17)",
        "2.3.2",
        "u_min = max(alpha (theta_min - theta), dtheta_min), u_max = min(alpha (theta_max - theta), dtheta_max)",
        "the same, clipped to [dtheta_min, dtheta_max]: a joint more than dtheta_max / alpha past a "
        "limit gets the single point 'back at full speed'",
        "past a limit the printed box is empty and the QP has no solution (a lagging network gets there)",
        "infeasible",
        _empty_box,
    ),
    Erratum(
        "3.5",
        "(3.5)",
        "3.2",
        "x_r' = K_d^-1 F - K_d^-1 K_p (x_d - x) + xd'",
        "x_r' = K_d^-1 F - K_d^-1 K_p (x - x_d) + xd' ((3.4) solved for x', as (3.7c) and (3.9))",
        "(3.5) contradicts (3.4) and (3.7c): the position term has the wrong sign",
        "wrong sign of the effect",
        _admittance_sign,
    ),
    Erratum(
        "3.8b",
        "(3.8b)",
        "3.3.1",
        "eps l' = -K_d^-1 F_d + K_d^-1 K_p (x - x_d) - xd' (no J omega)",
        "eps l' = J omega - x_r' (3.11b)",
        "without J omega the multiplier dynamics do not see the joint velocity: no equilibrium at the KKT point",
        "does not converge",
        lambda fast: _verdicts("rnn-ch3-printed", "rnn-ch3-corrected", 3, NOT_AT_OPTIMUM, "does not converge"),
    ),
    Erratum(
        "3.9",
        "(3.9), (3.10b)",
        "3.3.2, Remark 3.1",
        "x_r' = K_d^-1 F_d - K_d^-1 K_p (x - x_d) + xd' with scalar K_p, K_d in every direction",
        "the admittance law along the normal, tangential feedback 8 (x_d - x) (1/s)",
        "scalar gains act along the normal (Remark 3.1); taken isotropically they give a tangential "
        "gain K_p/K_d = 300 1/s, which the 2 rad/s limits cannot follow",
        "infeasible",
        _tangent_law,
    ),
    Erratum(
        "3.10b-orientation",
        "(3.10b)",
        "3.4.1",
        "J(theta, a_hat) omega = x_r' on the position rows only",
        "plus three orientation rows, 8 log(R_d R^T) (1/s), holding the initial orientation",
        "Sect. 3.4 holds the tool's orientation; without rows for it the redundancy lets it drift",
        "loses the effect",
        _orientation,
    ),
    Erratum(
        "3.10c",
        "(3.7d), (3.10c)",
        "3.3.2",
        "theta^- <= theta <= theta^+ in a QP over omega",
        "the escape-velocity box of (2.10c)",
        "the angles are not decision variables of the velocity QP: the printed limit constrains nothing",
        "loses the effect",
        _angle_limits,
    ),
    Erratum(
        "3.11c",
        "(3.11c)",
        "3.3.2",
        "W' = -Gamma1 eta (F_d - F)^T",
        "the same, projected onto K_p in [1000, 20000], K_d in [5, 100]",
        "discretised at 1 ms, Gamma1 = diag(5000, 3000) overshoots on the first ticks of the book's start",
        "diverges",
        _ch3_projection,
    ),
    Erratum(
        "4.24",
        "(4.24)",
        "4.3.2",
        "F_3 = -J_o theta_dot* - B",
        "F_3 = B - J_o theta_dot ((4.15c))",
        "the printed F_3 has the sign of B flipped (and the optimum theta_dot* inside the map)",
        "does not converge",
        lambda fast: _verdicts("rnn-ch4-424-printed", "rnn-ch4-printed", 4, NOT_AT_OPTIMUM, "does not converge"),
    ),
    Erratum(
        "5.8",
        "(5.5d), (5.6c), (5.8), (5.10)",
        "5.2",
        "||A_i B_j||^2 >= d, enforced as n^T J theta_dot >= k (||A_i B_j||^2 - d) + n^T B_j'",
        "-n^T J theta_dot <= k (|A_i B_j| - d) - n^T B_j' (chapter 4's (4.8), g(D) = k D)",
        "the printed rate pushes every key point away at k (D^2 - d) m/s wherever it is, and squares "
        "the distance that (5.9) differentiates unsquared",
        "infeasible",
        _ch5_rows,
    ),
    Erratum(
        "5.11b",
        "(5.6b), (5.11b), (5.15b)",
        "5.2",
        "J theta_dot = K_d^-1 F - K_p K_d^-1 dx + xd' with the measured force F",
        "the desired force F_d in its place",
        "with F the force has no reference: the arm tracks the path and never presses",
        "loses the effect",
        _ch5_force,
    ),
    Erratum(
        "5.15a",
        "(5.15a)",
        "5.3",
        "eps theta_dot' = -theta_dot + P(theta_dot - theta_dot / ||theta_dot||^2 + J^T l1 - J_o^T l2)",
        "the form of (4.15a): P(J^T l1 - J_o^T l2)",
        "theta_dot / ||theta_dot||^2 is undefined at Algorithm 4's start theta_dot = 0 and is not the "
        "gradient of the objective",
        "undefined",
        lambda fast: _verdicts("rnn-ch5-printed", "rnn-ch5-corrected", 5, ("undefined at the start",), "undefined"),
    ),
    Erratum(
        "6.16",
        "(6.16)",
        "6.3.2",
        "A J theta_dot = r_d' + A xd' - k (A f(theta) - x_d)",
        "A J theta_dot = r_d' + A xd' - k (A (f(theta) - x_d) - r_d)",
        "(6.14)-(6.15) give the error A (f(theta) - x_d) - r_d",
        "undefined",
        _ch6_reference_rate,
    ),
    Erratum(
        "6.18",
        "(6.18)",
        "6.3.2",
        "g = [beta (tau_min - tau) - J^T F_d' - H omega, H omega - beta (tau_max - tau) J^T + F_d']",
        "g = [beta (tau_min - tau) - J^T F_d' - H omega, H omega + J^T F_d' - beta (tau_max - tau)]",
        "the second half follows from tau' = H omega + J^T F_d' as the first does",
        "undefined",
        _ch6_torque_rows,
    ),
    Erratum(
        "6.23a",
        "(6.23a)",
        "6.4",
        "gradient H^T J^T F_d + J^T A^T (A J omega - r_r): half the quadratic term's gradient of (6.20a)",
        "kept as printed in rnn-ch6-*; the generic networks use the full gradient",
        "on the feasible set the quadratic term vanishes, so the equilibria agree",
        "no difference",
        _ch6_half_gradient,
    ),
    Erratum(
        "6.23c",
        "(6.23c)",
        "6.4",
        "eps l2' = l2 - (l2 + g)^+",
        "eps l2' = -l2 + (l2 + g)^+ (the sign of (4.15c), (5.15c))",
        "the printed sign makes the multiplier dynamics unstable",
        "diverges",
        _ch6_multiplier_sign,
    ),
    Erratum(
        "6.5.1-kf",
        "Sect. 6.5.1 (k_f)",
        "6.5.1",
        "k_f = 1000 N/mm",
        "k_f = 1000 N/m in the closed loops (the printed value runs as ch6-fixed-point-kf-as-printed)",
        "with 1e6 N/m the fixed point never settles in contact; 1000 N/m gives the book's steady torques",
        "does not converge",
        _ch6_stiffness,
    ),
)


def get_erratum(key: str) -> Erratum:
    """The ledger row ``key``.

    Raises
    ------
    ScenarioError
        If no row has that key.
    """
    for erratum in ERRATA:
        if erratum.key == key:
            return erratum
    raise ScenarioError(f"no erratum '{key}', expected one of {[e.key for e in ERRATA]}")
