"""One numeric claim of the book, as data, and the measures that claims are made of.

Each :class:`Claim` names its section, the book's value, the quantity and how qpbench measures
it on closed-loop runs with any solver in the loop. Each chapter lists its claims in its
:class:`~qpbench.problems.chapter.record.Chapter` record; :mod:`qpbench.problems.experiments.claims` evaluates them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qpbench.problems.loop.metrics import STEADY_AFTER, compute_metrics
from qpbench.problems.loop.trajectory import Trajectory
from qpbench.tolerances import CHECKS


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
    note :
        What qpbench found behind the claim when it is not reproduced (a reference solver in
        the loop); appended to the reason then.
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
    note: str = ""


def metric(scenario: str, name: str) -> Callable[[dict], float]:
    """The metric ``name`` of :func:`~qpbench.problems.loop.metrics.compute_metrics` on ``scenario``'s run."""

    def measure(runs: dict) -> float:
        trajectory, simulated = runs[scenario]
        return compute_metrics(trajectory, simulated)[name]

    return measure


def limit_violation(scenario: str) -> Callable[[dict], float]:
    """The largest joint-angle (rad) or joint-velocity (rad/s) limit violation of ``scenario``'s run."""
    angle, velocity = metric(scenario, "theta_limit_violation"), metric(scenario, "dtheta_limit_violation")
    return lambda runs: max(angle(runs), velocity(runs))


def steady(scenario: str, measure_name: str, after: float = STEADY_AFTER) -> Callable[[dict], float]:
    """Largest value of a per-tick measure after the steady time (default t > 5 s)."""

    def measure(runs: dict) -> float:
        trajectory = runs[scenario][0]
        return float(trajectory.measures[measure_name][trajectory.t > after].max())

    return measure


def drift_at_periods(scenario: str) -> Callable[[dict], float]:
    """Largest ``||theta - theta_ini||`` (rad) at the ends of the periods after the first."""

    def measure(runs: dict) -> float:
        trajectory, simulated = runs[scenario]
        ends = np.arange(2, int(simulated.duration / simulated.period + 1e-9) + 1) * simulated.period
        ticks = np.minimum(np.round(ends / simulated.dt).astype(int), len(trajectory.t)) - 1
        return float(trajectory.measures["joint_drift"][ticks].max())

    return measure


def final(scenario: str, measure_name: str) -> Callable[[dict], float]:
    """Value of a per-tick measure at the end of the run."""
    return lambda runs: float(runs[scenario][0].measures[measure_name][-1])


def settling_time(scenario: str, threshold: float, until: float = np.inf) -> Callable[[dict], float]:
    """First time after which the tracking error stays below ``threshold`` (s) up to ``until``; inf if never."""

    def measure(runs: dict) -> float:
        trajectory: Trajectory = runs[scenario][0]
        window = trajectory.t < until
        above = np.flatnonzero(trajectory.measures["tracking_error"][window] >= threshold)
        if above.size == 0:
            return 0.0
        return float(trajectory.t[above[-1] + 1]) if above[-1] + 1 < window.sum() else np.inf

    return measure


def objective_difference_share(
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


def steady_torque(scenario: str) -> Callable[[dict], float]:
    """``||tau||`` (N m) at the end of the run."""

    def measure(runs: dict) -> float:
        return float(np.sqrt(runs[scenario][0].measures["torque_norm_sq"][-1]))

    return measure


def reduction(measure_with: Callable, measure_without: Callable) -> Callable[[dict], float]:
    """Relative reduction ``1 - with / without`` (fraction); NaN when the baseline is zero."""

    def measure(runs: dict) -> float:
        baseline = measure_without(runs)
        return 1.0 - measure_with(runs) / baseline if baseline > 0 else np.nan

    return measure


def near(value: float) -> Callable[[float], bool]:
    """Holds within the claims' relative tolerance of ``value``."""
    return lambda measured: abs(measured - value) <= CHECKS["claim_relative"] * abs(value)
