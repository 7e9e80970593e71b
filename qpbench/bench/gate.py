"""``qpbench bench gate``: does ``check --baseline`` survive noise, and does it catch a real slowdown?

The experiment of the CI-gate issue: save a baseline of a solver, then run the speed check
``runs`` times with no change, and ``runs`` times with the same solver made ``factor`` times
slower (:class:`Slowed`, which spins for ``factor - 1`` times each solve's own time), optionally
while another process keeps one core busy (``load``). It reports how many of each passed, with
the slowdowns measured: a gate worth its name passes every unchanged run and fails every slowed
one.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import pandas as pd

from qpbench.baseline import describe_measurement, make_baseline, measure_ratios
from qpbench.check import run_checks
from qpbench.defaults import ANCHOR, MAX_SLOWDOWN, SPEED_ROUNDS
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.solvers import Solver, get_solver
from qpbench.tolerances import Profile


class Slowed(Solver):
    """``solver`` made ``factor`` times slower: after each solve it spins for ``factor - 1`` times
    the solve's wall time (a busy CPU, as a slower algorithm would be; a sleep is coarser than a
    solve of 50 us). Same name, same answers."""

    def __init__(self, solver: Solver, factor: float) -> None:
        self.inner, self.factor = solver, factor
        self.name, self.version = solver.name, solver.version
        self.checked_against_reference = solver.checked_against_reference

    def solve(self, qp: QP, profile: Profile):
        start = time.perf_counter()
        result = self.inner.solve(qp, profile)
        end = time.perf_counter()
        until = end + (self.factor - 1.0) * (end - start)
        while time.perf_counter() < until:
            pass
        return result


def _spin(stop) -> None:  # pragma: no cover - runs in the load process
    while not stop.is_set():
        sum(range(10_000))


@contextmanager
def cpu_load(enabled: bool) -> Iterator[None]:
    """Another process that keeps one core busy while the block runs (nothing if not ``enabled``)."""
    if not enabled:
        yield
        return
    context = multiprocessing.get_context("spawn")
    stop = context.Event()
    process = context.Process(target=_spin, args=(stop,), daemon=True)
    process.start()
    try:
        yield
    finally:
        stop.set()
        process.join(5)
        if process.is_alive():
            process.kill()


def bench_gate(
    problems: Sequence[QP],
    solver_name: str,
    profile: Profile,
    suite: str,
    chapters: Sequence[int] | None,
    runs: int = 20,
    factor: float = 3.0,
    load: bool = True,
    rounds: int = SPEED_ROUNDS,
    max_slowdown: float = MAX_SLOWDOWN,
    progress: bool = True,
) -> pd.DataFrame:
    """One row per check run: ``change`` (``none`` or ``slowed Nx``), passed, slowdown and its interval."""
    solver, anchor = get_solver(solver_name), get_solver(ANCHOR)
    solvers = {solver_name: solver, ANCHOR: anchor}
    measurement = describe_measurement(suite, problems, profile, [solver_name], chapters, None, rounds)
    rows = run_checks(problems, solvers, profile, rounds=rounds).rows
    baseline = make_baseline(rows, measure_ratios(rows, problems, solvers, anchor, profile, rounds), measurement)
    records = []
    changes = [("none", solver)] * runs + [(f"slowed {factor:g}x", Slowed(solver, factor))] * runs
    with (
        cpu_load(load),
        progress_bar(total=len(changes), desc="qpbench bench gate", unit="check", enabled=progress) as bar,
    ):
        for change, candidate in changes:
            outcome = run_checks(
                problems, {solver_name: candidate}, profile, baseline=baseline, max_slowdown=max_slowdown, rounds=rounds
            )
            slowdown = outcome.slowdowns.get(solver_name)
            records.append(
                {
                    "change": change,
                    "passed": outcome.passed,
                    "slowdown": slowdown.ratio if slowdown else float("nan"),
                    "low": slowdown.low if slowdown else float("nan"),
                    "high": slowdown.high if slowdown else float("nan"),
                    "problems": len(slowdown.problems) if slowdown else 0,
                    "findings": len(outcome.findings),
                }
            )
            bar.update()
    return pd.DataFrame(records)


def summarise_gate(runs: pd.DataFrame) -> pd.DataFrame:
    """Per change: runs, how many passed, and the range of the slowdowns measured."""
    return (
        runs.groupby("change", sort=False)
        .agg(
            runs=("passed", "size"),
            passed=("passed", "sum"),
            slowdown_min=("slowdown", "min"),
            slowdown_max=("slowdown", "max"),
            lowest_low=("low", "min"),
            highest_low=("low", "max"),
        )
        .reset_index()
    )
