"""The numeric claims of the book's numerical sections, as data, and how each is measured.

Each :class:`Claim` names its section, the book's value, the quantity and how qpbench measures
it on a closed-loop run with any solver in the loop. A claim whose experiment qpbench does not
simulate yet is reported ``not measurable``, with the reason; one measured but off the book's
value is ``not reproduced``, with the numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qpbench.progress import progress_bar
from qpbench.tolerances import CHECKS, PROFILES

from .metrics import STEADY_AFTER, compute_metrics
from .scenarios import fixed_controller, get_scenario
from .simulation import Trajectory, simulate

#: Verdicts.
REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE = "reproduced", "not reproduced", "not measurable"


@dataclass(frozen=True)
class Claim:
    """One claim of the book.

    Attributes
    ----------
    key :
        Identifier, e.g. ``ch4-steady-error``.
    section :
        Book section (and figure).
    text :
        The claim in the book's words.
    quantity :
        What is measured, with its unit.
    book_value :
        The book's number (text).
    scenarios :
        Scenarios the measurement runs (none: not simulated yet).
    measure :
        ``measure(runs) -> float`` from ``{scenario: (trajectory, scenario object)}``.
    holds :
        ``holds(value) -> bool``: does the measurement reproduce the claim?
    missing :
        Why the claim cannot be measured yet (empty when it can).
    """

    key: str
    section: str
    text: str
    quantity: str
    book_value: str
    scenarios: tuple[str, ...] = ()
    measure: Callable[[dict], float] | None = None
    holds: Callable[[float], bool] | None = None
    missing: str = ""


def _metric(scenario: str, name: str) -> Callable[[dict], float]:
    def measure(runs: dict) -> float:
        trajectory, simulated = runs[scenario]
        return compute_metrics(trajectory, simulated)[name]

    return measure


def _steady(scenario: str, measure_name: str, after: float = STEADY_AFTER) -> Callable[[dict], float]:
    """Largest value of a per-tick measure after the steady time (default t > 5 s)."""

    def measure(runs: dict) -> float:
        trajectory = runs[scenario][0]
        return float(trajectory.measures[measure_name][trajectory.t > after].max())

    return measure


def _drift_at_periods(scenario: str) -> Callable[[dict], float]:
    """Largest ``||theta - theta_ini||`` (rad) at the ends of the periods after the first."""

    def measure(runs: dict) -> float:
        trajectory, simulated = runs[scenario]
        ends = np.arange(2, int(simulated.duration / simulated.period + 1e-9) + 1) * simulated.period
        ticks = np.minimum(np.round(ends / simulated.dt).astype(int), len(trajectory.t)) - 1
        return float(trajectory.measures["joint_drift"][ticks].max())

    return measure


def _final(scenario: str, measure_name: str) -> Callable[[dict], float]:
    """Value of a per-tick measure at the end of the run."""
    return lambda runs: float(runs[scenario][0].measures[measure_name][-1])


def _settling_time(scenario: str, threshold: float, until: float = np.inf) -> Callable[[dict], float]:
    """First time after which the tracking error stays below ``threshold`` (s) up to ``until``; inf if never."""

    def measure(runs: dict) -> float:
        trajectory: Trajectory = runs[scenario][0]
        window = trajectory.t < until
        above = np.flatnonzero(trajectory.measures["tracking_error"][window] >= threshold)
        if above.size == 0:
            return 0.0
        return float(trajectory.t[above[-1] + 1]) if above[-1] + 1 < window.sum() else np.inf

    return measure


def _objective_difference_share(
    scenario: str, baseline: str, window: tuple[float, float], after: float = 0.5
) -> Callable[[dict], float]:
    """Share of ``int | ||u||^2 - ||u_baseline||^2 | dt`` over ``t > after`` that falls in ``window``."""

    def measure(runs: dict) -> float:
        trajectory, baseline_run = runs[scenario][0], runs[baseline][0]
        difference = np.abs(np.sum(trajectory.u**2, axis=1) - np.sum(baseline_run.u**2, axis=1))
        t = trajectory.t
        inside = (t >= window[0]) & (t <= window[1])
        return float(difference[inside].sum() / difference[t > after].sum())

    return measure


def _steady_torque(scenario: str) -> Callable[[dict], float]:
    """``||tau||`` (N m) at the end of the run."""

    def measure(runs: dict) -> float:
        return float(np.sqrt(runs[scenario][0].measures["torque_norm_sq"][-1]))

    return measure


def _reduction(measure_with: Callable, measure_without: Callable) -> Callable[[dict], float]:
    """Relative reduction ``1 - with / without`` (fraction); NaN when the baseline is zero."""

    def measure(runs: dict) -> float:
        baseline = measure_without(runs)
        return 1.0 - measure_with(runs) / baseline if baseline > 0 else np.nan

    return measure


def _near(value: float) -> Callable[[float], bool]:
    return lambda measured: abs(measured - value) <= CHECKS["claim_relative"] * abs(value)


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "ch1-error",
        "1.4.2, Fig. 1.3b",
        "tracking error < 1 mm with parameter estimation ((1.26d) as printed)",
        "max error for t > T (m)",
        "< 1e-3",
        ("ch1-circle-estimation",),
        _steady("ch1-circle-estimation", "tracking_error", after=np.pi),
        lambda v: v < 1e-3,
    ),
    Claim(
        "ch1-error-corrected",
        "1.4.2, Fig. 1.3b",
        "the same with the filter-only adaptation law",
        "max error for t > T (m)",
        "< 1e-3",
        ("ch1-circle-estimation-filter-only",),
        _steady("ch1-circle-estimation-filter-only", "tracking_error", after=np.pi),
        lambda v: v < 1e-3,
    ),
    Claim(
        "ch1-repeat",
        "1.4.3, Fig. 1.4d",
        "||theta - theta_ini|| = 0 at t = T, 2T, ... ((1.26) as printed)",
        "max drift at t = 2T, 3T (rad)",
        "0",
        ("ch1-circle-repeatability",),
        _drift_at_periods("ch1-circle-repeatability"),
        lambda v: v < CHECKS["claim_joint_drift"],
    ),
    Claim(
        "ch1-repeat-corrected",
        "1.4.3, Fig. 1.4d",
        "the same with theta_dot_j damped and filter-only adaptation",
        "max drift at t = 2T, 3T (rad)",
        "0",
        ("ch1-circle-repeatability-corrected",),
        _drift_at_periods("ch1-circle-repeatability-corrected"),
        lambda v: v < CHECKS["claim_joint_drift"],
    ),
    Claim(
        "ch2-settling",
        "2.4.3, Fig. 2.4b",
        "convergence time about 0.5 s (circle)",
        "time until error < 1 mm (s)",
        "~0.5",
        ("ch2-circle",),
        _settling_time("ch2-circle", 1e-3),
        lambda v: v <= 1.0,
    ),
    Claim(
        "ch2-fixed-point-settling",
        "2.4.2, Fig. 2.3b",
        "regulation error converges in about 0.5 s",
        "time until error < 1 mm (s)",
        "~0.5",
        ("ch2-fixed-point",),
        _settling_time("ch2-fixed-point", 1e-3),
        lambda v: v <= 1.0,
    ),
    Claim(
        "ch2-speed-limit",
        "2.4.2-2.4.4",
        "u never exceeds its limit |u| <= 2 rad/s",
        "limit violation (rad/s)",
        "0",
        ("ch2-circle",),
        _metric("ch2-circle", "dtheta_limit_violation"),
        lambda v: v <= 1e-9,
    ),
    Claim(
        "ch3-limits",
        "3.4.3 (1), Fig. 3.5",
        "joint angles and velocities never exceed their limits",
        "largest angle or velocity limit violation (rad, rad/s)",
        "0",
        ("ch3-fixed-points",),
        lambda runs: max(
            _metric("ch3-fixed-points", "theta_limit_violation")(runs),
            _metric("ch3-fixed-points", "dtheta_limit_violation")(runs),
        ),
        lambda v: v <= 1e-9,
    ),
    Claim(
        "ch3-settling",
        "3.4.3 (1), Fig. 3.5a",
        "the stabilization time is about 0.5 s (fixed point P1)",
        "time until the tracking error stays < 1 mm, before the switch to P2 at 5 s (s)",
        "~0.5",
        ("ch3-fixed-points",),
        _settling_time("ch3-fixed-points", 1e-3, until=5.0),
        lambda v: v <= 1.0,
    ),
    Claim(
        "ch3-force",
        "3.4.3 (1), Fig. 3.5",
        "contact force converges to F_d = 20 N with adapting K_p, K_d",
        "force error at the end (N)",
        "0",
        ("ch3-fixed-points",),
        _final("ch3-fixed-points", "force_error"),
        lambda v: v <= CHECKS["claim_force_error"],
    ),
    Claim(
        "ch3-jmpi-speed",
        "3.4.2, Fig. 3.4b",
        "the JMPI output is big at the start, ||theta_dot|| about 20 rad/s",
        "peak ||u|| with JMPI (rad/s)",
        "~20",
        ("ch3-comparison-jmpi",),
        _metric("ch3-comparison-jmpi", "peak_speed"),
        _near(20.0),
    ),
    Claim(
        "ch3-jmpi-limit",
        "3.4.2, Fig. 3.4c",
        "with JMPI theta_6 exceeds its upper bound during 0.2-1 s",
        "largest joint-angle limit violation with JMPI (rad)",
        "> 0",
        ("ch3-comparison-jmpi",),
        _metric("ch3-comparison-jmpi", "theta_limit_violation"),
        lambda v: v > 0,
    ),
    Claim(
        "ch3-comparison-limits",
        "3.4.2, Fig. 3.4e-f",
        "the QP controller keeps joint angles and speeds in their limits",
        "largest angle or velocity limit violation (rad, rad/s)",
        "0",
        ("ch3-comparison",),
        lambda runs: max(
            _metric("ch3-comparison", "theta_limit_violation")(runs),
            _metric("ch3-comparison", "dtheta_limit_violation")(runs),
        ),
        lambda v: v <= 1e-9,
    ),
    Claim(
        "ch4-steady-error",
        "4.4.2, Fig. 4.3c",
        "steady tracking error < 1e-4 m",
        "max error for t > 5 s (m)",
        "< 1e-4",
        ("ch4-single-obstacle",),
        _metric("ch4-single-obstacle", "steady_tracking_error_max"),
        lambda v: v < CHECKS["ch4_steady_tracking_error"],
    ),
    Claim(
        "ch4-distance",
        "4.4.2, Fig. 4.3d",
        "||A1 O1|| held at d = 0.1 m",
        "min key-point distance (m)",
        "0.1",
        ("ch4-single-obstacle",),
        _metric("ch4-single-obstacle", "min_obstacle_distance"),
        lambda v: v >= 0.1 - CHECKS["ch4_rnn_distance_dip"],
    ),
    Claim(
        "ch4-classk-distance",
        "4.4.3, Fig. 4.4b",
        "with the same gain K the minimum distance is about 0.08 m",
        "min key-point distance, g = K|D|^2 (m)",
        "0.08",
        ("ch4-classk-quadratic",),
        _metric("ch4-classk-quadratic", "min_obstacle_distance"),
        _near(0.08),
    ),
    Claim(
        "ch5-distance",
        "5.4.3, Fig. 5.2f",
        "minimum distance to the wall about 0.01 m",
        "min distance (m)",
        "0.01",
        ("ch5-wall",),
        _metric("ch5-wall", "min_obstacle_distance"),
        _near(0.01),
    ),
    Claim(
        "ch5-force",
        "5.4.3, Fig. 5.2c",
        "contact force converges to 20 N with the wall",
        "force error, t > 5 s (N)",
        "0",
        ("ch5-wall",),
        _steady("ch5-wall", "force_error"),
        lambda v: v <= CHECKS["claim_force_error"],
    ),
    Claim(
        "ch5-estimates",
        "5.4.4, Fig. 5.4e",
        "K_p_hat converges to the real K_p = 5000 (from 4000)",
        "final K_p_hat (N/m)",
        "5000",
        ("ch5-wall-uncertain",),
        _final("ch5-wall-uncertain", "K_p_hat"),
        _near(5000.0),
    ),
    Claim(
        "ch5-jmpi-objective",
        "5.4.3, Fig. 5.3f",
        "the objective ||theta_dot||^2 differs from the JMPI one at about t = 1.2-5 s (obstacle avoidance)",
        "share of the objective difference after 0.5 s that falls in 1.2-5 s",
        "most",
        ("ch5-wall", "ch5-wall-jmpi"),
        _objective_difference_share("ch5-wall", "ch5-wall-jmpi", (1.2, 5.0)),
        lambda v: v >= 0.5,
    ),
    Claim(
        "ch5-jmpi-wall",
        "5.4.3, Fig. 5.3f",
        "obstacle avoidance is not considered in the JMPI method",
        "min key-point distance to the wall with JMPI (m)",
        "< d = 0.01",
        ("ch5-wall-jmpi",),
        _metric("ch5-wall-jmpi", "min_obstacle_distance"),
        lambda v: v < 0.01,
    ),
    Claim(
        "ch6-line-jtau",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau drops 16.2 % (142 -> 119) on the line",
        "J_tau reduction (fraction)",
        "0.162",
        ("ch6-line", "ch6-line-without-optimization"),
        _reduction(_metric("ch6-line", "J_tau"), _metric("ch6-line-without-optimization", "J_tau")),
        _near(0.162),
    ),
    Claim(
        "ch6-line-jtau-values",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau = 119 with the torque objective (142 without)",
        "J_tau with optimization (N^2 m^2 s)",
        "119",
        ("ch6-line",),
        _metric("ch6-line", "J_tau"),
        _near(119.0),
    ),
    Claim(
        "ch6-line-jtau-baseline",
        "6.5.3 (2), Fig. 6.5d",
        "J_tau = 142 without the torque objective",
        "J_tau without optimization (N^2 m^2 s)",
        "142",
        ("ch6-line-without-optimization",),
        _metric("ch6-line-without-optimization", "J_tau"),
        _near(142.0),
    ),
    Claim(
        "ch6-arc-jtau",
        "6.5.3 (3), Fig. 6.6e",
        "J_tau drops 17.6 % (88.1 -> 72.6) on the arc",
        "J_tau reduction (fraction)",
        "0.176",
        ("ch6-arc", "ch6-arc-without-optimization"),
        _reduction(_metric("ch6-arc", "J_tau"), _metric("ch6-arc-without-optimization", "J_tau")),
        _near(0.176),
    ),
    Claim(
        "ch6-fixed-point-torque",
        "6.5.3 (1), Fig. 6.4d",
        "steady ||tau|| 4.3 -> 3.7 at the fixed point",
        "steady ||tau|| with optimization (N m)",
        "3.7",
        ("ch6-fixed-point",),
        _steady_torque("ch6-fixed-point"),
        _near(3.7),
    ),
    Claim(
        "ch6-fixed-point-torque-baseline",
        "6.5.3 (1), Fig. 6.4d",
        "steady ||tau|| 4.3 without optimization",
        "steady ||tau|| without optimization (N m)",
        "4.3",
        ("ch6-fixed-point-without-optimization",),
        _steady_torque("ch6-fixed-point-without-optimization"),
        _near(4.3),
    ),
)


#: What qpbench found behind the claims it does not reproduce (reference solver in the loop);
#: appended to the reason when a claim is not reproduced.
NOTES: dict[str, str] = {
    "ch1-error": "(1.26d) as printed makes the length estimates diverge; "
    "ch1-error-corrected keeps its filter term only",
    "ch1-repeat": "(1.26b) damps the whole theta_dot and so cancels the null-space repeatability term; "
    "ch1-repeat-corrected damps theta_dot_j",
    "ch2-settling": "the start is infeasible for 178 ticks and the (2.9) estimate with Gamma1 = 0.5 adapts slowly: "
    "the error stays at a few mm",
    "ch3-settling": "our start is 0.79 m from P1 (the book says ~0.2 m) and the first ticks are infeasible",
    "ch3-force": "with the projected (3.11c) K_p_hat climbs slowly (4500 -> ~4800 in 10 s: its rate is "
    "Gamma1 eta_1^2 with eta_1 = penetration ~4 mm)",
    "ch3-jmpi-speed": "our start is 0.79 m from P1 (the book says ~0.2 m), the book's P0 or P1 differs",
    "ch3-jmpi-limit": "with our start theta_6 stays within 2 rad under JMPI; only the speed limits are broken",
    "ch4-classk-distance": "a reference solver holds d exactly; the book's dip to 0.08 m is its network's lag",
    "ch5-estimates": "the interaction update moves K_p_hat only to ~4100 in 10 s (little excitation)",
    "ch6-line-jtau": "without the torque objective the QP's optimum is a set and the solver picks one, so the "
    "baseline (and the reduction) depends on the solver",
    "ch6-line-jtau-values": "J_tau scales with the squared force and the duration; the text fixes neither "
    "(20 - 2 cos 0.5t N over 20 s gives ~7x the book's values)",
    "ch6-line-jtau-baseline": "as ch6-line-jtau-values",
    "ch6-arc-jtau": "the arc's path speed is ours (the book gives none); many ticks are infeasible on the arc",
}


def evaluate_claims(make_solver: Callable, claims: tuple[Claim, ...] = CLAIMS, runs: dict | None = None) -> list[dict]:
    """Run the scenarios the claims need (each once) with ``make_solver(scenario)`` in the loop.

    Returns one row per claim: key, section, claim, book value, measured value, verdict, reason.
    ``runs``, if given, receives ``{scenario: (trajectory, scenario object)}`` (for figures), and
    scenarios already in it are not run again.
    """
    runs = {} if runs is None else runs
    rows = []
    for claim in progress_bar(claims, desc="qpbench claims", unit="claim"):
        row = {
            "claim": claim.key,
            "section": claim.section,
            "text": claim.text,
            "quantity": claim.quantity,
            "book": claim.book_value,
            "measured": np.nan,
        }
        if claim.missing:
            rows.append({**row, "verdict": NOT_MEASURABLE, "reason": claim.missing})
            continue
        for name in claim.scenarios:
            if name not in runs:
                scenario = get_scenario(name)
                solver = fixed_controller(scenario) or make_solver(scenario)
                runs[name] = (simulate(scenario, solver, PROFILES["mid"]), scenario)
        value = claim.measure(runs)
        failed = sum(runs[name][0].failures for name in claim.scenarios)
        verdict = REPRODUCED if np.isfinite(value) and claim.holds(value) else NOT_REPRODUCED
        reasons = [f"{failed} failed ticks (least-violation fallback)"] if failed else []
        if np.isnan(value):
            reasons.append("undefined: the baseline run is zero (no contact force ever built up)")
        elif np.isinf(value):
            reasons.append("never settles within the run")
        if verdict == NOT_REPRODUCED and claim.key in NOTES:
            reasons.append(NOTES[claim.key])
        reason = "; ".join(reasons)
        rows.append({**row, "measured": value, "verdict": verdict, "reason": reason})
    return rows
