"""Named closed-loop runs: run by name in a worker process, and on disk, as ``simulate`` and
``claims`` write them and the report reads them.

A run is two files in a directory: ``SCENARIO-SOLVER.parquet`` (one row per tick:
:meth:`~qpbench.problems.loop.trajectory.Trajectory.to_frame`) and ``SCENARIO-SOLVER-metrics.json``
(the scenario, the solver, the simulated duration, the failed ticks, where the loop diverged if
it did, and the book's metrics).
"""

from __future__ import annotations

import json
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from qpbench.cache import write_atomically
from qpbench.exceptions import ResultsError, ScenarioError
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.metrics import compute_metrics
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.simulation import loop_solver, simulate, tick_count
from qpbench.problems.loop.trajectory import Divergence, Trajectory
from qpbench.progress import set_progress
from qpbench.results import write_frame
from qpbench.solvers import get_solver
from qpbench.tolerances import get_profile
from qpbench.validation import MAX_MAGNITUDE

SUFFIX = "-metrics.json"


def run_scenario(
    name: str, overrides: dict, solver: str, reference: str | None, profile: str, progress: bool
) -> tuple[Trajectory, float]:
    """Scenario ``name`` (``overrides`` applied) closed loop with solver ``solver`` (and
    ``reference`` alongside): its trajectory and wall seconds. What ``qpbench simulate`` runs in a
    worker process (:meth:`~qpbench.execution.IsolatedExecutor.map`), so everything goes by name."""
    set_progress(progress)
    scenario = get_scenario(name, **overrides)
    in_loop, alongside = loop_solver(solver, scenario), get_solver(reference) if reference else None
    start = time.perf_counter()
    trajectory = simulate(scenario, in_loop, get_profile(profile), reference=alongside, progress=True)
    return trajectory, time.perf_counter() - start


@dataclass(frozen=True)
class LoopRun:
    """One closed-loop run read back: the scenario (rebuilt from its name), the solver, the trajectory."""

    scenario: Scenario
    solver: str
    trajectory: Trajectory
    metrics: dict


def loop_stem(scenario: str, solver: str) -> str:
    """File stem of a run: one per scenario and solver (``module:callable`` made file-safe)."""
    return f"{scenario}-{re.sub(r'[^A-Za-z0-9._-]', '_', solver)}"


def write_loop(
    out_dir: Path, trajectory: Trajectory, scenario: Scenario, solver: str, metrics: dict | None = None
) -> Path:
    """Write the run's two files into ``out_dir`` (created); return the trajectory's path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = compute_metrics(trajectory, scenario) if metrics is None else metrics
    stem = loop_stem(scenario.name, solver)
    path = out_dir / f"{stem}.parquet"
    frame = trajectory.to_frame()
    write_frame(frame, path)
    meta = {
        "scenario": scenario.name,
        "solver": solver,
        "duration": scenario.duration,
        "section": scenario.section,
        "failed_ticks": trajectory.failures,
        "divergence": trajectory.divergence.as_dict() if trajectory.divergence else None,
        "metrics": metrics,
    }
    text = json.dumps(meta, indent=2, default=_number)
    write_atomically(out_dir / f"{stem}{SUFFIX}", lambda temporary: Path(temporary).write_text(text))
    return path


def read_loops(directory: Path, damaged: list[str] | None = None) -> list[LoopRun]:
    """Every run written into ``directory`` by :func:`write_loop`, sorted by scenario and solver.

    A run is checked: its scenario known, its duration 1 to :data:`~qpbench.problems.loop.simulation.MAX_TICKS`
    control periods, one or more ticks, every number of its series finite-or-NaN and within
    :data:`~qpbench.validation.MAX_MAGNITUDE`, its metrics a table. With ``damaged`` (a list), a run
    that fails is left out and what is wrong with it appended there.

    Raises
    ------
    ResultsError
        Without ``damaged``: if a run's files are unreadable or fail the checks.
    """
    runs = []
    for meta_path in sorted(directory.glob(f"*{SUFFIX}")):
        try:
            runs.append(_read_loop(meta_path))
        except (OSError, ValueError, KeyError, TypeError, OverflowError, ScenarioError) as error:
            problem = f"{meta_path}: not a closed-loop run of qpbench ({type(error).__name__}: {error})"
            if damaged is None:
                raise ResultsError(problem) from None
            damaged.append(problem)
    return runs


def _read_loop(meta_path: Path) -> LoopRun:
    meta = json.loads(meta_path.read_text())
    frame = pd.read_parquet(meta_path.with_name(meta_path.name[: -len(SUFFIX)] + ".parquet"))
    scenario = get_scenario(meta["scenario"], duration=float(meta["duration"]))
    tick_count(scenario)
    numbers = frame.select_dtypes("number").to_numpy(dtype=float)
    if frame.empty:
        raise ValueError("no tick")
    if not (np.abs(numbers[~np.isnan(numbers)]) <= MAX_MAGNITUDE).all():
        raise ValueError(f"a value in its series is infinite or beyond {MAX_MAGNITUDE:g}")
    if not isinstance(meta["metrics"], dict):
        raise TypeError(f"metrics is a {type(meta['metrics']).__name__}, expected a table")
    trajectory = Trajectory.from_frame(frame)
    if meta.get("divergence"):
        trajectory.divergence = Divergence(**meta["divergence"])
    return LoopRun(scenario, str(meta["solver"]), trajectory, meta["metrics"])


def _number(value: object) -> float | None:
    """JSON for NumPy scalars; NaN and inf as null (JSON has neither)."""
    number = float(value)  # type: ignore[arg-type]
    return number if math.isfinite(number) else None
