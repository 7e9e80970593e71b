"""The qpbench command: list, show, run; bad input gives one message and a non-zero exit."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.io import save_qp
from qpbench.results import load_results


@pytest.fixture
def suite_dir(tmp_path, default_suite):
    directory = tmp_path / "suite"
    for qp in (default_suite[0], default_suite[-1]):
        save_qp(qp, directory / f"{qp.problem_id}.npz")
    return directory


def test_list_prints_problems_and_solvers(capsys, suite_dir):
    assert main(["list", "--suite", str(suite_dir)]) == 0
    out = capsys.readouterr().out
    assert "ch4-single-obstacle-t00.000" in out and "Problems of suite" in out
    assert "osqp" in out and "proxqp" in out and "version" in out


def test_show_prints_blocks_equations_and_diagnostics(capsys, suite_dir, tmp_path):
    path = next(suite_dir.glob("ch4*.npz"))
    assert main(["show", str(path), "--save", str(tmp_path / "copy.npz")]) == 0
    out = capsys.readouterr().out
    for text in ("obstacle", "(4.11d)", "escape_velocity", "A_rank", "P_min_eigenvalue", "saved to"):
        assert text in out
    assert (tmp_path / "copy.npz").is_file()


def test_run_writes_results_summary_and_resumes(capsys, suite_dir, tmp_path):
    out_dir = tmp_path / "out"
    args = [
        "run",
        "--suite",
        str(suite_dir),
        "--solver",
        "daqp",
        "--solver",
        "osqp",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--out",
        str(out_dir),
        "--no-progress",
    ]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "success %" in printed and "median us" in printed  # the terminal's table: what matters, in 100 columns
    assert max(len(line) for line in printed.splitlines() if line.startswith("|")) <= 100
    frame = load_results(out_dir)
    assert len(frame) == 4 and set(frame["solver"]) == {"daqp", "osqp"}
    summary = (out_dir / "summary.md").read_text()
    assert "# qpbench run summary" in summary and "Solved but not certified" in summary
    assert "success_%" in summary and "sgm_time" in summary  # the full table
    assert main(args) == 0  # resumed: nothing left to do, same results
    assert len(load_results(out_dir)) == 4


def _run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "qpbench.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "args, message",
    [
        (("run", "--solver", "nope", "--suite", "default"), "unknown solver 'nope'"),
        (("run", "--suite", "no-such-suite"), "unknown suite 'no-such-suite'"),
        (("show", "missing.npz"), "missing.npz: no such file"),
        (("run", "--repeats", "0"), "expected a positive integer"),
        (("run", "--profile", "ultra"), "invalid choice: 'ultra'"),
    ],
)
def test_bad_input_gives_one_message_and_no_traceback(args, message):
    process = _run_cli(*args)
    assert process.returncode == 2
    assert message in process.stderr
    assert "Traceback" not in process.stderr


def test_malformed_problem_file_is_reported(tmp_path):
    np.savez(tmp_path / "bad.npz", P=np.eye(2), q=np.zeros(2), lb=np.ones(2), ub=np.zeros(2))
    process = _run_cli("show", str(tmp_path / "bad.npz"))
    assert process.returncode == 2 and "lb > ub" in process.stderr and "Traceback" not in process.stderr


def test_simulate_keeps_one_file_per_solver_and_python_m_qpbench_runs(tmp_path, capsys):
    import subprocess
    import sys

    for solver in ("daqp", "osqp"):
        assert (
            main(["simulate", "ch4-single-obstacle", "--duration", "0.01", "--solver", solver, "--out", str(tmp_path)])
            == 0
        )
    assert {p.name for p in tmp_path.glob("*.parquet")} == {
        "ch4-single-obstacle-daqp.parquet",
        "ch4-single-obstacle-osqp.parquet",
    }
    version = subprocess.run([sys.executable, "-m", "qpbench", "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and version.stdout.startswith("qpbench ")


def test_bench_rnn_writes_its_tables_and_the_report_shows_them(tmp_path, default_suite):
    from qpbench.io import save_qp

    suite = tmp_path / "suite"
    suite.mkdir()
    for qp in [qp for qp in default_suite if qp.metadata.chapter == 4][:2]:
        save_qp(qp, suite / f"{qp.problem_id}.npz")
    out = tmp_path / "bench"
    assert (
        main(["bench", "rnn", "--suite", str(suite), "--repeats", "1", "--duration", "0.02", "--out", str(out), "-q"])
        == 0
    )
    cold = pd.read_csv(out / "bench-cold.csv")
    assert {"daqp", "rnn-generic"} <= set(cold["solver"])
    batch = pd.read_csv(out / "bench-batch.csv")  # what the cores alone give: 1 / cores, or the slowest problem
    assert (batch["cores_bound"] >= 1 / batch["cores"]).all()
    assert (batch["cores_bound"] >= batch["slowest_share"]).all()
    loops = pd.read_csv(out / "bench-loops.csv")
    assert len(loops) > 20  # every scenario, with DAQP and with its chapter's network
    assert (loops[["rtf_daqp", "rtf_net", "outside_us_daqp", "outside_us_net"]] > 0).all().all()
    for label in ("daqp", "net"):  # the solver's calls alone are part of each loop's wall time
        assert (loops[f"solver_rtf_{label}"] > loops[f"rtf_{label}"]).all()
    goals = pd.read_csv(out / "bench-goals.csv").set_index("goal")
    assert set(goals["verdict"]) <= {"met", "not met", "not measured"}
    assert goals.filter(like="ch. 2", axis=0)["verdict"].eq("not measured").all()  # two ch. 4 problems only
    assert goals.loc["real-time factor with DAQP in the loop (x)", "verdict"] != "not measured"
    assert main(["report", str(out), "--out", str(tmp_path / "report"), "-q"]) == 0
    html = (tmp_path / "report" / "index.html").read_text(encoding="utf-8")
    assert "Cold solve to the mid profile" in html and "Speed goals judged on this run" in html
    assert "Not in these results: <code>qpbench run --out DIR" in html


def test_a_speed_goal_is_met_not_met_or_not_measured():
    from qpbench.bench.goals import judge_goals

    cold = pd.DataFrame(
        {
            "chapter": [4, 4, 4],
            "solver": ["daqp", "rnn-generic", "rnn-ch4-printed"],
            "problems": [3, 3, 3],
            "certified": [3, 3, 0],
            "ratio_to_daqp": [1.0, 1.2, np.nan],
        }
    )
    goals = judge_goals({"cold": cold}).set_index("goal")["verdict"]
    assert goals["best network / DAQP, ch. 4 cold solve (x)"] == "met"  # 1.2 <= 1.5
    assert goals["book network as printed / DAQP, ch. 4 (x)"] == "not measured"  # it certified nothing
    loops = pd.DataFrame(
        {"scenario": ["ch4-single-obstacle"], "rtf_daqp": [5.0], "rtf_net": [12.0], "outside_us_daqp": [40.0]}
    )
    goals = judge_goals({"loops": loops}).set_index("goal")["verdict"]
    assert goals["real-time factor with DAQP in the loop (x)"] == "not met"
    assert goals["real-time factor with the network in the loop (x)"] == "met"
    assert goals["tick outside the solver with DAQP (us)"] == "not met"
    loops = loops.assign(solver_rtf_daqp=[16.04])  # what bench_closed_loop measures: the solver's calls alone
    judged = judge_goals({"loops": loops}).set_index("goal")
    assert judged.loc["real-time factor with DAQP in the loop (x)", "of"] == (
        "ch4-single-obstacle (the solver's calls alone: 16.0)"
    )
    assert judged.loc["real-time factor with the network in the loop (x)", "of"] == "ch4-single-obstacle"
    batch = pd.DataFrame({"network": ["rnn-generic-anderson", "rnn-lvi-anderson"], "ratio": [0.7, 0.45]})
    judged = judge_goals({"batch": batch}).set_index("goal")
    assert judged.loc["batch / the same solves one by one, ch. 4 (x)", "verdict"] == "met"  # the best: 0.45
    assert judged.loc["batch / the same solves one by one, ch. 4 (x)", "of"] == "rnn-lvi-anderson"
    batch = batch.assign(cores=[2, 2], cores_bound=[0.5, 0.5])  # what bench_batch measures: the cores' share
    judged = judge_goals({"batch": batch}).set_index("goal")
    assert (
        judged.loc["batch / the same solves one by one, ch. 4 (x)", "of"]
        == "rnn-lvi-anderson (the 2 cores alone: 0.50)"
    )
