"""Closed-loop runs on disk, as ``simulate`` and ``claims`` write them and the report reads them.

A run is two files in a directory: ``SCENARIO-SOLVER.parquet`` (one row per tick:
:meth:`~qpbench.problems.simulation.Trajectory.to_frame`) and ``SCENARIO-SOLVER-metrics.json``
(the scenario, the solver, the simulated duration, the failed ticks and the book's metrics).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from qpbench.cache import write_atomically
from qpbench.exceptions import ResultsError, ScenarioError
from qpbench.results import write_frame

from .chapters import get_scenario
from .metrics import compute_metrics
from .scenario import Scenario
from .simulation import Trajectory

SUFFIX = "-metrics.json"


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
        "metrics": metrics,
    }
    text = json.dumps(meta, indent=2, default=_number)
    write_atomically(out_dir / f"{stem}{SUFFIX}", lambda temporary: Path(temporary).write_text(text))
    return path


def read_loops(directory: Path) -> list[LoopRun]:
    """Every run written into ``directory`` by :func:`write_loop`, sorted by scenario and solver.

    Raises
    ------
    ResultsError
        If a run's files are unreadable or name a scenario qpbench does not know.
    """
    runs = []
    for meta_path in sorted(directory.glob(f"*{SUFFIX}")):
        try:
            meta = json.loads(meta_path.read_text())
            frame = pd.read_parquet(meta_path.with_name(meta_path.name[: -len(SUFFIX)] + ".parquet"))
            scenario = get_scenario(meta["scenario"], duration=float(meta["duration"]))
            runs.append(LoopRun(scenario, str(meta["solver"]), Trajectory.from_frame(frame), meta["metrics"]))
        except (OSError, ValueError, KeyError, TypeError, ScenarioError) as error:
            raise ResultsError(
                f"{meta_path}: not a closed-loop run of qpbench ({type(error).__name__}: {error})"
            ) from None
    return runs


def _number(value: object) -> float | None:
    """JSON for NumPy scalars; NaN and inf as null (JSON has neither)."""
    number = float(value)  # type: ignore[arg-type]
    return number if math.isfinite(number) else None
