"""Runs on a real Dask LocalCluster (2 workers): the serial run's answers, a misbehaving solver
costing only its own results, the journal shared with serial runs, and bad engine options."""

from __future__ import annotations

import faulty_solvers as faulty
import pytest

from qpbench.cli import main
from qpbench.distributed import DASK_CONFIG, DaskExecutor, local_cores, pin_to_core
from qpbench.environment import cpu_model
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.runner import RunConfig, run

COMPARED = ["problem", "solver", "profile", "status", "certified", "reference_status"]


@pytest.fixture(scope="module")
def problems(default_suite) -> list[QP]:
    """Five problems of chapters 2 and 4 (an infeasible one among them)."""
    chosen = [qp for qp in default_suite if qp.metadata.chapter == 2][:2]
    chosen += [qp for qp in default_suite if qp.metadata.chapter == 4][:3]
    return chosen


def _frame(problems, tmp_path, **engine):
    config = RunConfig(("daqp", "rnn-generic"), ("low", "mid"), repeats=1, **engine)
    return run(problems, config, tmp_path, progress=False).frame().sort_values(COMPARED[:3]).reset_index(drop=True)


def test_a_distributed_run_gives_the_serial_answers(problems, tmp_path):
    serial = _frame(problems, tmp_path / "serial", in_process=True)
    distributed = _frame(problems, tmp_path / "dask", workers=2)
    assert distributed[COMPARED].equals(serial[COMPARED])
    assert (distributed["objective"].round(9).fillna(0) == serial["objective"].round(9).fillna(0)).all()
    assert distributed["host"].notna().all() and set(distributed["host"]) == set(serial["host"])
    assert set(distributed["cpu"]) == set(serial["cpu"]) == {cpu_model()} != {""}  # the worker's CPU, per row


def test_the_journal_is_the_same_whichever_engine_ran(problems, tmp_path):
    first = _frame(problems[:3], tmp_path, workers=2)
    resumed = _frame(problems, tmp_path, in_process=True)  # the first three problems are not redone
    again = resumed[resumed["problem"].isin(first["problem"])].reset_index(drop=True)
    assert again["wall_time"].equals(first["wall_time"])
    assert len(resumed) == 2 * 2 * len(problems)


@pytest.mark.parametrize(
    "cls, status, reason",
    [
        (faulty.SleepsForever, "timeout", "worker restarted"),
        (faulty.Segfaults, "crashed", "worker died"),
        (faulty.Raises, "solver_error", "RuntimeError: solver bug"),
    ],
    ids=["sleeps", "segfaults", "raises"],
)
def test_a_faulty_solver_on_the_cluster_costs_its_own_results(problems, tmp_path, cls, status, reason):
    solver = cls()
    config = RunConfig((solver.name, "daqp"), ("mid",), repeats=1, time_limit=0.5, workers=2)
    feasible = [qp for qp in problems if compute_reference(qp).certified]
    frame = run(
        faulty.fault_problems(feasible, 2), config, tmp_path, progress=False, solvers={solver.name: solver}
    ).frame()
    mine, daqp = frame[frame["solver"] == solver.name], frame[frame["solver"] == "daqp"]
    assert list(mine["status"]) == [status] * 2
    assert mine["reason"].str.contains(reason, regex=False).all(), list(mine["reason"])
    assert len(daqp) == 2 and daqp["certified"].all()  # the run went on, on restarted workers


@pytest.mark.parametrize(
    "options, message",
    [
        (["--workers", "4096"], "cores, and a time is honest only with at most one busy worker per core"),
        (["--workers", "2", "--in-process"], "--in-process and --workers exclude each other"),
        (["--workers", "0"], "expected a positive integer"),
        (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9: cannot reach it"),
        (["--scheduler", "not-an-address"], "--scheduler not-an-address: cannot reach it"),
    ],
    ids=["more-than-cores", "two-engines", "zero", "unreachable", "malformed"],
)
def test_bad_engine_options_are_one_error_line(tmp_path, capsys, options, message, default_suite):
    with pytest.raises(SystemExit) if "0" in options else _no_exit():
        status = main(["run", "--solver", "daqp", "--chapter", "2", "--out", str(tmp_path), "-q", *options])
        assert status == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "results.parquet").exists()


class _no_exit:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _worker_settings() -> tuple[dict, list[int]]:
    import os

    import dask

    return {key: dask.config.get(key) for key in DASK_CONFIG}, sorted(os.sched_getaffinity(0))


def test_a_local_worker_runs_quiet_on_a_core_of_its_own():
    """The settings that keep a worker's event loop from slowing the task it times (the
    profiler off, the monitors once a second) reach the worker processes themselves, and each
    local worker runs on one core of its own, its task threads too (Linux)."""
    executor = DaskExecutor(2)
    try:
        futures = [executor.client.submit(_worker_settings, pure=False, key=f"settings-{i}") for i in range(4)]
        answers = executor.client.gather(futures)
        loops = executor.client.run(lambda: sorted(__import__("os").sched_getaffinity(0)))
    finally:
        executor.close()
    assert all(settings == DASK_CONFIG for settings, _ in answers)
    assert answers[0][0]["distributed.worker.profile.enabled"] is False
    cores = local_cores()
    mine = [[cores[i % len(cores)]] for i in range(2)]  # worker i on core i (of as many as there are)
    assert sorted(loops.values()) == sorted(mine)
    assert {tuple(affinity) for _, affinity in answers} <= {tuple(core) for core in mine}


def test_pinning_is_by_worker_name_and_declines_a_name_that_is_no_number():
    assert pin_to_core("worker-a", [0]) is None
