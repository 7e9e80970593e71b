"""Run problems x solvers x profiles: warm-up, repeated timing, certificate, resumable journal."""

from __future__ import annotations

import json
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator, Mapping, Sequence

from tqdm import tqdm

from .certificate import compute_certificate
from .diagnostics import Diagnostics, compute_diagnostics
from .qp import QP
from .reference import Reference, compute_reference
from .result import SolveResult, SolveStatus
from .results import Journal, locked
from .solvers import Solver, get_solver
from .tolerances import Profile, get_profile


@dataclass(frozen=True)
class RunConfig:
    """What to run.

    Attributes
    ----------
    solvers :
        Solver names (see :func:`qpbench.solvers.list_solvers`).
    profiles :
        Profile names (``low``, ``mid``, ``high``).
    repeats :
        Timed solves per (problem, solver, profile), after one untimed warm-up solve.
    """

    solvers: tuple[str, ...]
    profiles: tuple[str, ...]
    repeats: int = 5


def time_solve(solver, qp: QP, profile: Profile, repeats: int) -> tuple[SolveResult, list[float]]:
    """One warm-up solve, then ``repeats`` timed solves; return the last result and the wall times.

    A solve that finds no solution is timed once: repeating a failure measures nothing useful.
    A solver that reports no wall time (a user's) is timed around its :meth:`solve` call.
    """
    if solve_safely(solver, qp, profile).status is SolveStatus.SOLVER_ERROR:
        repeats = 1  # a solver that raised is not timed again
    times, result = [], None
    for _ in range(max(repeats, 1)):
        start = time.perf_counter()
        result = solve_safely(solver, qp, profile)
        elapsed = time.perf_counter() - start
        if not result.wall_time >= 0:
            result.wall_time = elapsed
        times.append(result.wall_time)
        if not result.found:
            break
    return result, times


def solve_safely(solver: Solver, qp: QP, profile: Profile) -> SolveResult:
    """``solver.solve(qp, profile)``; an exception it raises becomes a ``solver_error`` result.

    A solver that tries to write into the problem's arrays (read-only) raises here too.
    """
    try:
        return solver.solve(qp, profile)
    except Exception as error:  # noqa: BLE001 - a solver's bug costs one result, never the run
        return SolveResult(qp, solver.name, solver.version, profile.name, SolveStatus.SOLVER_ERROR,
                           reason=f"{type(error).__name__}: {error}")


def result_row(
    result: SolveResult, times: list[float], profile: Profile, reference: Reference, diagnostics: Diagnostics
) -> dict:
    """Flat record of one timed result: problem, solver, status, certificate fields, times."""
    qp = result.problem
    meta = qp.metadata
    row = {
        "problem": qp.problem_id,
        "chapter": meta.chapter,
        "scenario": meta.scenario,
        "t": meta.t,
        "n": qp.n,
        "n_eq": qp.n_eq,
        "n_ineq": qp.n_ineq,
        "diagnostics": "; ".join(diagnostics.warnings),
        "convex": bool(qp.is_convex),
        "unique_optimum": bool(reference.unique),
        "primal_feasible": diagnostics.primal_feasible,
        "solver": result.solver,
        "solver_version": result.solver_version,
        "profile": profile.name,
        "status": result.status.value,
        "reason": result.reason,
        "iterations": result.iterations,
        "build_time": result.build_time,
        "solve_time": result.solve_time,
        "wall_time": statistics.median(times),
        "wall_time_min": min(times),
        "wall_time_max": max(times),
        "repeats": len(times),
        "reference_solver": reference.solver,
        "reference_certified": reference.certified,
        "reference_status": reference.status,
        "certified": False,
        "failed_fields": "",
        "violations": "[]",
    }
    if result.x is not None and result.status in (SolveStatus.SOLVED, SolveStatus.INACCURATE):
        cert = compute_certificate(qp, result.x, result.y, result.z, result.z_box, x_ref=reference.x)
        violations = cert.violations(profile)
        row.update(cert.as_dict())
        row["certified"] = result.found and not violations
        row["failed_fields"] = ",".join(cert.failures(profile))
        row["violations"] = json.dumps([[name, _finite(value), _finite(limit)] for name, value, limit in violations])
    return row


def _finite(value: float) -> float | None:
    """``value``, or ``None`` for NaN (JSON has no NaN)."""
    return None if value != value else float(value)


def collect(
    todo: Sequence[tuple[QP, str, Profile]],
    solvers: Mapping[str, Solver],
    repeats: int,
    progress: bool = True,
    label: str = "qpbench run",
) -> Iterator[dict]:
    """Time and certify each ``(problem, solver name, profile)`` of ``todo``; yield its row."""
    known: dict[str, tuple[Reference, Diagnostics]] = {}
    for qp, name, profile in tqdm(todo, desc=label, unit="solve", disable=not progress, file=sys.stderr):
        if qp.problem_id not in known:
            known[qp.problem_id] = compute_reference(qp), compute_diagnostics(qp)
        result, times = time_solve(solvers[name], qp, profile, repeats)
        yield result_row(result, times, profile, *known[qp.problem_id])


def run(
    problems: Sequence[QP],
    config: RunConfig,
    out_dir: str | Path,
    progress: bool = True,
    solvers: Mapping[str, Solver] | None = None,
) -> Journal:
    """Run every (problem, solver, profile) not already in ``out_dir``'s journal.

    Results are appended to the journal as they finish, so an interrupted run resumes where
    it stopped when started again with the same ``out_dir``; a second run on the same
    ``out_dir`` at the same time is refused (:func:`~qpbench.results.locked`). ``solvers`` may pass solver
    objects by name (a user's); the others come from :func:`~qpbench.solvers.get_solver`.
    """
    solvers = {name: (solvers or {}).get(name) or get_solver(name) for name in config.solvers}
    profiles = [get_profile(name) for name in config.profiles]
    with locked(out_dir):
        journal = Journal(out_dir)
        todo = [
            (qp, name, profile)
            for qp in problems
            for name in config.solvers
            for profile in profiles
            if not journal.has(qp.problem_id, name, profile.name)
        ]
        for row in collect(todo, solvers, config.repeats, progress):
            journal.append(row)
    return journal


def unique(values: Iterable[str]) -> tuple[str, ...]:
    """Values in first-seen order without repeats."""
    return tuple(dict.fromkeys(values))
