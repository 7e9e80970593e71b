"""Run problems x solvers x profiles: warm-up, repeated timing, certificate, resumable journal."""

from __future__ import annotations

import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from tqdm import tqdm

from .certificate import compute_certificate
from .diagnostics import compute_diagnostics
from .qp import QP
from .reference import Reference, compute_reference
from .result import SolveResult
from .results import Journal
from .solvers import get_solver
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
    """
    solver.solve(qp, profile)
    times, result = [], None
    for _ in range(max(repeats, 1)):
        result = solver.solve(qp, profile)
        times.append(result.wall_time)
        if not result.found:
            break
    return result, times


def result_row(result: SolveResult, times: list[float], profile: Profile, reference: Reference) -> dict:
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
        "diagnostics": compute_diagnostics(qp).as_dict()["warnings"],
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
        "certified": False,
        "failed_fields": "",
    }
    if result.found:
        cert = compute_certificate(qp, result.x, result.y, result.z, result.z_box, x_ref=reference.x)
        failures = cert.failures(profile)
        row.update(cert.as_dict())
        row["certified"] = not failures
        row["failed_fields"] = ",".join(failures)
    return row


def run(
    problems: Sequence[QP],
    config: RunConfig,
    out_dir: str | Path,
    progress: bool = True,
) -> Journal:
    """Run every (problem, solver, profile) not already in ``out_dir``'s journal.

    Results are appended to the journal as they finish, so an interrupted run resumes where
    it stopped when started again with the same ``out_dir``.
    """
    journal = Journal(out_dir)
    solvers = {name: get_solver(name) for name in config.solvers}
    profiles = [get_profile(name) for name in config.profiles]
    todo = [
        (qp, name, profile)
        for qp in problems
        for name in config.solvers
        for profile in profiles
        if not journal.has(qp.problem_id, name, profile.name)
    ]
    references: dict[str, Reference] = {}
    bar = tqdm(todo, desc="qpbench run", unit="solve", disable=not progress, file=sys.stderr)
    for qp, name, profile in bar:
        if qp.problem_id not in references:
            references[qp.problem_id] = compute_reference(qp)
        result, times = time_solve(solvers[name], qp, profile, config.repeats)
        journal.append(result_row(result, times, profile, references[qp.problem_id]))
    return journal


def unique(values: Iterable[str]) -> tuple[str, ...]:
    """Values in first-seen order without repeats."""
    return tuple(dict.fromkeys(values))
