"""Regression checks: every answer certified, RNNs at the reference optimum, time ratios against a baseline.

``qpbench check`` and :mod:`qpbench.testing` read the rows of :func:`qpbench.runner.collect`
and turn each problem into :class:`Finding` s, each naming the solver, the problem and the
field that failed. With a baseline (``qpbench baseline save``, :mod:`qpbench.baseline`), a
solver's paired time ratio to the anchor solver (DAQP, :mod:`qpbench.speed`) must not grow by
more than ``max_slowdown``, beyond the noise of its bootstrap interval.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np
import pandas as pd

from .baseline import compare_to_baseline, measure_ratios
from .defaults import ANCHOR, MAX_SLOWDOWN
from .finding import Finding
from .qp import QP
from .runner import collect
from .solvers import Solver, get_solver
from .speed import SPEED_ROUNDS, RatioEstimate
from .tolerances import Profile

#: The certificate's fields that need multipliers.
DUAL_FIELDS = ("dual_residual", "dual_infeasibility", "complementarity", "duality_gap")

__all__ = ["CheckOutcome", "Finding", "check_rows", "collect_rows", "run_checks"]


@dataclass
class CheckOutcome:
    """What :func:`run_checks` found.

    Attributes
    ----------
    rows :
        One row per solver and problem (:func:`~qpbench.runner.result_row`), the anchor's too.
    findings :
        Every failed check, certificate and speed.
    speed_findings :
        Those of ``findings`` that are the speed check's (one per solver at most).
    ratios :
        With a baseline: each checked solver's paired time ratio to the anchor, measured now.
    slowdowns :
        With a baseline: each solver's ratio now over the baseline's, on the problems both timed.
    """

    rows: pd.DataFrame
    findings: list[Finding]
    speed_findings: list[Finding] = dataclass_field(default_factory=list)
    ratios: dict[str, RatioEstimate] = dataclass_field(default_factory=dict)
    slowdowns: dict[str, RatioEstimate] = dataclass_field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Whether nothing failed."""
        return not self.findings


def collect_rows(
    problems: Sequence[QP],
    solvers: Mapping[str, Solver],
    profile: Profile,
    repeats: int = 1,
    progress: bool = False,
    in_process: bool = False,
) -> pd.DataFrame:
    """Time and certify every solver on every problem at ``profile`` (rows of :func:`~qpbench.runner.collect`)."""
    todo = [(qp, name, profile) for qp in problems for name in solvers]
    return pd.DataFrame(
        collect(todo, solvers, repeats, progress=progress, label="qpbench check", in_process=in_process)
    )


def run_checks(
    problems: Sequence[QP],
    solvers: Mapping[str, Solver],
    profile: Profile,
    repeats: int = 1,
    checked: Sequence[str] | None = None,
    baseline: dict | None = None,
    max_slowdown: float = MAX_SLOWDOWN,
    progress: bool = False,
    in_process: bool = False,
    rounds: int = SPEED_ROUNDS,
) -> CheckOutcome:
    """Solve, then check the ``checked`` solvers (default all) and, with a baseline, their speed.

    ``solvers`` maps the names asked for to solver objects (rows and findings carry those
    names); with a baseline the anchor (DAQP) is added to the run if missing, for the time
    ratios only, and each solver's paired ratio to it (``rounds`` rounds a problem, on the
    problems both certified) is compared to the baseline's (:func:`~qpbench.baseline.compare_to_baseline`).
    """
    solvers = dict(solvers)
    names = set(checked if checked is not None else solvers)
    if baseline is not None and ANCHOR not in solvers:  # timed as the anchor, not checked
        solvers[ANCHOR] = get_solver(ANCHOR)
    rows = collect_rows(problems, solvers, profile, repeats, progress, in_process)
    against_reference = {name for name, solver in solvers.items() if solver.checked_against_reference}
    outcome = CheckOutcome(rows, check_rows(rows[rows["solver"].isin(names)], profile, against_reference))
    if baseline is not None:
        timed = {name: solver for name, solver in solvers.items() if name in names}
        outcome.ratios = measure_ratios(rows, problems, timed, solvers[ANCHOR], profile, rounds)
        outcome.slowdowns, outcome.speed_findings = compare_to_baseline(outcome.ratios, baseline, max_slowdown)
        outcome.findings += outcome.speed_findings
    return outcome


def check_rows(rows: pd.DataFrame, profile: Profile, against_reference: set[str]) -> list[Finding]:
    """Findings of one profile's rows.

    A row fails when the solver claims a solution whose certificate breaks a limit (one finding
    per field, with the limit ``eps_abs + eps_rel * scale``) or that rounding leaves
    unresolved at it (the value, its bound and the limit), when it returns no
    solution, or an inaccurate one, on a problem whose reference is certified (a feasible
    problem), or, for a solver in ``against_reference``, when its answer is not the optimum:
    farther than ``profile.distance`` from a unique reference optimum, or, where solver
    families disagree on the optimum (not unique or ill-conditioned), an objective above the
    reference's by more than the profile's gap limit.

    ``unsupported`` is never a failure (the problem is outside the solver's class: quadprog on a
    PSD ``P``, a chapter's network on another chapter), nor is any answer to a non-convex QP
    (nothing can be certified there).
    """
    findings = []
    for row in rows.to_dict("records"):
        solver, problem = row["solver"], row["problem"]
        if row["status"] == "unsupported" or not row.get("convex", True):
            continue
        if row["status"] == "solved":
            violations = json.loads(row.get("violations") or "[]")
            if row.get("duals") == "none":  # the dual fields are NaN: say why once
                violations = [v for v in violations if v[0] not in DUAL_FIELDS]
                findings.append(
                    Finding(solver, problem, "duals", "no duals returned", "y, z, z_box for the certificate")
                )
            for field, value, limit in violations:
                findings.append(Finding(solver, problem, field, _number(value), _number(limit)))
            for field, value, limit, bound in json.loads(row.get("unresolved") or "[]"):  # not a pass either
                value = f"{_number(value)} +- {bound:.2g} (unresolved at this tolerance)"
                findings.append(Finding(solver, problem, field, value, _number(limit)))
            if solver in against_reference and row["reference_certified"]:
                findings += _optimum_findings(row, profile)
        elif row["reference_certified"]:
            findings.append(
                Finding(
                    solver,
                    problem,
                    "status",
                    f"{row['status']} ({row['reason']})",
                    "solved (the reference certifies an optimum)",
                )
            )
    return findings


def _optimum_findings(row: dict, profile: Profile) -> list[Finding]:
    """Whether a solved answer is the optimum: by distance where it is unique, else by objective."""
    solver, problem = row["solver"], row["problem"]
    if row["unique_optimum"]:
        distance = row.get("primal_distance", np.nan)
        if not distance <= profile.distance:
            return [Finding(solver, problem, "primal_distance", _number(distance), _number(profile.distance))]
        return []
    gap, limit = row.get("objective_gap", np.nan), profile.gap + profile.eps_rel * abs(row.get("objective", 0.0))
    if not gap <= limit:
        return [Finding(solver, problem, "objective_gap", _number(gap), _number(limit))]
    return []


def _number(value: float | None) -> str:
    return "nan" if value is None or value != value else f"{value:.3g}"
