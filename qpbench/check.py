"""Regression checks: every answer certified, RNNs at the reference optimum, time ratios against a baseline.

``qpbench check`` and :mod:`qpbench.testing` read the rows of :func:`qpbench.runner.collect`
and turn each problem into :class:`Finding` s, each naming the solver, the problem and the
field that failed. With a baseline (``qpbench baseline save``), a solver's time ratio to the
anchor solver (DAQP) in the same run must not grow by more than ``max_slowdown``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .defaults import ANCHOR, MAX_SLOWDOWN
from .environment import describe_environment
from .exceptions import ResultsError
from .qp import QP
from .runner import collect
from .solvers import Solver, get_solver
from .tolerances import Profile


@dataclass(frozen=True)
class Finding:
    """One failed check: who, on what, which field, the value and the limit it broke."""

    solver: str
    problem: str
    field: str
    value: str
    limit: str

    def __str__(self) -> str:
        return f"FAIL {self.solver} on {self.problem}: {self.field} = {self.value} (limit {self.limit})"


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
) -> tuple[pd.DataFrame, list[Finding]]:
    """Solve, then check the ``checked`` solvers (default all) and, with a baseline, the time ratios.

    ``solvers`` maps the names asked for to solver objects (rows and findings carry those
    names); with a baseline the anchor (DAQP) is added to the run if missing, for the time
    ratios only.
    """
    solvers = dict(solvers)
    names = set(checked if checked is not None else solvers)
    if baseline is not None and baseline["anchor"] not in solvers:  # timed as the anchor, not checked
        solvers[baseline["anchor"]] = get_solver(baseline["anchor"])
    rows = collect_rows(problems, solvers, profile, repeats, progress, in_process)
    against_reference = {name for name, solver in solvers.items() if solver.checked_against_reference}
    findings = check_rows(rows[rows["solver"].isin(names)], profile, against_reference)
    if baseline is not None:
        findings += compare_to_baseline(rows, baseline, max_slowdown)
    return rows, findings


def check_rows(rows: pd.DataFrame, profile: Profile, against_reference: set[str]) -> list[Finding]:
    """Findings of one profile's rows.

    A row fails when the solver claims a solution whose certificate breaks a limit (one finding
    per field, with the limit ``eps_abs + eps_rel * scale``), when it returns no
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
            for field, value, limit in json.loads(row.get("violations") or "[]"):
                findings.append(Finding(solver, problem, field, _number(value), _number(limit)))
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


def compute_time_ratios(rows: pd.DataFrame, anchor: str = ANCHOR) -> dict[str, float]:
    """Geometric mean over problems both certified of ``wall_time / wall_time[anchor]``, per solver."""
    certified = rows[rows["certified"]].pivot_table(index="problem", columns="solver", values="wall_time")
    if anchor not in certified:
        raise ResultsError(f"time ratios need the anchor solver '{anchor}' in the run")
    ratios = {}
    for solver in certified.columns:
        both = certified[[solver, anchor]].dropna()
        ratios[solver] = float(np.exp(np.mean(np.log(both[solver] / both[anchor])))) if len(both) else np.nan
    return ratios


def make_baseline(
    rows: pd.DataFrame,
    profile: Profile,
    suite: str,
    anchor: str = ANCHOR,
    chapters: Sequence[int] | None = None,
    problem_ids: Sequence[str] | None = None,
) -> dict:
    """Baseline document: per solver its time ratio to ``anchor`` and how many answers it certified.

    It records what the ratios were measured on (suite, profile, chapters and problem ids:
    ``None`` for all), so that :func:`check_baseline_matches` refuses a check of something else.
    """
    ratios = compute_time_ratios(rows, anchor)
    solvers = {}
    for solver, group in rows.groupby("solver"):
        solvers[solver] = {
            "time_ratio": ratios.get(solver, np.nan),
            "certified": int(group["certified"].sum()),
            "problems": int(len(group)),
        }
    return {
        "qpbench_baseline": 1,
        "suite": suite,
        "profile": profile.name,
        "anchor": anchor,
        **_selection(chapters, problem_ids),
        "solvers": solvers,
        "environment": describe_environment(),
    }


def check_baseline_matches(
    baseline: dict,
    path: str | Path,
    suite: str,
    profile: Profile,
    chapters: Sequence[int] | None,
    problem_ids: Sequence[str] | None = None,
) -> None:
    """Raise :class:`ResultsError` if ``baseline`` was saved for another suite, profile or selection.

    Time ratios over other problems, or at another accuracy, are not comparable.
    """
    asked = {"suite": suite, "profile": profile.name, **_selection(chapters, problem_ids)}
    for key, value in asked.items():
        saved = baseline.get(key, value if key in ("chapters", "problems") else None)
        if saved != value:
            raise ResultsError(
                f"baseline {path} was saved for {_describe(key, saved)}, this check runs {_describe(key, value)}: "
                f"save a new baseline with the same --suite/--profile/--chapter/--problem"
            )


def _selection(chapters: Sequence[int] | None, problem_ids: Sequence[str] | None) -> dict:
    """The chapters and problem ids a run selected, ``None`` for all."""
    return {
        "chapters": sorted(set(chapters)) if chapters else None,
        "problems": sorted(set(problem_ids)) if problem_ids else None,
    }


def _describe(key: str, value: object) -> str:
    if key in ("chapters", "problems"):
        return f"all {key}" if value is None else f"{key} {value}"
    return f"{key} {value}"


def save_baseline(path: str | Path, baseline: dict) -> None:
    """Write ``baseline`` as JSON (NaN ratios as null)."""
    clean = json.loads(json.dumps(baseline, default=str).replace("NaN", "null"))
    Path(path).write_text(json.dumps(clean, indent=2) + "\n")


def load_baseline(path: str | Path) -> dict:
    """Read a baseline written by :func:`save_baseline`.

    Raises
    ------
    ResultsError
        If the file is missing, not JSON, or not a qpbench baseline.
    """
    try:
        baseline = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsError(f"baseline {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ResultsError(f"baseline {path}: not a readable text file ({type(error).__name__})") from None
    except json.JSONDecodeError as error:
        raise ResultsError(f"baseline {path}: not valid JSON ({error})") from None
    if not isinstance(baseline, dict) or "solvers" not in baseline or "anchor" not in baseline:
        raise ResultsError(f"baseline {path}: expected a qpbench baseline (keys 'solvers', 'anchor')")
    if not isinstance(baseline["anchor"], str) or not isinstance(baseline["solvers"], dict):
        raise ResultsError(f"baseline {path}: 'anchor' must be a solver name and 'solvers' an object")
    for solver, entry in baseline["solvers"].items():
        ratio = entry.get("time_ratio") if isinstance(entry, dict) else entry
        if not isinstance(entry, dict) or not (
            ratio is None or (isinstance(ratio, (int, float)) and not isinstance(ratio, bool) and ratio > 0)
        ):
            raise ResultsError(
                f"baseline {path}: solvers.{solver}.time_ratio must be a positive number or null, got {ratio!r}"
            )
    return baseline


def compare_to_baseline(rows: pd.DataFrame, baseline: dict, max_slowdown: float = MAX_SLOWDOWN) -> list[Finding]:
    """Findings for solvers whose time ratio to the baseline's anchor grew by more than ``max_slowdown``."""
    ratios = compute_time_ratios(rows, baseline["anchor"])
    findings = []
    for solver, then in baseline["solvers"].items():
        before, now = then.get("time_ratio"), ratios.get(solver)
        if before is None or now is None or not np.isfinite(now):
            continue
        if now > max_slowdown * before:
            findings.append(
                Finding(
                    solver,
                    f"the {baseline.get('suite', '')} suite",
                    f"time ratio to {baseline['anchor']}",
                    f"{now:.3g}",
                    f"{max_slowdown:g} x baseline {before:.3g}",
                )
            )
    return findings
