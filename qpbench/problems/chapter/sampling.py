"""How the default suite gets its instances: harvested from closed loops, or drawn at random with quotas."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from qpbench.exceptions import ProblemNotFound
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.simulation import simulate
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.solvers import get_solver, reference_backends
from qpbench.tolerances import PROFILES

#: Solvers that drive the closed loops that the suite is harvested from, by preference.
LOOP_SOLVERS = ("daqp", "proxqp", "quadprog", "clarabel", "osqp")
#: Most random instances of each label a chapter keeps; other labels fill the rest.
RANDOM_QUOTAS = {"infeasible": 2, "interior": 2}


def loop_solver_name() -> str:
    """First installed solver of :data:`LOOP_SOLVERS`."""
    installed = reference_backends()
    for name in LOOP_SOLVERS:
        if name in installed:
            return name
    raise ProblemNotFound(f"none of the loop solvers {LOOP_SOLVERS} is installed")


def harvest(scenario: Scenario, every: int | None) -> list[QP]:
    """QPs of ``scenario``'s closed loop, one every ``every`` ticks (``None``: at 0, T/3 and 2T/3)."""
    if every is None:
        every = int(round(scenario.duration / scenario.dt / 3))
    trajectory = simulate(scenario, get_solver(loop_solver_name()), PROFILES["high"], harvest_every=every)
    return trajectory.harvested


def classify_active_set(qp: QP) -> str:
    """``infeasible``, ``rows+bounds``, ``rows``, ``bounds`` or ``interior`` at the reference optimum."""
    x = compute_reference(qp).x
    if x is None:
        return "infeasible"
    box, inequalities = qp.bounds, qp.inequalities
    bounds = box is not None and any(bool(np.isclose(x, bound, atol=1e-8).any()) for bound in box)
    rows = inequalities is not None and bool(np.isclose(inequalities[0] @ x, inequalities[1], atol=1e-8).any())
    return {(True, True): "rows+bounds", (True, False): "rows", (False, True): "bounds"}.get((rows, bounds), "interior")


def sample_with_quotas(draw: Callable[[int, str], QP], count: int, prefix: str) -> list[QP]:
    """Draw QPs (``draw(i, problem_id)``) until ``count`` are kept under :data:`RANDOM_QUOTAS`.

    Keeps the random part of the suite diverse: at most two infeasible and two interior
    instances per chapter, the rest with active constraints. Deterministic for a seeded ``draw``.
    """
    kept: list[QP] = []
    labels: list[str] = []
    for i in range(50 * count):
        qp = draw(i, f"{prefix}-{len(kept):02d}")
        label = classify_active_set(qp)
        if labels.count(label) < RANDOM_QUOTAS.get(label, count):
            kept.append(qp)
            labels.append(label)
        if len(kept) == count:
            return kept
    raise ProblemNotFound(f"could not sample {count} instances for {prefix} under {RANDOM_QUOTAS}")
