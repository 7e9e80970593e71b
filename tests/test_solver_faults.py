"""Fault injection: a misbehaving solver costs its own results, never the run or DAQP's rows."""

from __future__ import annotations

import faulty_solvers as faulty
import pytest

from qpbench.cli import main
from qpbench.io import save_qp
from qpbench.qp import QP
from qpbench.runner import RunConfig, run

#: Solver, what it yields on each of the three problems, and a word of the reason.
CASES = [
    (faulty.Raises, ["solver_error"] * 3, "RuntimeError: solver bug"),
    (faulty.RaisesOnThird, ["solved", "solved", "solver_error"], "third problem"),
    (faulty.ReturnsNaN, ["solved"] * 3, ""),
    (faulty.WrongShape, ["solver_error"] * 3, "field 'x' has shape"),
    (faulty.ReturnsNone, ["solver_error"] * 3, "returned NoneType"),
    (faulty.ReturnsDict, ["solver_error"] * 3, "returned dict"),
    (faulty.Mutates, ["solver_error"] * 3, "read-only"),
    (faulty.SleepsForever, ["timeout"] * 3, "worker killed"),
    (faulty.Spins, ["timeout"] * 3, "worker killed"),
    (faulty.Aborts, ["crashed"] * 3, "SIGABRT"),
    (faulty.Segfaults, ["crashed"] * 3, "SIGSEGV"),
    (faulty.CallsSysExit, ["crashed"] * 3, "sys.exit(0)"),
    (faulty.CallsOsExit, ["crashed"] * 3, "EXIT(0)"),
]
#: The failure modes an in-process run survives too (no hang, no hard crash).
IN_PROCESS = (
    "Raises",
    "RaisesOnThird",
    "ReturnsNaN",
    "WrongShape",
    "ReturnsNone",
    "ReturnsDict",
    "Mutates",
    "CallsSysExit",
)
COMPARED = ["problem", "status", "certified", "x_norm"]


@pytest.fixture(scope="module")
def fault_suite(default_suite) -> list[QP]:
    """Three feasible chapter-4 problems, ids ``fault-0`` .. ``fault-2``."""
    return faulty.fault_problems([qp for qp in default_suite if qp.metadata.scenario == "ch4-single-obstacle"])


def _run(problems, solver, tmp_path, in_process=False):
    config = RunConfig((solver.name, "daqp"), ("mid",), repeats=1, in_process=in_process, time_limit=0.5)
    frame = run(problems, config, tmp_path, progress=False, solvers={solver.name: solver}).frame()
    frame["x_norm"] = frame["objective"].round(9) if "objective" in frame else None
    return frame


@pytest.fixture(scope="module")
def clean_daqp(fault_suite, tmp_path_factory):
    frame = run(
        fault_suite,
        RunConfig(("daqp",), ("mid",), repeats=1, time_limit=0.5),
        tmp_path_factory.mktemp("clean"),
        progress=False,
    ).frame()
    frame["x_norm"] = frame["objective"].round(9)
    return frame[COMPARED].reset_index(drop=True)


@pytest.mark.parametrize("cls, statuses, reason", CASES, ids=[c[0].__name__ for c in CASES])
def test_a_faulty_solver_costs_its_own_results_only(fault_suite, clean_daqp, tmp_path, cls, statuses, reason):
    frame = _run(fault_suite, cls(), tmp_path)
    mine = frame[frame["solver"] == cls().name].sort_values("problem")
    assert list(mine["status"]) == statuses
    failed = mine[mine["status"] != "solved"]
    assert failed["reason"].str.contains(reason, regex=False).all(), list(failed["reason"])
    if cls is faulty.ReturnsNaN:
        assert not mine["certified"].any()
    daqp = frame[frame["solver"] == "daqp"][COMPARED].sort_values("problem").reset_index(drop=True)
    assert daqp.equals(clean_daqp)


@pytest.mark.parametrize("cls, statuses, reason", [c for c in CASES if c[0].__name__ in IN_PROCESS], ids=IN_PROCESS)
def test_in_process_runs_give_the_same_results_where_they_survive(fault_suite, tmp_path, cls, statuses, reason):
    mine = _run(fault_suite, cls(), tmp_path, in_process=True)
    assert list(mine[mine["solver"] == cls().name].sort_values("problem")["status"]) == statuses


def test_the_command_line_run_ends_with_its_results_after_a_segfault(fault_suite, tmp_path, capsys):
    suite = tmp_path / "suite"
    for qp in fault_suite:
        save_qp(qp, suite / qp.problem_id)
    out = tmp_path / "out"
    args = [
        "run",
        "--suite",
        str(suite),
        "--solver",
        "faulty_solvers:Segfaults",
        "--solver",
        "daqp",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--time-limit",
        "0.5",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(args) == 0
    assert (out / "results.parquet").is_file() and (out / "summary.md").is_file()
    assert "6 results for 3 problems" in capsys.readouterr().out
    assert main(args) == 0  # resumed: nothing redone, the rows are keyed by the name asked for
    assert "6 results for 3 problems" in capsys.readouterr().out


def test_a_workers_start_is_not_charged_to_its_first_solve(fault_suite, tmp_path):
    """A 4 s start against a hard limit of 3 s a solve (time limit 0.5 s): every solve is on time."""
    mine = _run(fault_suite, faulty.SlowToStart(), tmp_path)
    assert list(mine[mine["solver"] == "slowtostart"]["status"]) == ["solved"] * 3


def test_a_solvers_set_up_is_not_charged_to_its_first_solve(fault_suite, tmp_path):
    """``prepare()`` takes 4 s against a hard limit of 3 s a solve: it runs before the clocks start."""
    mine = _run(fault_suite, faulty.SlowToPrepare(), tmp_path)
    assert list(mine[mine["solver"] == "slowtoprepare"]["status"]) == ["solved"] * 3
