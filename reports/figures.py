"""The report's figures, each a function returning PNG bytes (matplotlib, Agg backend).

Closed-loop panels follow the book's figures: arm snapshots along the path (planar arms; the
end-effector path for the 3-D ones), tracking error, key-point distances, joint angles and
velocities against their limits, contact force, joint torque.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402 - the backend is chosen first
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from qpbench.problems.obstacles import HalfPlaneObstacle, PointObstacle  # noqa: E402

DPI = 90


def to_png(figure: plt.Figure) -> bytes:
    """Render and close ``figure``."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(figure)
    return buffer.getvalue()


def plot_time_distributions(frame: pd.DataFrame, profile: str = "mid") -> bytes:
    """Wall time of certified answers per solver, one panel per chapter (log scale, microseconds)."""
    rows = frame[(frame["profile"] == profile) & frame["certified"].astype(bool)]
    chapters = sorted(c for c in rows["chapter"].dropna().unique())
    figure, axes = plt.subplots(len(chapters) or 1, 1, figsize=(9, 2.2 * max(len(chapters), 1)), squeeze=False)
    for ax, chapter in zip(axes[:, 0], chapters):
        group = rows[rows["chapter"] == chapter]
        solvers = sorted(group["solver"].unique(), key=lambda s: group.loc[group["solver"] == s, "wall_time"].median())
        data = [1e6 * group.loc[group["solver"] == s, "wall_time"].to_numpy() for s in solvers]
        ax.boxplot(data, orientation="horizontal", tick_labels=solvers, showfliers=True)
        ax.set_xscale("log")
        ax.set_title(f"chapter {int(chapter)} ({profile} profile, certified answers)", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("wall time (us)")
    figure.tight_layout()
    return to_png(figure)


def plot_convergence(histories: dict[str, np.ndarray], title: str) -> bytes:
    """Natural residual and primal distance to the reference optimum vs RNN time (units of eps).

    ``histories`` maps a network name to rows ``(time_eps, natural_residual, distance_to_reference)``.
    """
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.2))
    for name, history in histories.items():
        if len(history):
            left.loglog(history[:, 0], np.maximum(history[:, 1], 1e-16), label=name)
            right.loglog(history[:, 0], np.maximum(history[:, 2], 1e-16), label=name)
    left.set(xlabel="t / eps", ylabel="natural residual |P(K xi + c) - xi|", title=title)
    right.set(xlabel="t / eps", ylabel="max |x - x*| (rad/s)", title="distance to the reference optimum")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    figure.tight_layout()
    return to_png(figure)


def plot_closed_loop(trajectory, scenario, solver: str) -> bytes:
    """The book-style panels of one closed-loop run (see the module docstring)."""
    measures = trajectory.measures
    panels = ["arm", "tracking_error"]
    panels += [name for name in ("min_distance", "force_error", "torque_norm_sq") if name in measures]
    panels += ["theta", "u"]
    columns = 3
    rows = int(np.ceil(len(panels) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(12, 3.1 * rows), squeeze=False)
    for ax, panel in zip(axes.flat, panels):
        _PANELS[panel](ax, trajectory, scenario)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    figure.suptitle(f"{scenario.name} (book Sect. {scenario.section}) with {solver}", fontsize=10)
    figure.tight_layout()
    return to_png(figure)


def _arm(ax, trajectory, scenario) -> None:
    robot = scenario.robot
    ticks = np.linspace(0, len(trajectory.t) - 1, 8).astype(int)
    ee = np.array([robot.compute_position(theta) for theta in trajectory.theta[:: max(1, len(trajectory.t) // 400)]])
    if robot.m == 2:
        for k, tick in enumerate(ticks):
            joints = robot.compute_joint_positions(trajectory.theta[tick])
            ax.plot(joints[:, 0], joints[:, 1], "-o", color=plt.cm.viridis(k / len(ticks)), markersize=2, lw=1)
        for obstacle in getattr(scenario, "obstacles", ()):
            _draw_obstacle(ax, obstacle, getattr(scenario, "d", 0.0))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title("arm snapshots (dark: start)", fontsize=9)
    else:
        ax.set_title("end-effector path (x-y)", fontsize=9)
    desired = np.array([scenario.path(tt)[0] for tt in trajectory.t[:: max(1, len(trajectory.t) // 400)]])
    ax.plot(ee[:, 0], ee[:, 1], "r-", lw=1, label="end effector")
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=0.8, label="desired")
    ax.legend(fontsize=6)
    ax.set(xlabel="x (m)", ylabel="y (m)")


def _draw_obstacle(ax, obstacle, d: float) -> None:
    if isinstance(obstacle, PointObstacle):
        ax.plot(*obstacle.position[:2], "kx")
        ax.add_patch(plt.Circle(obstacle.position[:2], d, fill=False, ls=":", color="k"))
    elif isinstance(obstacle, HalfPlaneObstacle):
        direction = np.array([-obstacle.normal[1], obstacle.normal[0]])
        ends = np.array([obstacle.point - direction, obstacle.point + direction])
        ax.plot(ends[:, 0], ends[:, 1], "k-", lw=2)


def _series(name: str, ylabel: str, log: bool = False, transform=None, reference: str | None = None):
    def draw(ax, trajectory, scenario) -> None:
        values = trajectory.measures[name]
        values = transform(values) if transform else values
        (ax.semilogy if log else ax.plot)(trajectory.t, np.maximum(values, 1e-12) if log else values, lw=1)
        if reference and hasattr(scenario, reference):
            ax.axhline(
                getattr(scenario, reference),
                color="r",
                ls="--",
                lw=0.8,
                label=f"{reference} = {getattr(scenario, reference)}",
            )
            ax.legend(fontsize=6)
        ax.set(xlabel="t (s)", ylabel=ylabel)

    return draw


def _joint_series(attribute: str, lower: str, upper: str, ylabel: str):
    def draw(ax, trajectory, scenario) -> None:
        values = getattr(trajectory, attribute)
        for i in range(values.shape[1]):
            ax.plot(trajectory.t, values[:, i], lw=0.9, label=f"{i + 1}")
        limits = scenario.limits
        for bound in (getattr(limits, lower), getattr(limits, upper)):
            if np.all(np.isfinite(bound)):
                for value in np.unique(bound):
                    ax.axhline(value, color="k", ls="--", lw=0.7)
        ax.set(xlabel="t (s)", ylabel=ylabel)
        ax.legend(fontsize=5, ncol=4)

    return draw


_PANELS = {
    "arm": _arm,
    "tracking_error": _series("tracking_error", "tracking error (m)", log=True),
    "min_distance": _series("min_distance", "min key-point distance (m)", reference="d"),
    "force_error": _series("force_error", "|F - F_d| (N)", log=True),
    "torque_norm_sq": _series("torque_norm_sq", "||tau|| (N m)", transform=np.sqrt),
    "theta": _joint_series("theta", "theta_min", "theta_max", "joint angles (rad)"),
    "u": _joint_series("u", "dtheta_min", "dtheta_max", "joint velocities (rad/s)"),
}
