"""Run a study's episodes (``qpbench sweep``): serially here, or on a Dask cluster; resumable.

Each episode (:class:`~qpbench.problems.experiments.study.Episode`) is one closed loop
(:func:`~qpbench.problems.loop.simulation.simulate`) and gives one row: the parameter point, the
book's metrics (:func:`~qpbench.problems.loop.metrics.compute_metrics`), the wall time and real-time
factor, and a verdict per claim and criterion. Rows are appended to ``sweeps/NAME.jsonl`` as
they finish, so a sweep interrupted resumes where it stopped (whichever engine ran it), and
written to ``sweeps/NAME.parquet`` at the end, with the study beside it (``NAME.json``).

A misbehaving episode costs its own row: an exception is an ``error`` row with its reason, a
loop that diverged a ``diverged`` row (its metrics the ticks' before); in a worker process (a
serial sweep's, a cluster's), an episode past its hard limit is a ``timeout`` row and one whose
worker died a ``crashed`` row (:meth:`~qpbench.distributed.DaskExecutor.map`). With ``batch > 1`` a task is a
batch of episodes (:func:`run_episodes`): an overrun or a dead worker costs the batch's rows.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import socket
import time
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from qpbench.cache import write_atomically
from qpbench.distributed import DaskExecutor
from qpbench.environment import cpu_model
from qpbench.exceptions import SolverNotFound
from qpbench.execution import IsolatedExecutor
from qpbench.problems.experiments.claims import CLAIMS
from qpbench.problems.experiments.study import Episode, Study, StudyError, parameter_value, scenario_at, solver_for
from qpbench.problems.loop.batch import simulate_batch
from qpbench.problems.loop.metrics import ROW_METRICS, compute_metrics, metric_names
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.simulation import loop_limit, loop_solver, simulate
from qpbench.problems.loop.trajectory import Trajectory
from qpbench.progress import progress_bar
from qpbench.results import Journal, locked, write_frame
from qpbench.solvers import get_solver
from qpbench.tolerances import get_profile

log = logging.getLogger(__name__)

#: Where a sweep writes, under ``--out``.
SWEEPS = "sweeps"
#: What names an episode's row, then what must match for it to be resumed.
EPISODE_KEY = ("study", "episode", "solver", "fingerprint", "solver_version")
#: Ticks of the untimed warm-up a process runs the first time it meets a scenario and solver.
WARM_UP_TICKS = 5
#: Episode statuses: finished (whatever its metrics say), stopped when the loop diverged (its
#: metrics are the ticks' before), raised; on a worker, also overran and lost its worker.
DONE, DIVERGED, ERROR = "done", "diverged", "error"


def run_episode(study: Study, episode: Episode) -> dict[str, Any]:
    """Run ``episode`` of ``study`` closed loop; its row (module docstring). Never raises for the
    episode's own failures: they are an ``error`` row with the reason."""
    row = episode_row(study, episode)
    try:
        scenario = scenario_at(episode.scenario, episode.params, study.duration)
        solver = loop_solver(row["solver_run"], scenario)
        reference = get_solver(study.reference) if study.reference else None
        warm_up(episode.scenario, row["solver_run"], study.profile)
        start = time.perf_counter()
        trajectory = simulate(scenario, solver, get_profile(study.profile), reference=reference)
        return _finished(study, row, scenario, trajectory, time.perf_counter() - start, 1)
    except Exception as error:  # noqa: BLE001 - a failing episode is a result
        return _failed(row, error)


def run_episodes(study: Study, episodes: list[Episode]) -> list[dict[str, Any]]:
    """The rows of ``episodes`` (of one scenario and solver), advanced together in one batch where
    they can be (:func:`~qpbench.problems.loop.batch.simulate_batch`), the others, and those that
    leave the batch, one by one (:func:`run_episode`): the rows of one by one. A batched episode's
    ``wall_time_s`` is the batch's over the episodes it finished, and its ``batch`` that number (1
    for an episode run alone)."""
    if len(episodes) < 2 or study.reference:  # a reference solves each tick alongside: the plain loop
        return [run_episode(study, episode) for episode in episodes]
    rows = [episode_row(study, episode) for episode in episodes]
    scenarios: list = [None] * len(episodes)
    try:
        built = [scenario_at(e.scenario, e.params, study.duration) for e in episodes]
        solvers = [loop_solver(row["solver_run"], scenario) for row, scenario in zip(rows, built)]
        warm_up(episodes[0].scenario, rows[0]["solver_run"], study.profile)
        trajectories, seconds = simulate_batch(built, solvers, get_profile(study.profile))
        scenarios = built
    except Exception:  # noqa: BLE001 - each episode alone then says what went wrong with it
        log.warning("%s: a batch of %d episodes failed; running them one by one", study.name, len(episodes),
                    exc_info=True)  # fmt: skip
        trajectories, seconds = [None] * len(episodes), 0.0
    size = sum(trajectory is not None for trajectory in trajectories)
    done = []
    for episode, row, scenario, trajectory in zip(episodes, rows, scenarios, trajectories):
        if trajectory is None:
            done.append(run_episode(study, episode))
            continue
        try:
            done.append(_finished(study, row, scenario, trajectory, seconds / size, size))
        except Exception as error:  # noqa: BLE001 - as in run_episode
            done.append(_failed(row, error))
    return done


@functools.cache
def warm_up(scenario: str, solver: str, profile: str) -> None:
    """A few ticks of ``scenario`` with ``solver`` in the loop, untimed, the first time this process
    meets the pair (a worker's first task): imports, numba's cache loads and first calls then stay
    out of the episodes' wall times (a process's first 1 s DAQP episode took 0.26 s, the next ones
    0.04; the book network's 2.2x). What goes wrong here is the episode's to report, not the
    warm-up's."""
    try:
        short = scenario_at(scenario, {}, WARM_UP_TICKS * scenario_at(scenario, {}).dt)
        simulate(short, loop_solver(solver, short), get_profile(profile))
    except Exception:  # noqa: BLE001 - the episode itself runs next and says what is wrong
        log.debug("warm-up of %s with %s failed", scenario, solver, exc_info=True)


def _finished(
    study: Study, row: dict[str, Any], scenario: Scenario, trajectory: Trajectory, seconds: float, batch: int
) -> dict[str, Any]:
    """The row of an episode that ran to its end (or diverged) in ``seconds`` (wall), in a batch of
    ``batch``. A diverged episode's verdicts are the ticks' before it, and it is no success."""
    metrics = compute_metrics(trajectory, scenario)
    simulated = len(trajectory.t) * scenario.dt  # the scenario's duration, unless the loop diverged
    metrics.update(wall_time_s=seconds, real_time_factor=simulated / seconds, duration=scenario.duration)
    verdicts = judge(study, row["scenario"], metrics, {row["scenario"]: (trajectory, scenario)})
    reason = verdicts.pop("reason")
    if trajectory.divergence is not None:
        verdicts["success"] = False
        reason = "; ".join(filter(None, (str(trajectory.divergence), reason)))
    return {
        **row,
        **metrics,
        **verdicts,
        "status": DONE if trajectory.divergence is None else DIVERGED,
        "reason": reason,
        "host": socket.gethostname(),
        "cpu": cpu_model(),
        "batch": batch,
    }


def _failed(row: dict[str, Any], error: Exception) -> dict[str, Any]:
    """The ``error`` row of an episode that raised ``error``."""
    return {**row, "status": ERROR, "reason": f"{type(error).__name__}: {error}", "traceback": traceback.format_exc()}


def episode_row(study: Study, episode: Episode) -> dict[str, Any]:
    """The columns every row of ``episode`` has, whatever became of it."""
    solver_run = solver_for(episode.solver, episode.scenario)
    return {
        "study": study.name,
        "episode": episode.key,
        "solver": episode.solver,
        "fingerprint": study.fingerprint,
        "solver_version": _solver_version(solver_run),
        "scenario": episode.scenario,
        "solver_run": solver_run,
        "index": episode.index,
        "params": json.dumps(episode.params, sort_keys=True),
        **{f"param:{path}": _scalar(value) for path, value in episode.params.items()},
    }


def check_criteria(study: Study) -> None:
    """Refuse a criterion on a metric that its scenarios' loops do not have (it would fail every episode).

    Raises
    ------
    StudyError
        Naming the criterion, the scenario and the metrics there are.
    """
    for scenario in study.scenarios:
        names = metric_names(scenario_at(scenario, {}), bool(study.reference))
        for criterion in study.criteria:
            if criterion.scenario in ("", scenario) and criterion.metric not in names:
                raise StudyError(
                    f"criteria: {criterion.text!r}: {scenario} has no metric '{criterion.metric}' "
                    f"(its metrics: {', '.join(sorted(names))})"
                )


def judge(study: Study, scenario: str, metrics: dict[str, float], runs: dict) -> dict[str, Any]:
    """``claim:KEY`` (holds?) and ``value:KEY`` for the study's claims on ``scenario``,
    ``criterion:TEXT`` for its criteria, ``success``: all of them hold (no failed tick when
    there are none), and ``reason``: the claims that could not be measured on this episode (a
    claim over periods on a run shorter than one), which do not hold."""
    verdicts: dict[str, Any] = {}
    unmeasured = []
    for claim in (c for c in CLAIMS if c.key in study.claims and c.scenarios == (scenario,)):
        assert claim.measure is not None and claim.holds is not None  # a study's claims are measurable
        try:
            value = float(claim.measure(runs))
        except (ValueError, IndexError, KeyError) as error:
            value = math.nan
            unmeasured.append(f"{claim.key} not measurable on this run ({type(error).__name__}: {error})")
        verdicts[f"value:{claim.key}"] = value
        verdicts[f"claim:{claim.key}"] = bool(np.isfinite(value) and claim.holds(value))
    for criterion in study.criteria:
        if criterion.scenario in ("", scenario):
            verdicts[f"criterion:{criterion.text}"] = criterion.holds(metrics)
    judged = [v for k, v in verdicts.items() if not k.startswith("value:")]
    verdicts["success"] = all(judged) if judged else metrics["failed_ticks"] == 0
    verdicts["reason"] = "; ".join(unmeasured)
    return verdicts


def run_sweep(
    study: Study,
    out_dir: str | Path,
    workers: int = 0,
    scheduler: str | None = None,
    progress: bool = True,
    batch: int = 1,
    in_process: bool = False,
) -> pd.DataFrame:
    """Run every episode of ``study`` not yet in ``out_dir/sweeps/NAME.jsonl``; return all its rows.

    ``workers = 0`` runs the episodes one after the other in a worker process
    (:meth:`~qpbench.execution.IsolatedExecutor.map`: a solver that ends its process or hangs
    costs its episode's row, ``crashed`` or ``timeout``), or here with ``in_process`` (no such
    protection); otherwise on a local Dask cluster of ``workers`` processes, or on the cluster at
    ``scheduler``. ``batch > 1`` advances
    up to that many episodes of one scenario and solver together (:func:`run_episodes`; on a
    cluster, one task each): the same rows, in less time.

    Raises
    ------
    QPBenchError
        Before anything runs, if a solver is unknown; if the journal holds this study's episodes
        run with other settings or solver versions.
    """
    directory = Path(out_dir) / SWEEPS
    episodes = study.episodes()
    for episode in episodes:  # unknown solvers and metrics end the sweep before it starts
        get_solver(solver_for(episode.solver, episode.scenario))
    if study.reference:
        try:
            get_solver(study.reference)
        except SolverNotFound as error:
            raise StudyError(f"reference: {error}") from None
    check_criteria(study)
    with locked(directory, f".{study.name}.lock"):
        journal = Journal(directory, f"{study.name}.jsonl", EPISODE_KEY, ROW_METRICS)
        todo = [e for e in episodes if not journal.has(_key(study, e))]
        write_atomically(
            directory / f"{study.name}.json",
            lambda path: Path(path).write_text(json.dumps(study.as_dict(), indent=2, default=str)),
        )
        with progress_bar(total=len(todo), desc=f"qpbench sweep {study.name}", unit="episode", enabled=progress) as bar:
            for row in _rows(study, todo, workers, scheduler, batch, in_process):
                journal.append(row)
                bar.update()
        frame = _study_rows(journal.frame(), study, episodes)
        write_frame(frame, directory / f"{study.name}.parquet")
    return frame


def _rows(
    study: Study, episodes: list[Episode], workers: int, scheduler: str | None, batch: int, in_process: bool
) -> Iterator[dict[str, Any]]:
    if not episodes:
        return
    chunks = _chunks(episodes, batch)
    serial = not workers and not scheduler
    if serial and in_process:
        for chunk in chunks:
            yield from run_episodes(study, chunk)
        return
    executor = IsolatedExecutor() if serial else DaskExecutor(workers or None, scheduler)
    try:
        tasks = [(_task_key(chunk), (study, chunk), sum(_limit(study, e) for e in chunk)) for chunk in chunks]
        for chunk, (_, value, status, reason) in zip(chunks, executor.map(run_episodes, tasks)):
            if isinstance(value, list):
                yield from value
            else:
                yield from ({**episode_row(study, e), "status": status.value, "reason": reason} for e in chunk)
    finally:
        executor.close()


def _chunks(episodes: list[Episode], batch: int) -> list[list[Episode]]:
    """``episodes`` in runs of at most ``batch`` of one scenario and solver, in their order."""
    chunks: list[list[Episode]] = []
    for episode in episodes:
        last = chunks[-1] if chunks else None
        if last and len(last) < batch and (last[0].scenario, last[0].solver) == (episode.scenario, episode.solver):
            last.append(episode)
        else:
            chunks.append([episode])
    return chunks


def _task_key(chunk: list[Episode]) -> str:
    """A Dask key for a task of ``chunk``'s episodes (unique in a sweep: its first episode's)."""
    key = chunk[0].key.replace("/", "-")
    return key if len(chunk) == 1 else f"{key}+{len(chunk) - 1}"


def _limit(study: Study, episode: Episode) -> float:
    return loop_limit(study.duration or _default_duration(episode.scenario))


@functools.cache
def _solver_version(name: str) -> str:
    """The version of solver ``name`` (looked up once: every episode's row carries it)."""
    return get_solver(name).version


@functools.cache
def _default_duration(scenario: str) -> float:
    """Scenario ``scenario``'s own duration (s), built once."""
    return scenario_at(scenario, {}).duration


def _key(study: Study, episode: Episode) -> dict[str, str]:
    row = episode_row(study, episode)
    return {field: row[field] for field in EPISODE_KEY}


def _study_rows(frame: pd.DataFrame, study: Study, episodes: list[Episode]) -> pd.DataFrame:
    """The journal's rows of ``episodes``, in their order."""
    order = {(e.key, e.solver): i for i, e in enumerate(episodes)}
    if frame.empty:
        raise StudyError(f"study '{study.name}' has no episode")
    position = [order.get((k, s), -1) for k, s in zip(frame["episode"], frame["solver"])]
    frame = frame.assign(_order=position)
    return frame[frame["_order"] >= 0].sort_values("_order").drop(columns="_order").reset_index(drop=True)


def read_sweep(path: str | Path) -> tuple[Study, pd.DataFrame]:
    """A sweep written by :func:`run_sweep`: its study and rows, from ``sweeps/NAME.parquet``.

    Raises
    ------
    ResultsError
        If the parquet file or the study beside it is missing or damaged.
    """
    from qpbench.exceptions import ResultsError
    from qpbench.problems.experiments.study import study_from_dict

    path = Path(path)
    try:
        frame = pd.read_parquet(path)
        study = study_from_dict(json.loads(path.with_suffix(".json").read_text(encoding="utf-8")), max_episodes=None)
    except (OSError, ValueError, StudyError) as error:
        raise ResultsError(f"{path}: not a readable sweep ({error})") from None
    missing = {"episode", "solver", "scenario", "status"} - set(frame.columns)
    if missing:
        raise ResultsError(f"{path}: not a sweep (no column {sorted(missing)})")
    return study, frame


def summarize_sweep(study: Study, frame: pd.DataFrame) -> pd.DataFrame:
    """One row per scenario and solver: episodes, finished, successes with a 95% Wilson interval,
    median real-time factor, the largest batch an episode ran in, and for a one-parameter grid
    ``holds_up_to``: the largest grid value up to which every episode succeeds (NaN if it fails at
    the smallest), beside the scenario's own value of the parameter (``scenario_value``: the book's
    eps, gain, ...); on a grid of names (``g.kind``) or arrays ``holds_up_to`` has no order to follow
    and is left out."""
    from scipy.stats import binomtest

    rows = []
    for (scenario, solver), group in frame.groupby(["scenario", "solver"], sort=False):
        done = group[group["status"] == DONE]
        successes = int(done["success"].astype(bool).sum()) if "success" in done else 0
        low, high = binomtest(successes, len(group)).proportion_ci(method="wilson") if len(group) else (np.nan, np.nan)
        row = {
            "scenario": scenario,
            "solver": solver,
            "network": group["solver_run"].iloc[0],
            "episodes": len(group),
            "finished": len(done),
            "diverged": int((group["status"] == DIVERGED).sum()),
            "successes": successes,
            "success_fraction": successes / len(group),
            "ci_low": low,
            "ci_high": high,
            "median_real_time_factor": float(done["real_time_factor"].median()) if len(done) else np.nan,
            "batch": int(done["batch"].max()) if "batch" in done and done["batch"].notna().any() else 1,
        }
        if len(study.grid) == 1 and study.is_numeric(next(iter(study.grid))):
            path = next(iter(study.grid))
            row["holds_up_to"] = holds_up_to(group, f"param:{path}")
            row["scenario_value"] = parameter_value(scenario, path)
        rows.append(row)
    return pd.DataFrame(rows)


def summary_view(summary: pd.DataFrame) -> pd.DataFrame:
    """:func:`summarize_sweep`'s table to read, the answers first: the solver (a chapter network by
    its name), the largest grid value up to which every episode succeeds ("none": not even the
    smallest) beside the scenario's own value, successes in % with their 95 % interval, episodes
    run and finished, the median real-time factor (RTF, simulated s per wall s), and where episodes
    ran in batches, the largest batch (a batched episode's wall time is its share of the batch's)."""
    view = pd.DataFrame({"scenario": summary["scenario"], "solver": summary["network"]})
    if "holds_up_to" in summary:
        view["holds up to"] = [("none" if math.isnan(v) else v) for v in summary["holds_up_to"]]
        view["scenario's"] = summary["scenario_value"]
    view["success % [95% CI]"] = [
        f"{100 * f:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]"
        for f, lo, hi in zip(summary["success_fraction"], summary["ci_low"], summary["ci_high"])
    ]
    view["runs"], view["done"] = summary["episodes"], summary["finished"]
    if "diverged" in summary and (summary["diverged"] > 0).any():
        view["diverged"] = summary["diverged"]
    view["RTF"] = summary["median_real_time_factor"].round(1)
    if "batch" in summary and (summary["batch"] > 1).any():  # a batched episode's time is its share of the batch's
        view["batch"] = summary["batch"]
    return view


def holds_up_to(group: pd.DataFrame, column: str) -> float:
    """Largest value of ``column`` such that every episode at it and at every smaller value succeeded."""
    ok = (group["status"] == DONE) & group.get("success", pd.Series(False, index=group.index)).fillna(False).astype(
        bool
    )
    best = math.nan
    for value, passed in ok.groupby(group[column]).all().sort_index().items():
        if not passed:
            break
        best = float(value)
    return best


def _scalar(value: Any) -> Any:
    """A parameter value as one parquet cell: a number, a string, or JSON for a list."""
    return json.dumps(value) if isinstance(value, list | dict) else value
