"""The report's figures, each a function returning PNG bytes (matplotlib figures, no pyplot).

Closed-loop panels follow the book's figures: arm snapshots along the path (planar arms; the
end-effector path for the 3-D ones), tracking error, key-point distances, joint angles and
velocities against their limits, contact force, joint torque; ticks on which the solver found
no solution are marked on every time axis. Figures are drawn on :class:`matplotlib.figure.Figure`
objects, so importing this module chooses no matplotlib backend for anyone.
"""

from __future__ import annotations

import functools
import io
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import colormaps, rc_context
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from qpbench.problems.blocks.obstacles import HalfPlaneObstacle, PointObstacle
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.trajectory import Trajectory
from qpbench.result import SolveStatus

DPI = 120
#: Font sizes (points): readable at 100 % zoom with the figure at the page's width.
FONT: dict[str, Any] = {
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "legend.fontsize": 8,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
}
#: Line styles that keep identical curves distinguishable (drawn over each other).
STYLES = ("-", "--", ":", "-.")


def with_fonts(plot: Callable[..., bytes]) -> Callable[..., bytes]:
    """Draw ``plot``'s figure with the report's font sizes (:data:`FONT`)."""

    @functools.wraps(plot)
    def draw(*args, **kwargs) -> bytes:
        with rc_context(FONT):  # type: ignore[arg-type]  # the stubs type rc keys as literals
            return plot(*args, **kwargs)

    return draw


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches with the report's fonts."""
    figure = Figure(figsize=(width, height), layout="tight")
    figure.set_dpi(DPI)
    return figure


def to_png(figure: Figure) -> bytes:
    """Render ``figure`` as PNG."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight")
    return buffer.getvalue()


def render_formula(tex: str) -> bytes:
    """One line of LaTeX drawn by matplotlib's mathtext (the subset it knows; see :func:`to_mathtext`)."""
    figure = Figure(figsize=(0.1, 0.1))
    figure.text(0, 0, f"${to_mathtext(tex)}$", fontsize=13)
    return to_png(figure)


def to_mathtext(tex: str) -> str:
    """LaTeX as mathtext reads it: ``\\tfrac12`` -> ``\\frac{1}{2}``, ``\\|`` -> ``\\Vert``, ``\\le``..."""
    tex = re.sub(r"\\tfrac\s*(\d)(\d)", r"\\frac{\1}{\2}", tex)
    tex = re.sub(r"\\([lg]e)(?![A-Za-z])", r"\\\1q", tex.replace(r"\|", r"\Vert "))
    return re.sub(r"\\text\{([^}]*)\}", lambda m: r"\mathrm{" + m.group(1).replace(" ", r"\ ") + "}", tex)


@with_fonts
def plot_time_distributions(frame: pd.DataFrame, profile: str = "mid") -> bytes:
    """Wall time of certified answers per solver, one panel per chapter (log scale, microseconds)."""
    rows = frame[(frame["profile"] == profile) & frame["certified"].astype(bool)]
    chapters = sorted(c for c in rows["chapter"].dropna().unique())
    figure = new_figure(10, 2.4 * max(len(chapters), 1))
    axes = figure.subplots(len(chapters) or 1, 1, squeeze=False, sharex=True)
    for ax, chapter in zip(axes[:, 0], chapters):
        group = rows[rows["chapter"] == chapter]
        solvers = sorted(group["solver"].unique(), key=lambda s: group.loc[group["solver"] == s, "wall_time"].median())
        data = [1e6 * group.loc[group["solver"] == s, "wall_time"].to_numpy() for s in solvers]
        ax.boxplot(data, orientation="horizontal", tick_labels=solvers, showfliers=True)
        ax.set_xscale("log")
        ax.set_title(f"chapter {int(chapter)} ({profile} profile, certified answers)")
        ax.grid(True, which="both", axis="x", alpha=0.3)
    axes[-1, 0].set_xlabel("wall time (us)")
    return to_png(figure)


@with_fonts
def plot_performance_profiles(profiles: dict[str, tuple[np.ndarray, np.ndarray]], title: str) -> bytes:
    """Performance profiles (:func:`~qpbench.timing.performance_profiles`): the fraction of its
    problems each solver answered correctly within a factor tau of the fastest, against tau (log)."""
    figure = new_figure(10, 5.5)
    ax = figure.subplots()
    largest = max((float(taus[-1]) for taus, _ in profiles.values() if len(taus)), default=1.0)
    right = max(2.0, 1.5 * largest)
    palette, colours = colormaps["tab10"], 10  # an integer picks one of its ten colours
    for k, (solver, (taus, fractions)) in enumerate(profiles.items()):  # each (colour, line style) once
        x = np.concatenate([[1.0], taus, [right]])
        y = np.concatenate([[0.0], fractions, [fractions[-1] if len(fractions) else 0.0]])
        style = STYLES[(k // colours) % len(STYLES)]
        ax.step(x, y, where="post", color=palette(k % colours), ls=style, lw=1.3, label=solver)
    ax.set_xscale("log")
    ax.set(xlim=(1.0, right), ylim=(0.0, 1.02), xlabel="tau: time over the fastest correct answer to the problem",
           ylabel="fraction of problems answered correctly", title=title)  # fmt: skip
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return to_png(figure)


@with_fonts
def plot_time_against_size(frame: pd.DataFrame, exponents: pd.DataFrame, title: str) -> bytes:
    """Wall time of each solver's correct answers against problem size (variables plus rows), log-log,
    each solver's fitted exponent in its legend entry (:func:`~qpbench.timing.size_exponents`)."""
    figure = new_figure(10, 5.5)
    ax = figure.subplots()
    palette, colours = colormaps["tab10"], 10
    fitted = dict(zip(exponents["solver"], exponents["exponent"]))
    for k, (solver, group) in enumerate(frame.groupby("solver", sort=True)):
        size = group["n"] + group["n_eq"] + group["n_ineq"]
        marker = "os^v"[(k // colours) % 4]
        exponent = fitted.get(solver, float("nan"))
        label = f"{solver} (size^{exponent:.2f})" if np.isfinite(exponent) else f"{solver} (one size)"
        ax.scatter(size, 1e6 * group["wall_time"], s=10, color=palette(k % colours), marker=marker, label=label)
    ax.set(xscale="log", yscale="log", xlabel="size: variables + equality and inequality rows",
           ylabel="wall time (us)", title=title)  # fmt: skip
    ax.grid(True, which="both", alpha=0.3)
    if len(frame):  # no correct answer: an empty frame, no legend to draw
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return to_png(figure)


@with_fonts
def plot_convergence(histories: dict[str, np.ndarray], title: str) -> bytes:
    """Natural residual and primal distance to the reference optimum vs RNN time (units of eps).

    ``histories`` maps a network name to rows ``(time_eps, natural_residual, distance_to_reference)``.
    """
    figure = new_figure(11, 3.6)
    left, right = figure.subplots(1, 2, sharex=True)
    for k, (name, history) in enumerate(histories.items()):
        if len(history):
            style = {"label": name, "ls": STYLES[k % len(STYLES)], "lw": 1.4}
            left.loglog(history[:, 0], np.maximum(history[:, 1], 1e-16), **style)
            right.loglog(history[:, 0], np.maximum(history[:, 2], 1e-16), **style)
    left.set(xlabel="t / eps", ylabel="natural residual |P(K xi + c) - xi|", title=title)
    right.set(xlabel="t / eps", ylabel="max |x - x*| (rad/s)", title="distance to the reference optimum")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    return to_png(figure)


@with_fonts
def plot_closed_loop(trajectory: Trajectory, scenario: Scenario, solver: str) -> bytes:
    """The book-style panels of one closed-loop run (see the module docstring)."""
    measures = trajectory.measures
    panels = ["arm", "tracking_error"]
    panels += [name for name in ("min_distance", "force_error", "torque_norm_sq") if name in measures]
    panels += ["theta", "u"]
    columns = 3
    rows = int(np.ceil(len(panels) / columns))
    figure = new_figure(13, 3.4 * rows)
    axes = figure.subplots(rows, columns, squeeze=False)
    failed = trajectory.t[[s is not SolveStatus.SOLVED for s in trajectory.status]]
    for ax, panel in zip(axes.flat, panels):
        _PANELS[panel](ax, trajectory, scenario)
        ax.grid(True, alpha=0.3)
        if panel != "arm" and len(failed):  # a rug of the ticks on which the solver found no solution
            ax.plot(
                failed,
                np.zeros_like(failed),
                "|",
                color="red",
                ms=8,
                transform=ax.get_xaxis_transform(),
                label=f"failed ticks ({len(failed)})",
            )
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    figure.suptitle(f"{scenario.name} (book Sect. {scenario.section}) with {solver}")
    return to_png(figure)


def _arm(ax, trajectory: Trajectory, scenario: Scenario) -> None:
    robot = scenario.robot
    ticks = np.linspace(0, len(trajectory.t) - 1, 8).astype(int)
    ee = np.array([robot.compute_position(theta) for theta in trajectory.theta[:: max(1, len(trajectory.t) // 400)]])
    if robot.m == 2:
        for k, tick in enumerate(ticks):
            joints = robot.compute_joint_positions(trajectory.theta[tick])
            ax.plot(joints[:, 0], joints[:, 1], "-o", color=colormaps["viridis"](k / len(ticks)), markersize=2, lw=1)
        for obstacle in scenario.obstacles:
            _draw_obstacle(ax, obstacle, scenario.d)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title("arm snapshots (dark: start)")
    else:
        ax.set_title("end-effector path (x-y)")
    desired = np.array([scenario.path(tt)[0] for tt in trajectory.t[:: max(1, len(trajectory.t) // 400)]])
    ax.plot(ee[:, 0], ee[:, 1], "r-", lw=1, label="end effector")
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=0.8, label="desired")
    ax.legend()
    ax.set(xlabel="x (m)", ylabel="y (m)")


def _draw_obstacle(ax, obstacle, d: float) -> None:
    if isinstance(obstacle, PointObstacle):
        ax.plot(*obstacle.position[:2], "kx")
        ax.add_patch(Circle((obstacle.position[0], obstacle.position[1]), d, fill=False, ls=":", color="k"))
    elif isinstance(obstacle, HalfPlaneObstacle):
        direction = np.array([-obstacle.normal[1], obstacle.normal[0]])
        ends = np.array([obstacle.point - direction, obstacle.point + direction])
        ax.plot(ends[:, 0], ends[:, 1], "k-", lw=2)


def _series(name: str, ylabel: str, log: bool = False, transform=None, reference: str | None = None):
    def draw(ax, trajectory: Trajectory, scenario: Scenario) -> None:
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
            ax.legend()
        ax.set(xlabel="t (s)", ylabel=ylabel)

    return draw


def _joint_series(attribute: str, lower: str, upper: str, ylabel: str):
    def draw(ax, trajectory: Trajectory, scenario: Scenario) -> None:
        values = getattr(trajectory, attribute)
        for i in range(values.shape[1]):
            ax.plot(trajectory.t, values[:, i], lw=1.0, ls=STYLES[i // 10 % len(STYLES)], label=f"{i + 1}")
        limits = scenario.limits
        for bound in (getattr(limits, lower), getattr(limits, upper)):
            if np.all(np.isfinite(bound)):
                for value in np.unique(bound):
                    ax.axhline(value, color="k", ls="--", lw=0.7)
        ax.set(xlabel="t (s)", ylabel=ylabel)
        ax.legend(ncol=4)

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
