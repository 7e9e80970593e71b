"""``qpbench bench sweep``: how a sweep scales on Dask, measured on this machine in one run.

The same study (chapter 4, DAQP in the loop, random obstacle positions) runs in this process,
then on local clusters of 1 and 2 workers (clusters started and warmed up before the clock
starts). From the episodes per second: the speed-up of 2 workers over 1, the serial fraction
``f`` that Amdahl's law ``S(p) = 1 / (f + (1 - f) / p)`` gives for it, and Dask's cost per task
(a task that does nothing, on 1 worker). What these imply for 100 workers is printed beside.
"""

from __future__ import annotations

import time

import pandas as pd

from qpbench.distributed import DaskExecutor

from .study import Study, study_from_dict
from .sweep import run_episode

#: Tasks timed for the per-task overhead.
EMPTY_TASKS = 200


def bench_study(episodes: int, duration: float) -> Study:
    """The benchmark's study: ``episodes`` random obstacle positions, chapter 4, DAQP."""
    return study_from_dict(
        {
            "name": "bench-sweep",
            "scenarios": ["ch4-single-obstacle"],
            "solvers": ["daqp"],
            "duration": duration,
            "random": {"count": episodes, "seed": 0, "obstacles.0.position.0": {"uniform": [-0.2, -0.105]}},
        }
    )


def bench_sweep(episodes: int = 16, duration: float = 0.5) -> tuple[pd.DataFrame, dict[str, float]]:
    """Episodes per second in this process and on 1 and 2 workers; the derived figures (module docstring)."""
    study = bench_study(episodes, duration)
    todo = study.episodes()
    run_episode(study, todo[0])  # imports and first-call costs, before any clock starts
    start = time.perf_counter()
    for episode in todo:
        run_episode(study, episode)
    rows = [_row("this process", 0, len(todo), time.perf_counter() - start)]
    overhead = float("nan")
    for workers in (1, 2):
        executor = DaskExecutor(workers)
        try:
            warm = [(f"warm-{i}", (study, todo[i % len(todo)]), 600.0) for i in range(workers)]
            list(executor.map(run_episode, warm))
            tasks = [(episode.key.replace("/", "-"), (study, episode), 600.0) for episode in todo]
            start = time.perf_counter()
            statuses = [status.value for _, _, status, _ in executor.map(run_episode, tasks)]
            rows.append(_row("Dask LocalCluster", workers, len(todo), time.perf_counter() - start, statuses))
            if workers == 1:
                empty = [(f"empty-{i}", (i,), 60.0) for i in range(EMPTY_TASKS)]
                start = time.perf_counter()
                list(executor.map(_nothing, empty))
                overhead = (time.perf_counter() - start) / EMPTY_TASKS
        finally:
            executor.close()
    table = pd.DataFrame(rows)
    one, two = table["episodes_per_s"].iloc[1], table["episodes_per_s"].iloc[2]
    speedup = two / one
    serial = min(max(2 / speedup - 1, 0.0), 1.0)
    episode_s = 1 / table["episodes_per_s"].iloc[0]
    figures = {
        "speedup_2_over_1": speedup,
        "serial_fraction": serial,
        "task_overhead_ms": 1e3 * overhead,
        "episode_s": episode_s,
        "speedup_at_100_workers": 1 / (serial + (1 - serial) / 100),
        "scheduler_share_at_100_workers": 100 * overhead / episode_s,
    }
    return table, figures


def _row(engine: str, workers: int, episodes: int, seconds: float, statuses: list[str] | None = None) -> dict:
    done = episodes if statuses is None else sum(s == "solved" for s in statuses)
    return {"engine": engine, "workers": workers, "episodes": done, "wall_s": seconds, "episodes_per_s": done / seconds}


def _nothing(i: int) -> int:
    return i
