"""The numbers the book reports for a closed-loop run (Sect. 2.4, 4.4)."""

from __future__ import annotations

import numpy as np

from .simulation import Trajectory

#: Time after which the tracking error counts as steady (s); Sect. 4.4.2 reads it off t > 5 s.
STEADY_AFTER = 5.0


def compute_metrics(trajectory: Trajectory, scenario, steady_after: float = STEADY_AFTER) -> dict[str, float]:
    """Steady and final tracking error (m), min obstacle distance (m), limit violations, failures.

    Limit violations are how far joint angles (rad) and commanded velocities (rad/s) went
    past the scenario's limits (0 when never).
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
    if "min_distance" in trajectory.measures:
        metrics["min_obstacle_distance"] = float(trajectory.measures["min_distance"].min())
    if "gap" in trajectory.measures:
        gap = trajectory.measures["gap"]
        metrics["gap_to_optimum_median"] = float(np.nanmedian(gap))
        metrics["gap_to_optimum_max"] = float(np.nanmax(gap))
    return metrics
