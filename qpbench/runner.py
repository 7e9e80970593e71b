"""Run problems x solvers x profiles: warm-up, repeated timing, certificate, resumable journal."""

from __future__ import annotations

import json
import logging
import socket
import statistics
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .certificate import compute_certificate
from .defaults import DEFAULT_REPEATS
from .diagnostics import Diagnostics, compute_diagnostics
from .distributed import DaskExecutor
from .duals import choose_duals
from .environment import cpu_model
from .execution import OUTPUT_KEY, REPORTED_KEY, make_executor
from .progress import progress_bar
from .qp import QP
from .reference import Reference, compute_reference
from .result import SolveResult, SolveStatus
from .results import ANSWER, Journal, locked
from .solvers import Solver, get_solver
from .test_sets import KnownIssues
from .tolerances import Profile, get_profile

log = logging.getLogger(__name__)
#: This machine's name, the host of results timed here.
HOST = socket.gethostname()


@dataclass(frozen=True)
class RunConfig:
    """What to run.

    Attributes
    ----------
    solvers :
        Solver names (see :func:`qpbench.solvers.list_solvers`) or ``module:callable``.
    profiles :
        Profile names (``low``, ``mid``, ``high``, ``mid-absolute``, ...).
    repeats :
        Timed solves per (problem, solver, profile), after one untimed warm-up solve.
    in_process :
        Solve in this process instead of an isolated worker (:mod:`qpbench.execution`).
    time_limit :
        Time limit of one solve (s), instead of the profile's.
    workers, scheduler :
        Solve on a Dask cluster (:mod:`qpbench.distributed`): a local one of ``workers``
        processes, or the scheduler at ``scheduler`` (an address).
    known :
        A test set's known solver issues and timeouts: those solves are not run, and their rows
        say why (:class:`~qpbench.test_sets.KnownIssues`).
    """

    solvers: tuple[str, ...]
    profiles: tuple[str, ...]
    repeats: int = DEFAULT_REPEATS
    in_process: bool = False
    time_limit: float | None = None
    workers: int | None = None
    scheduler: str | None = None
    known: KnownIssues = KnownIssues()

    def profile(self, name: str) -> Profile:
        """The profile ``name`` with this run's time limit."""
        return get_profile(name).with_time_limit(self.time_limit)


def result_row(
    result: SolveResult,
    times: list[float],
    profile: Profile,
    reference: Reference,
    diagnostics: Diagnostics,
    name: str | None = None,
    repeats: int | None = None,
    keep_answer: bool = False,
) -> dict:
    """Flat record of one timed result: problem, solver, status, certificate fields, times.

    ``name`` is the solver's name as asked for (``module:callable`` for a user's), ``repeats``
    the timed solves asked for; with the problem's content hash and the solver's version they
    make the resume key (:data:`qpbench.results.KEY_FIELDS`). ``keep_answer`` stores the
    certified candidate too (field :data:`~qpbench.results.ANSWER`, for ``qpbench show --exact``).
    """
    qp = result.problem
    meta = qp.metadata
    row = {
        "problem": qp.problem_id,
        "problem_hash": qp.content_hash,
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
        "solver": name or result.solver,
        "solver_label": result.solver,
        "solver_version": result.solver_version,
        "repeats_asked": repeats if repeats is not None else len(times),
        "profile": profile.name,
        "status": result.status.value,
        "reason": result.reason,
        "iterations": result.iterations,
        "build_time": result.build_time,
        "solve_time": result.solve_time,
        "wall_time": statistics.median(times),
        "wall_time_min": min(times),
        "wall_time_max": max(times),
        "reported_wall_time": result.extras.get(REPORTED_KEY),
        "repeats": len(times),
        "host": result.extras.get("host") or HOST,  # where it was timed (a cluster's worker)
        "cpu": result.extras.get("cpu") or cpu_model(),
        "reference_solver": reference.solver,
        "reference_certified": reference.certified,
        "reference_status": reference.status,
        "certified": False,
        "duals": "",
        "failed_fields": "",
        "unresolved_fields": "",
        "violations": "[]",
        "unresolved": "[]",
    }
    if result.x is not None and result.status in (SolveStatus.SOLVED, SolveStatus.INACCURATE):
        (y, z, z_box), row["duals"] = choose_duals(qp, result.x, result.y, result.z, result.z_box)
        cert = compute_certificate(qp, result.x, y, z, z_box, x_ref=reference.x)
        violations, unresolved = cert.violations(profile), cert.unresolved(profile)
        row.update(cert.as_dict())
        row["certified"] = result.found and not violations and not unresolved
        row["failed_fields"] = ",".join(cert.failures(profile))
        row["unresolved_fields"] = ",".join(name for name, *_ in unresolved)
        if keep_answer:
            candidate = {"x": result.x, "y": y, "z": z, "z_box": z_box}
            row[ANSWER] = {key: None if v is None else np.asarray(v, float).tolist() for key, v in candidate.items()}
        row["violations"] = json.dumps([[field, _finite(value), _finite(limit)] for field, value, limit in violations])
        row["unresolved"] = json.dumps([[field, value, limit, bound] for field, value, limit, bound in unresolved])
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
    in_process: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    keep_answers: bool = False,
) -> Iterator[dict]:
    """Time and certify each ``(problem, solver name, profile)`` of ``todo``; yield its row.

    Solves run in an isolated worker (:class:`~qpbench.execution.IsolatedExecutor`) unless
    ``in_process``, or on a Dask cluster with ``workers`` or ``scheduler``
    (:class:`~qpbench.distributed.DaskExecutor`), one solver's items after another;
    certificates are computed here, on the problem as stated (each row with its answer if
    ``keep_answers``: :func:`result_row`).
    """
    known: dict[str, tuple[Reference, Diagnostics]] = {}
    executor = DaskExecutor(workers, scheduler) if workers or scheduler else make_executor(in_process)
    by_solver: dict[str, list[tuple[QP, Profile]]] = {}
    for qp, name, profile in todo:
        by_solver.setdefault(name, []).append((qp, profile))
    try:
        with progress_bar(total=len(todo), desc=label, unit="solve", enabled=progress) as bar:
            for name, items in by_solver.items():
                for (qp, profile), (result, times) in zip(items, executor.time_solves(solvers[name], items, repeats)):
                    if qp.problem_id not in known:
                        known[qp.problem_id] = compute_reference(qp), compute_diagnostics(qp)
                    bar.update()
                    if result.extras.get(OUTPUT_KEY):
                        log.debug("%s on %s printed:\n%s", name, qp.problem_id, result.extras[OUTPUT_KEY].rstrip())
                    yield result_row(
                        result, times, profile, *known[qp.problem_id], name=name, repeats=repeats,
                        keep_answer=keep_answers,
                    )  # fmt: skip
    finally:
        executor.close()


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
    profiles = [config.profile(name) for name in config.profiles]
    with locked(out_dir):
        journal = Journal(out_dir)
        todo = []
        for qp in problems:
            for name in config.solvers:
                for profile in profiles:
                    key = {
                        "problem": qp.problem_id,
                        "solver": name,
                        "profile": profile.name,
                        "problem_hash": qp.content_hash,
                        "solver_version": solvers[name].version,
                        "repeats_asked": config.repeats,
                    }
                    if journal.has(key):
                        continue
                    reason = config.known.reason(qp.problem_id, name, profile)
                    if reason is None:
                        todo.append((qp, name, profile))
                    else:  # not run, as qpbenchmark does not run it: no answer, its time 0
                        result = SolveResult(qp, name, solvers[name].version, profile.name, SolveStatus.NOT_SOLVED,
                                             reason=reason)  # fmt: skip
                        reference, diagnostics = compute_reference(qp), compute_diagnostics(qp)
                        journal.append(result_row(result, [0.0], profile, reference, diagnostics, name, config.repeats))
        rows = collect(
            todo,
            solvers,
            config.repeats,
            progress,
            in_process=config.in_process,
            workers=config.workers,
            scheduler=config.scheduler,
            keep_answers=True,
        )
        for row in rows:
            journal.append(row)
    return journal


def unique(values: Iterable[str]) -> tuple[str, ...]:
    """Values in first-seen order without repeats."""
    return tuple(dict.fromkeys(values))
