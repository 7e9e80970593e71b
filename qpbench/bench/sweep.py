"""``qpbench bench sweep``: how a sweep scales on Dask, measured on this machine in one run.

The same study (chapter 4, DAQP in the loop, random obstacle positions) runs in this process,
then on local clusters of 1 and 2 workers (clusters started and warmed up before the clock
starts). From the episodes per second: the speed-up of 2 workers over 1, the serial fraction
``f`` that Amdahl's law ``S(p) = 1 / (f + (1 - f) / p)`` gives for it, the efficiency of 2
workers against twice this process, and Dask's cost per task from tasks that do nothing,
submitted at once to 1 worker: the round trip a worker waits per task (with
``worker-saturation = 1`` a worker holds one task at a time) and the CPU the scheduler and
client spend per task (they run in this process). What these imply for 100 workers is printed
beside: Amdahl's speed-up, and how busy the scheduler would be (cores) with 100 workers
finishing episodes of this length.

Then the same draws with the book's network in the loop, in this process: one episode after the
other, and all of them advanced together in one batch
(:func:`~qpbench.problems.experiments.sweep.run_episodes`), and DAQP's in one batch; the ratios of their
episodes per second to one by one. A DAQP episode that fails a tick leaves its batch and runs
alone, in the batch's time.
"""

from __future__ import annotations

import statistics
import time

import pandas as pd

from qpbench.distributed import DaskExecutor
from qpbench.problems.experiments.study import Study, study_from_dict
from qpbench.problems.experiments.sweep import run_episode, run_episodes

#: Tasks timed for the per-task overhead.
EMPTY_TASKS = 200


def bench_study(episodes: int, duration: float, solver: str = "daqp") -> Study:
    """The benchmark's study: ``episodes`` random obstacle positions, chapter 4, ``solver`` in the loop."""
    return study_from_dict(
        {
            "name": "bench-sweep",
            "scenarios": ["ch4-single-obstacle"],
            "solvers": [solver],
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
    serial = [run_episode(study, episode) for episode in todo]
    rows = [_row("this process", 0, serial, time.perf_counter() - start)]
    overhead = round_trip = float("nan")
    for workers in (1, 2):
        executor = DaskExecutor(workers)
        try:
            warm = [(f"warm-{i}", (study, todo[i % len(todo)]), 600.0) for i in range(workers)]
            list(executor.map(run_episode, warm))
            tasks = [(episode.key.replace("/", "-"), (study, episode), 600.0) for episode in todo]
            start = time.perf_counter()
            results = [value for _, value, _, _ in executor.map(run_episode, tasks)]
            rows.append(_row("Dask LocalCluster", workers, results, time.perf_counter() - start))
            if workers == 1:  # Dask's own cost: tasks that do nothing, submitted and gathered at once
                start, cpu = time.perf_counter(), time.process_time()
                executor.client.gather(executor.client.map(_nothing, range(EMPTY_TASKS), pure=False))
                round_trip = (time.perf_counter() - start) / EMPTY_TASKS
                overhead = (time.process_time() - cpu) / EMPTY_TASKS  # the scheduler and client run here
        finally:
            executor.close()
    network = bench_study(episodes, duration, "network")
    draws = network.episodes()
    run_episodes(network, draws[:2])  # the batch's first-call costs, before the clock
    start = time.perf_counter()
    alone = [run_episode(network, episode) for episode in draws]
    rows.append(_row("this process, the book's network", 0, alone, time.perf_counter() - start))
    for engine, chosen, episodes_of in (("the book's network", network, draws), ("DAQP", study, todo)):
        start = time.perf_counter()
        together = run_episodes(chosen, episodes_of)
        rows.append(_row(f"this process, {engine}, one batch", 0, together, time.perf_counter() - start))
    table = pd.DataFrame(rows)
    one, two = table["episodes_per_s"].iloc[1], table["episodes_per_s"].iloc[2]
    speedup = two / one
    fraction = min(max(2 / speedup - 1, 0.0), 1.0)
    episode_s = float(table["episode_s"].iloc[0])
    figures = {
        "speedup_2_over_1": speedup,
        "efficiency_2_workers": two / (2 * table["episodes_per_s"].iloc[0]),
        "serial_fraction": fraction,
        "task_round_trip_ms": 1e3 * round_trip,
        "scheduler_cpu_per_task_ms": 1e3 * overhead,
        "episode_s": episode_s,
        "speedup_at_100_workers": 1 / (fraction + (1 - fraction) / 100),
        "scheduler_load_at_100_workers": 100 * overhead / episode_s,
        "batched_over_alone": table["episodes_per_s"].iloc[4] / table["episodes_per_s"].iloc[3],
        "daqp_batched_over_alone": table["episodes_per_s"].iloc[5] / table["episodes_per_s"].iloc[0],
    }
    return table, figures


def _row(engine: str, workers: int, rows: list, seconds: float) -> dict:
    """One engine's line: episodes finished, wall time, episodes per second, and the median
    episode's own wall time (measured where it ran: the rest is the engine's)."""
    done = [row for row in rows if isinstance(row, dict) and row.get("status") == "done"]
    return {
        "engine": engine,
        "workers": workers,
        "batch": max((row["batch"] for row in done), default=0),
        "episodes": len(done),
        "wall_s": seconds,
        "episodes_per_s": len(done) / seconds,
        "episode_s": statistics.median(row["wall_time_s"] for row in done) if done else float("nan"),
    }


def _nothing(i: int) -> int:
    return i
