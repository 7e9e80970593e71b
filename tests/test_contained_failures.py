"""Survive everything (issue 23): no episode, solver, file or scheduler ends a command, runs code
from data, or loses work. Each case of the issue is a test here or beside the code it concerns."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.problems.book import get_scenario
from qpbench.problems.experiments.study import study_from_dict
from qpbench.problems.experiments.sweep import run_sweep
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.result import SolveStatus
from qpbench.tolerances import PROFILES

TESTS = Path(__file__).parent


@pytest.fixture
def faulty_on_path(monkeypatch):
    """``faulty_solvers:NAME`` importable here and in worker processes (they inherit the path)."""
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("PYTHONPATH", str(TESTS))


def run_cli(args: list[str]) -> int:
    with pytest.raises(SystemExit) as exit_info:
        raise SystemExit(main(args))
    return int(exit_info.value.code or 0)


@pytest.mark.parametrize("spec", ["sys:exit", "builtins:quit", "os:abort", "builtins:breakpoint", "os:_exit"])
def test_a_builtin_is_no_solver_and_is_refused_before_it_runs(spec, capsys):
    assert run_cli(["check", "--solver", spec, "--chapter", "1", "-q"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and f"solver '{spec}'" in error[0] and "expected a Solver subclass" in error[0]


def test_a_user_factory_that_calls_sys_exit_names_no_solver(tmp_path, monkeypatch, capsys):
    (tmp_path / "exits.py").write_text("import sys\n\ndef make():\n    sys.exit(0)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert run_cli(["check", "--solver", "exits:make", "--chapter", "1", "-q"]) == 2
    assert "make() tried to end the process (sys.exit(0))" in capsys.readouterr().err


# --- a loop that diverges is a result -------------------------------------------------------------

#: ``ch1-cardioid`` with the generic network tracking: its adaptation drives P past 1e150 at tick 742.
DIVERGES = ("ch1-cardioid", "rnn-generic", 0.8)


def test_a_diverging_loop_stops_with_its_ticks_and_the_reason():
    name, solver, duration = DIVERGES
    scenario = get_scenario(name, duration=duration)
    trajectory = simulate(scenario, loop_solver(solver, scenario), PROFILES["mid"])
    divergence = trajectory.divergence
    assert divergence is not None and 0 < divergence.tick < 800
    assert "P: has an entry of magnitude" in divergence.reason
    assert len(trajectory.t) == len(trajectory.theta) == len(trajectory.status) == divergence.tick
    assert all(len(values) == divergence.tick for values in trajectory.measures.values())
    assert divergence.t == pytest.approx(divergence.tick * scenario.dt)


def test_simulate_writes_a_diverged_loop_and_says_so(tmp_path, capsys):
    name, solver, duration = DIVERGES
    code = run_cli(["simulate", name, "--solver", solver, "--duration", str(duration), "--out", str(tmp_path), "-q"])
    assert code == 1
    out = capsys.readouterr().out
    assert "diverged at tick" in out and "(the ticks before are written)" in out
    meta = json.loads((tmp_path / f"{name}-{solver}-metrics.json").read_text())
    frame = pd.read_parquet(tmp_path / f"{name}-{solver}.parquet")
    assert meta["divergence"]["tick"] == len(frame) and meta["metrics"]["diverged_at_s"] > 0


def test_a_diverged_episode_is_a_row_and_the_next_episode_runs(tmp_path):
    name, solver, duration = DIVERGES
    study = study_from_dict(
        {"name": "diverges", "scenarios": [name], "solvers": [solver, "daqp"], "duration": duration}
    )
    frame = run_sweep(study, tmp_path, progress=False, in_process=True)
    rows = frame.set_index("solver")
    assert rows.loc[solver, "status"] == "diverged" and not rows.loc[solver, "success"]
    assert "diverged at tick" in rows.loc[solver, "reason"]
    assert rows.loc["daqp", "status"] == "done"
    assert (tmp_path / "sweeps" / "diverges.parquet").exists()


# --- faulty user solvers in closed loops ----------------------------------------------------------


@pytest.mark.parametrize("name", ["Raises", "ReturnsNone", "ReturnsDict", "StringStatus", "Mutates", "CallsSysExit"])
def test_a_faulty_solver_costs_its_ticks_not_the_loop(name):
    import faulty_solvers  # noqa: F401 - tests/ is on the path under pytest

    scenario = get_scenario("ch2-circle", duration=0.02)
    trajectory = simulate(scenario, getattr(faulty_solvers, name)(), PROFILES["mid"])
    expected = SolveStatus.CRASHED if name == "CallsSysExit" else SolveStatus.SOLVER_ERROR
    assert len(trajectory.t) == 20 and trajectory.divergence is None
    assert set(trajectory.status) == {expected}


@pytest.mark.parametrize(
    "name, status, reason",
    [
        ("CallsOsExit", "crashed", "worker died: EXIT(0)"),
        ("Segfaults", "crashed", "worker died: SIGSEGV(-11)"),
        ("SleepsForever", "timeout", "no answer within the hard limit of 3 s"),
    ],
)
def test_a_serial_sweep_isolates_a_solver_that_ends_its_process_or_hangs(
    name, status, reason, tmp_path, faulty_on_path, monkeypatch
):
    monkeypatch.setattr("qpbench.problems.experiments.sweep.loop_limit", lambda duration: 3.0)
    study = study_from_dict(
        {
            "name": "faulty",
            "scenarios": ["ch4-single-obstacle"],
            "solvers": [f"faulty_solvers:{name}", "daqp"],
            "duration": 0.02,
        }
    )
    frame = run_sweep(study, tmp_path, progress=False).set_index("solver")
    assert frame.loc[f"faulty_solvers:{name}", "status"] == status
    assert reason in frame.loc[f"faulty_solvers:{name}", "reason"]
    assert frame.loc["daqp", "status"] == "done"  # the next episode got a fresh worker


def test_simulate_reports_a_solver_that_crashes_its_worker(tmp_path, faulty_on_path, capsys):
    args = ["simulate", "ch2-circle", "--solver", "faulty_solvers:Segfaults", "--duration", "0.02"]
    assert run_cli([*args, "--out", str(tmp_path), "-q"]) == 1
    assert "crashed: worker died: SIGSEGV(-11) (nothing written)" in capsys.readouterr().out
    assert not list(tmp_path.glob("*.parquet"))


def test_claims_with_a_solver_that_raises_is_a_table_not_a_traceback(tmp_path, faulty_on_path, capsys):
    assert run_cli(["claims", "--solver", "faulty_solvers:Raises", "--claim", "ch2-settling", "-q"]) == 0
    assert "ch2-settling" in capsys.readouterr().out


def test_an_empty_scheduler_address_is_refused(tmp_path, capsys):
    args = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--scheduler", "", "--out", str(tmp_path)]
    assert run_cli([*args, "-q"]) == 2
    assert "--scheduler '': expected the scheduler's address" in capsys.readouterr().err


# --- studies: every value checked before any episode, limits --------------------------------------


def tiny_study(**fields) -> dict:
    return {"name": "tiny", "scenarios": ["ch4-single-obstacle"], "solvers": ["daqp"], "duration": 0.03, **fields}


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"random": {"eps": {"choice": [1e-3, "x"]}}}, "random.eps: mixes name and number values"),
        ({"grid": {"eps": [1e-3, [1.0]]}}, "grid.eps: mixes array and number values"),
        ({"random": {"theta0.1": {"choice": [0.1, [1.0, 2.0]]}}}, "mixes array and number values"),
        ({"duration": True}, "duration: expected seconds in (0, 3600], got True"),
        ({"random": {"count": 100_000_000, "eps": {"uniform": [1e-3, 2e-3]}}}, "100,000,000 episodes"),
        ({"grid": {"eps": [1e-3 + i * 1e-6 for i in range(1000)], "k": [1.0] * 1000}}, "1,000,000 episodes"),
    ],
)
def test_a_study_is_refused_whole_before_anything_runs(fields, message):
    from qpbench.problems.experiments.study import StudyError

    with pytest.raises(StudyError) as error:
        study_from_dict(tiny_study(**fields))
    assert message in str(error.value)


def test_every_choice_value_is_checked_not_only_the_first_draw():
    from qpbench.problems.experiments.study import StudyError

    draws = {"count": 1, "seed": 0, "theta0": {"choice": [[0.1, 0.2, 0.3, 0.4], [1.0, 2.0]]}}
    with pytest.raises(StudyError, match="parameter 'theta0': expected 4 finite numbers"):
        study_from_dict(tiny_study(random=draws))
    study_from_dict(tiny_study(random={**draws, "theta0": {"choice": [[0.1, 0.2, 0.3, 0.4]]}}))  # the draw that fits


def test_a_grid_of_names_runs_and_reports(tmp_path, capsys):
    study = study_from_dict(tiny_study(scenarios=["ch4-classk-linear"], grid={"g.kind": ["linear", "tanh5"]}))
    frame = run_sweep(study, tmp_path, progress=False, in_process=True)
    assert list(frame["param:g.kind"]) == ["linear", "tanh5"] and (frame["status"] == "done").all()
    assert run_cli(["report", str(tmp_path), "--out", str(tmp_path / "report"), "-q"]) == 0
    assert "ch4-classk-linear" in (tmp_path / "report" / "report.md").read_text()


@pytest.mark.parametrize(
    "options, message",
    [
        (["--criterion", "no_such_metric >= 1"], "ch4-single-obstacle has no metric 'no_such_metric'"),
        (["--reference", "nosuch"], "reference: unknown solver 'nosuch'"),
        (["--grid", "eps=1e-3,2e-3", "--max-episodes", "1"], "the study has 2 episodes, more than the limit of 1"),
    ],
)
def test_a_sweep_that_would_judge_or_run_nonsense_is_refused(options, message, tmp_path, capsys):
    args = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--duration", "0.03", "--in-process"]
    assert run_cli([*args, *options, "--out", str(tmp_path), "-q"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "sweeps").exists() or not list((tmp_path / "sweeps").glob("*.parquet"))


def test_repeats_past_the_limit_are_refused(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["check", "--solver", "daqp", "--repeats", "99999999999999999999999"])
    assert exit_info.value.code == 2
    assert "expected a positive integer (at most 10000), got 99999999999999999999999" in capsys.readouterr().err


def test_the_report_of_a_study_of_1e8_draws_reads_without_building_them(tmp_path):
    study = study_from_dict(tiny_study(random={"count": 2, "seed": 0, "eps": {"uniform": [1e-3, 2e-3]}}))
    run_sweep(study, tmp_path, progress=False, in_process=True)
    path = tmp_path / "sweeps" / "tiny.json"
    saved = json.loads(path.read_text())
    saved["random"]["count"] = 100_000_000
    path.write_text(json.dumps(saved))
    assert run_cli(["report", str(tmp_path), "--out", str(tmp_path / "report"), "-q"]) == 0


# --- a report of damaged artefacts names each and renders the rest --------------------------------


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory) -> Path:
    """A directory with results, a closed loop, a sweep and a claims table, all small and sound."""
    out = tmp_path_factory.mktemp("artefacts")
    run = ["run", "--suite", "default", "--chapter", "1", "--solver", "daqp", "--profile", "mid", "--repeats", "1"]
    assert main([*run, "--in-process", "--out", str(out), "-q"]) == 0
    simulate_args = ["simulate", "ch4-single-obstacle", "--duration", "0.05", "--in-process", "--out", str(out), "-q"]
    assert main(simulate_args) == 0
    run_sweep(study_from_dict(tiny_study()), out, progress=False, in_process=True)
    claims = {"claim": ["c1"], "section": ["1.1"], "quantity": ["q"], "book": [1.0], "measured": [1.0]}
    pd.DataFrame({**claims, "verdict": ["holds"], "reason": [""]}).to_csv(out / "claims.csv", index=False)
    return out


def _parquet(path: Path, change) -> None:
    frame = pd.read_parquet(path)
    change(frame).to_parquet(path, index=False)


DAMAGES = {
    "results without status": ("results.parquet", lambda f: f.drop(columns="status"), "no column ['status']"),
    "results with text times": ("results.parquet", lambda f: f.assign(wall_time="fast"), "column 'wall_time'"),
    "results with no row": ("results.parquet", lambda f: f.iloc[:0], "no rows"),
    "negative wall_time": ("results.parquet", lambda f: f.assign(wall_time=-5.0), "column 'wall_time' holds -5.0"),
    "unknown status": ("results.parquet", lambda f: f.assign(status="great"), "column 'status' holds 'great'"),
    "string chapter": ("results.parquet", lambda f: f.assign(chapter="one"), "column 'chapter' holds 'one'"),
    "sweep with no row": ("sweeps/tiny.parquet", lambda f: f.iloc[:0], "no rows"),
    "sweep with no column": ("sweeps/tiny.parquet", lambda f: pd.DataFrame(index=f.index), "not a sweep"),
    "loop at 1e308": ("ch4-single-obstacle-daqp.parquet", lambda f: f.assign(theta_1=1e308), "beyond 1e+150"),
    "claims without verdict": ("claims.csv", None, "no column ['verdict']"),
}


@pytest.mark.parametrize("case", DAMAGES, ids=list(DAMAGES))
def test_a_damaged_artefact_is_named_and_left_out_and_the_rest_renders(case, artefacts, tmp_path, capsys):
    import shutil

    work = tmp_path / "run"
    shutil.copytree(artefacts, work)
    name, change, message = DAMAGES[case]
    if name.endswith(".csv"):
        pd.read_csv(work / name).drop(columns="verdict").to_csv(work / name, index=False)
    else:
        _parquet(work / name, change)
    assert run_cli(["report", str(work), "--out", str(tmp_path / "report"), "-q"]) == 1
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("qpbench report: left out")]
    assert len(errors) == 1 and message in errors[0] and "Traceback" not in errors[0]
    markdown = (tmp_path / "report" / "report.md").read_text()
    assert "## Left out" in markdown and "Closed loops" in markdown
    if not name.startswith("results"):
        assert "daqp" in markdown.split("## Left out")[0]  # the results still summarized


@pytest.mark.parametrize("duration", ["NaN", "-5"])
def test_a_loop_whose_duration_is_nonsense_is_left_out(duration, artefacts, tmp_path, capsys):
    import shutil

    work = tmp_path / "run"
    shutil.copytree(artefacts, work)
    meta = work / "ch4-single-obstacle-daqp-metrics.json"
    meta.write_text(meta.read_text().replace('"duration": 0.05', f'"duration": {duration}'))
    assert run_cli(["report", str(work), "--out", str(tmp_path / "report"), "-q"]) == 1
    assert "ch4-single-obstacle-daqp-metrics.json: not a closed-loop run" in capsys.readouterr().err


def test_report_reads_a_journal_with_a_partial_line_and_writes_nothing(artefacts, tmp_path):
    work = tmp_path / "run"
    work.mkdir()
    rows = pd.read_parquet(artefacts / "results.parquet").to_dict("records")
    journal = work / "results.jsonl"
    journal.write_text("".join(json.dumps(row, default=str) + "\n" for row in rows) + '{"probl')  # killed mid-line
    before = journal.read_bytes()
    work.chmod(0o555)  # a reader's directory (root writes there anyway: the bytes below are the test)
    try:
        assert run_cli(["report", str(work), "--out", str(tmp_path / "report"), "-q"]) == 0
    finally:
        work.chmod(0o755)
    assert journal.read_bytes() == before


def test_a_repeated_journal_line_counts_once(tmp_path, caplog):
    from qpbench.results import Journal

    logging.getLogger("qpbench").propagate = True  # a command run earlier in this process turned it off
    row = {"problem": "p", "solver": "s", "profile": "mid", "wall_time": 1e-3}
    (tmp_path / "results.jsonl").write_text((json.dumps(row) + "\n") * 2)
    with caplog.at_level(logging.WARNING, logger="qpbench"):
        assert len(Journal(tmp_path).rows) == 1
    assert "line 2 repeats the record of p / s / mid; counted once" in caplog.text


def test_a_journal_line_with_a_time_that_is_no_number_is_refused_by_line(tmp_path):
    from qpbench.exceptions import ResultsError
    from qpbench.results import Journal

    row = {"problem": "p", "solver": "s", "profile": "mid", "wall_time": "fast"}
    (tmp_path / "results.jsonl").write_text(json.dumps(row) + "\n")
    with pytest.raises(ResultsError, match="line 1: field 'wall_time' is 'fast', expected a number >= 0 or null"):
        Journal(tmp_path)


# --- inputs refused at the door -------------------------------------------------------------------


@pytest.mark.parametrize("field", ["P", "q"])
def test_a_complex_matrix_or_vector_is_refused_not_cast(field):
    import numpy as np

    from qpbench.exceptions import ProblemError
    from qpbench.qp import QP

    arrays = {"P": np.eye(2), "q": np.zeros(2)}
    arrays[field] = arrays[field] + 1j
    with pytest.raises(ProblemError, match=f"{field}: has complex entries; expected real numbers"):
        QP(**arrays)


@pytest.mark.parametrize("problem_id", ["a\x00b", "two\nlines", "tab\there", ""])
def test_a_problem_id_with_control_characters_is_refused(problem_id):
    from qpbench.exceptions import ProblemError
    from qpbench.qp import Metadata

    with pytest.raises(ProblemError, match="metadata.problem_id"):
        Metadata(problem_id=problem_id)


def test_markdown_cells_carry_no_html_and_no_column_break():
    from qpbench.reports.document import markdown_cell

    assert markdown_cell("<script>alert(1)</script> | x") == "&lt;script&gt;alert(1)&lt;/script&gt; \\| x"


def test_export_refuses_two_ids_that_give_one_file_before_writing(tmp_path, small_qp):
    from qpbench.exceptions import QPBenchError
    from qpbench.export import export_suite

    problems = [small_qp.with_metadata(problem_id="dup id"), small_qp.with_metadata(problem_id="dup_id")]
    with pytest.raises(QPBenchError, match="'dup id' and 'dup_id' give one file name, dup_id"):
        export_suite(problems, "npz", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_study_nested_5000_deep_is_one_error(tmp_path):
    from qpbench.problems.experiments.study import StudyError, load_study

    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(StudyError, match="nested too deeply"):
        load_study(path)


def test_show_save_to_an_unwritable_place_is_one_error(capsys):
    assert run_cli(["show", "ch1-random-00", "--save", "/proc/qpbench.npz"]) == 2
    assert "--save /proc/qpbench.npz: cannot write there" in capsys.readouterr().err


def test_a_solvers_own_wall_time_is_kept_beside_and_not_believed(small_qp):
    import time

    from qpbench.execution import REPORTED_KEY, time_solve
    from qpbench.solvers import QpsolversSolver

    class Boasts(QpsolversSolver):
        def solve(self, qp, profile):
            result = super().solve(qp, profile)
            time.sleep(0.05)
            result.wall_time = 1e-6
            return result

    result, times = time_solve(Boasts("daqp"), small_qp, PROFILES["mid"], repeats=2)
    assert min(times) >= 0.05 and result.wall_time >= 0.05
    assert result.extras[REPORTED_KEY] == 1e-6


# --- Dask: a killed worker is retried, a lost scheduler leaves the work undone --------------------


def dies_unless(marker: str, always: bool = False) -> int:
    """A task that ends its worker the first time (no marker yet), and answers 42 after (or always ends it)."""
    import os

    path = Path(marker)
    if always:
        os._exit(3)
    if not path.exists():
        path.write_text("died once")
        os._exit(3)
    return 42


def test_a_task_whose_worker_died_once_runs_again_and_one_that_always_kills_it_is_crashed(tmp_path):
    from qpbench.distributed import DaskExecutor

    executor = DaskExecutor(workers=1)
    try:
        outcomes = list(
            executor.map(dies_unless, [("once", (str(tmp_path / "marker"),), 60.0), ("always", ("", True), 60.0)])
        )
    finally:
        executor.close()
    assert outcomes[0][1:3] == (42, SolveStatus.SOLVED)
    assert outcomes[1][2] is SolveStatus.CRASHED and "worker died on each of 2 tries" in outcomes[1][3]


def test_a_sweep_whose_scheduler_is_killed_records_no_row_for_what_did_not_run(tmp_path):
    import os
    import signal
    import subprocess
    import time

    bin_dir = Path(sys.executable).parent
    scheduler_file = tmp_path / "scheduler.json"
    environment = {**os.environ, "PYTHONPATH": str(TESTS)}
    scheduler = subprocess.Popen(
        [bin_dir / "dask", "scheduler", "--port", "0", "--dashboard-address", ":0", "--scheduler-file", scheduler_file],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    worker = None
    try:
        for _ in range(300):
            if scheduler_file.exists() and scheduler_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        worker = subprocess.Popen(
            [bin_dir / "dask", "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=environment, start_new_session=True,
        )  # fmt: skip
        out = tmp_path / "out"
        args = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--duration", "0.3", "--count", "16"]
        args += ["--random", "eps=uniform:1e-3,2e-3", "--name", "lost", "--scheduler", address, "--out", str(out), "-q"]
        sweep = subprocess.Popen(
            [bin_dir / "qpbench", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        journal = out / "sweeps" / "lost.jsonl"
        for _ in range(1200):  # the first rows, then the scheduler goes
            if journal.exists() and journal.read_text().count("\n") >= 2:
                break
            time.sleep(0.05)
        os.killpg(scheduler.pid, signal.SIGKILL)
        _, stderr = sweep.communicate(timeout=120)
    finally:
        for process in (worker, scheduler):
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
    rows = [json.loads(line) for line in journal.read_text().splitlines()]
    assert sweep.returncode != 0 and "the Dask scheduler was lost" in stderr, (stderr, rows)
    assert 2 <= len(rows) < 16 and {row["status"] for row in rows} == {"done"}, [r.get("reason") for r in rows]


def _children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.add(int(stat.parent.name))
    return found


def _command_line(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_the_workers_of_a_run_killed_with_sigkill_die_with_it(tmp_path):
    import os
    import signal
    import subprocess
    import time

    command = [Path(sys.executable).parent / "qpbench", "run", "--suite", "default", "--chapter", "1"]
    command += [
        "--solver",
        "faulty_solvers:SleepsForever",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--out",
        tmp_path,
        "-q",
    ]
    run = subprocess.Popen(command, env={**os.environ, "PYTHONPATH": str(TESTS)}, stderr=subprocess.DEVNULL)
    try:
        children: set[int] = set()
        for _ in range(1200):  # the loky worker and the queues' manager, started once the suite is built
            children = {pid for pid in _children(run.pid) if b"loky" in _command_line(pid)}
            if len(children) >= 2:
                break
            time.sleep(0.1)
        assert len(children) >= 2
        time.sleep(2.0)  # the worker is in its solve
        run.send_signal(signal.SIGKILL)
        run.wait()
        for _ in range(100):
            if not any(_alive(pid) for pid in children):
                break
            time.sleep(0.1)
        assert not [pid for pid in children if _alive(pid)]
    finally:
        if run.poll() is None:
            run.kill()


def test_a_claim_whose_loop_diverged_is_not_reproduced_and_says_why():
    from dataclasses import replace

    from qpbench.problems.experiments.claims import CLAIMS, evaluate_claims
    from qpbench.rnn import TrackingRNN

    name, solver, duration = DIVERGES
    scenario = get_scenario(name, duration=duration)
    runs = {name: (simulate(scenario, loop_solver(solver, scenario), PROFILES["mid"]), scenario)}
    lenient = replace(  # a claim that would hold on the ticks before the divergence
        next(c for c in CLAIMS if c.key == "ch1-error"),
        scenarios=(name,),
        measure=lambda runs: 0.0,
        holds=lambda v: True,
    )
    (row,) = evaluate_claims(lambda s: TrackingRNN(solver, s.eps), (lenient,), runs)
    assert row["verdict"] == "not reproduced" and f"{name} diverged at tick" in row["reason"], row


@pytest.mark.parametrize(
    "options, message",
    [
        (["--reference", "nosuch"], "unknown solver 'nosuch'"),
        (["--solver", "sys:exit"], "solver 'sys:exit': 'exit' is a builtin"),
        (["--duration", "1e-9"], "control periods"),  # refused here, before the worker starts
    ],
)
def test_simulate_refuses_bad_input_before_any_loop(options, message, tmp_path, capsys):
    assert run_cli(["simulate", "ch4-single-obstacle", *options, "--out", str(tmp_path), "-q"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and message in error[0]
    assert not list(tmp_path.glob("*.parquet"))


def test_max_episodes_takes_a_positive_integer(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--max-episodes", "abc"])
    assert exit_info.value.code == 2
    assert "argument --max-episodes: expected a positive integer, got 'abc'" in capsys.readouterr().err
