"""The numbers the book reports for a closed-loop run (Sect. 2.4, 4.4)."""

from __future__ import annotations

import numpy as np

from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.trajectory import Trajectory

#: Time after which the tracking error counts as steady (s); Sect. 4.4.2 reads it off t > 5 s.
STEADY_AFTER = 5.0


def compute_metrics(trajectory: Trajectory, scenario: Scenario, steady_after: float = STEADY_AFTER) -> dict[str, float]:
    """The book's numbers for a run: tracking and force error, distances, limits, torque, estimates.

    Always: steady (t > ``steady_after``) and final tracking error (m), how far joint angles
    (rad) and commanded velocities (rad/s) went past the scenario's limits (0 when never), peak
    joint speed, failed ticks. Where the scenario measures them: steady and final force error
    (N); the smallest distance to an obstacle overall and per key point (m); ``J_tau =
    int ||tau||^2 dt`` (N^2 m^2 s), steady ``||tau||`` (N m) and the torque-limit violation (N m);
    the final value of every estimate (``*_hat``); the gap to the per-tick optimum (rad/s). A loop
    that diverged has them over the ticks before, and ``diverged_at_s``: the time it stopped (s).
    """
    t = trajectory.t
    error = trajectory.measures["tracking_error"]
    steady = error[t > steady_after] if np.any(t > steady_after) else error[-1:]
    limits = scenario.limits
    theta, u = trajectory.theta, trajectory.u
    metrics = {
        "steady_tracking_error_max": float(steady.max()),
        "steady_tracking_error_mean": float(steady.mean()),
        "final_tracking_error": float(error[-1]),
        "theta_limit_violation": float(max(np.max(theta - limits.theta_max), np.max(limits.theta_min - theta), 0.0)),
        "dtheta_limit_violation": float(max(np.max(u - limits.dtheta_max), np.max(limits.dtheta_min - u), 0.0)),
        "peak_speed": float(np.linalg.norm(u, axis=1).max()),
        "failed_ticks": trajectory.failures,
        "ticks": len(t),
    }
    if trajectory.divergence is not None:
        metrics["diverged_at_s"] = trajectory.divergence.t
    measures = trajectory.measures
    after = t > steady_after if np.any(t > steady_after) else t >= t[-1]
    if "force_error" in measures:
        metrics["steady_force_error_max"] = float(measures["force_error"][after].max())
        metrics["final_force_error"] = float(measures["force_error"][-1])
    if "min_distance" in measures:
        metrics["min_obstacle_distance"] = float(measures["min_distance"].min())
    for name in (key for key in measures if key.startswith("distance_")):
        metrics[f"min_{name}"] = float(measures[name].min())
    if "torque_norm_sq" in measures:
        metrics["J_tau"] = float(np.sum(measures["torque_norm_sq"]) * scenario.dt)
        metrics["steady_torque_norm"] = float(np.sqrt(measures["torque_norm_sq"][after]).mean())
    if "torque_max_abs" in measures:
        metrics["torque_limit_violation"] = float(max(np.max(measures["torque_max_abs"]) - scenario.tau_max, 0.0))
    for name in (key for key in measures if key.endswith("_hat")):
        metrics[f"final_{name}"] = float(measures[name][-1])
    if "gap" in measures:
        gap = trajectory.measures["gap"]
        metrics["gap_to_optimum_median"] = float(np.nanmedian(gap))
        metrics["gap_to_optimum_max"] = float(np.nanmax(gap))
    return metrics


#: What a sweep's row adds to :func:`compute_metrics`'s numbers (wall s, simulated s per wall s, s).
ROW_METRICS = ("wall_time_s", "real_time_factor", "duration")


def metric_names(scenario: Scenario, reference: bool = False) -> set[str]:
    """Every metric a closed loop of ``scenario`` has (with a ``reference`` alongside, the gap's too),
    those a diverged loop adds and a sweep's row (:data:`ROW_METRICS`): what a criterion may name.
    Read off :func:`compute_metrics` of one tick at the initial state; nothing is solved."""
    from qpbench.problems.loop.trajectory import Divergence
    from qpbench.result import SolveStatus

    state = scenario.initial_state()
    theta = np.atleast_2d(np.asarray(state["theta"], dtype=float))
    measures = {key: np.array([value]) for key, value in scenario.measure(state, 0.0).items()}
    if reference:
        measures.update(gap=np.zeros(1), primal_residual=np.zeros(1))
    diverged = Divergence(1, 0.0, "")  # a loop that diverged has one metric more
    tick = Trajectory(np.zeros(1), theta, np.zeros_like(theta), [SolveStatus.SOLVED], measures, [], diverged)
    return {*compute_metrics(tick, scenario), *ROW_METRICS}
