"""Studies and sweeps: parsing with one-line errors, episodes serially and on a real 2-worker Dask
LocalCluster (same metrics), resume, failures as rows, the shipped studies on tiny grids, the
report's section."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.environment import cpu_model
from qpbench.exceptions import ResultsError
from qpbench.problems.experiments.study import Criterion, StudyError, load_study, scenario_at, study_from_dict
from qpbench.problems.experiments.sweep import SWEEPS, holds_up_to, run_sweep, summarize_sweep

STUDIES = sorted((Path(__file__).parents[1] / "studies").glob("*.toml"))
#: Metrics that depend on the trajectory only (not on the wall clock).
TRAJECTORY_METRICS = ["min_obstacle_distance", "steady_tracking_error_max", "failed_ticks", "peak_speed"]


def tiny(**fields) -> dict:
    """A two-episode chapter-4 study of 50 ticks."""
    return {
        "name": "tiny",
        "scenarios": ["ch4-single-obstacle"],
        "solvers": ["daqp"],
        "duration": 0.05,
        "criteria": ["min_obstacle_distance >= 0.099"],
        "grid": {"eps": [1e-3, 2e-3]},
        **fields,
    }


def test_a_study_has_every_grid_point_with_the_same_random_draws():
    study = study_from_dict(
        tiny(
            solvers=["daqp", "network"],
            random={"count": 3, "seed": 7, "obstacles.0.position.0": {"uniform": [-0.2, 0.0]}},
        )
    )
    episodes = study.episodes()
    assert len(episodes) == 2 * 2 * 3 and len({e.key for e in episodes}) == 12
    draws = [e.params["obstacles.0.position.0"] for e in episodes[:6]]
    assert draws[:3] == draws[3:] and len(set(draws)) == 3 and all(-0.2 <= x <= 0.0 for x in draws)
    assert study.points() == study_from_dict(study.as_dict()).points()  # the study round-trips
    scenario = scenario_at("ch4-single-obstacle", episodes[0].params)
    assert scenario.obstacles[0].position[0] == draws[0] and scenario.eps == 1e-3


def test_a_parameter_reaches_fields_tuples_and_arrays():
    scenario = scenario_at("ch4-single-obstacle", {"g.gain": 50.0, "theta0.2": 0.5, "obstacles.0.position": [0.0, 0.3]})
    assert scenario.g.gain == 50.0 and scenario.theta0[2] == 0.5 and list(scenario.obstacles[0].position) == [0.0, 0.3]
    assert scenario_at("ch4-single-obstacle", {}).theta0[2] != 0.5  # the defaults are untouched


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"grids": {}}, "unknown field(s) ['grids']"),
        ({"scenarios": ["ch9"]}, "scenarios: unknown ['ch9']"),
        ({"solvers": []}, "solvers: expected a non-empty list of names"),
        ({"grid": {"epsilon": [1.0]}}, "parameter 'epsilon': Ch4SingleObstacle has no field 'epsilon'"),
        ({"grid": {"theta0.9": [1.0]}}, "parameter 'theta0.9': '9' is not an index below 4"),
        ({"grid": {"eps": ["fast"]}}, "parameter 'eps': expected a finite number, got 'fast'"),
        ({"grid": {"eps": []}}, "grid.eps: expected a non-empty list of values"),
        ({"grid": {"obstacles.0.position": [[1.0]]}}, "parameter 'obstacles.0.position': expected 2 finite numbers"),
        ({"grid": {"g": [1.0]}}, "a ClassK cannot be set from 1.0; set one of its numbers"),
        ({"random": {"eps": {"gauss": [0, 1]}}}, "random.eps: expected one of {uniform = [...]"),
        ({"random": {"eps": {"uniform": [1, 0]}}}, "random.eps: uniform needs low < high"),
        ({"random": {"count": 0, "eps": {"uniform": [0, 1]}}}, "random.count: expected an integer >= 1"),
        ({"criteria": ["distance is large"]}, "is not [SCENARIO:] METRIC OP NUMBER"),
        ({"criteria": ["ch5-wall: min_obstacle_distance >= 0"]}, "names 'ch5-wall', not one of"),
        ({"claims": ["ch5-distance"]}, "'ch5-distance' is measured on ['ch5-wall']"),
        ({"duration": -1}, "duration: expected seconds in (0, 3600]"),
        ({"name": "a b"}, "name: expected letters, digits"),
    ],
    ids=lambda value: value if isinstance(value, str) else "-".join(value),
)
def test_a_bad_study_names_what_is_wrong(fields, message):
    with pytest.raises(StudyError) as caught:
        study_from_dict(tiny(**fields))
    assert message in str(caught.value)


def test_a_criterion_is_judged_on_its_scenario_and_a_missing_metric_fails():
    criterion = Criterion.parse("ch4-single-obstacle: min_obstacle_distance >= 0.099")
    assert criterion.scenario == "ch4-single-obstacle" and criterion.value == 0.099
    assert criterion.holds({"min_obstacle_distance": 0.1}) and not criterion.holds({"min_obstacle_distance": 0.09})
    assert not criterion.holds({})


def test_a_sweep_writes_its_rows_resumes_and_refuses_another_study_under_its_name(tmp_path):
    study = study_from_dict(tiny())
    frame = run_sweep(study, tmp_path, progress=False, in_process=True)
    assert list(frame["status"]) == ["done", "done"] and list(frame["param:eps"]) == [1e-3, 2e-3]
    assert frame["success"].all() and (frame["ticks"] == 50).all() and (frame["real_time_factor"] > 0).all()
    assert frame["criterion:min_obstacle_distance >= 0.099"].all()
    journal = tmp_path / SWEEPS / "tiny.jsonl"
    lines = journal.read_text().count("\n")
    again = run_sweep(study, tmp_path, progress=False, in_process=True)  # nothing is run again
    assert journal.read_text().count("\n") == lines and again["wall_time_s"].equals(frame["wall_time_s"])
    assert pd.read_parquet(tmp_path / SWEEPS / "tiny.parquet")["episode"].tolist() == frame["episode"].tolist()
    with pytest.raises(ResultsError, match="differs in fingerprint"):
        run_sweep(study_from_dict(tiny(duration=0.06)), tmp_path, progress=False, in_process=True)


def test_an_episode_that_raises_is_an_error_row_and_the_sweep_goes_on(tmp_path):
    frame = run_sweep(study_from_dict(tiny(grid={"dt": [0.0, 1e-3]})), tmp_path, progress=False, in_process=True)
    assert list(frame["status"]) == ["error", "done"]
    assert frame["reason"].iloc[0].startswith("ZeroDivisionError") and pd.isna(frame["success"].iloc[0])
    summary = summarize_sweep(study_from_dict(tiny(grid={"dt": [0.0, 1e-3]})), frame)
    assert summary.loc[0, "finished"] == 1 and summary.loc[0, "successes"] == 1


def test_a_process_warms_up_once_per_scenario_and_solver_before_it_times_an_episode(tmp_path, monkeypatch):
    from qpbench.problems.experiments import sweep

    sweep.warm_up.cache_clear()
    ticks, simulate = [], sweep.simulate

    def counted(scenario, *args, **kwargs):
        ticks.append(round(scenario.duration / scenario.dt))
        return simulate(scenario, *args, **kwargs)

    monkeypatch.setattr(sweep, "simulate", counted)
    run_sweep(study_from_dict(tiny()), tmp_path / "a", progress=False, in_process=True)
    run_sweep(study_from_dict(tiny(name="again")), tmp_path / "b", progress=False, in_process=True)
    assert ticks == [sweep.WARM_UP_TICKS, 50, 50, 50, 50]
    assert sweep.warm_up("ch4-single-obstacle", "no-such-solver", "mid") is None  # the episode says what is wrong


@pytest.mark.parametrize("batch", [1, 2], ids=["alone", "batched"])
def test_a_sweep_on_a_two_worker_cluster_gives_the_serial_metrics(tmp_path, batch):
    """With ``batch = 2`` a task is two episodes advanced together (one that leaves the batch, alone)."""
    study = study_from_dict(
        tiny(solvers=["daqp", "network"], random={"count": 2, "obstacles.0.position.1": {"uniform": [0.15, 0.25]}})
    )
    serial = run_sweep(study, tmp_path / "serial", progress=False)
    cluster = run_sweep(study, tmp_path / "dask", workers=2, progress=False, batch=batch)
    assert list(cluster["episode"]) == list(serial["episode"]) and (cluster["status"] == "done").all()
    assert cluster[TRAJECTORY_METRICS].equals(serial[TRAJECTORY_METRICS])
    assert cluster["host"].notna().all() and (cluster["cpu"] == cpu_model()).all()
    network = cluster["solver"] == "network"  # DAQP fails ticks here: those episodes leave their batch
    assert (cluster.loc[network, "batch"] == batch).all() and (cluster["batch"] <= batch).all()


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_each_shipped_study_runs_on_a_tiny_grid(path, tmp_path):
    study = load_study(path)
    data = study.as_dict()
    data["grid"] = {key: values[:2] for key, values in data["grid"].items()}
    if data["random"]:
        data["random"]["count"] = 2
    data["scenarios"], data["duration"] = data["scenarios"][:2], 0.05
    data["claims"] = [
        key for key in data["claims"] if key.split("-")[0] in {s.split("-")[0] for s in data["scenarios"]}
    ]
    data["criteria"] = [c for c in data["criteria"] if c.split(":")[0] in data["scenarios"] or ":" not in c]
    small = study_from_dict(data)
    frame = run_sweep(small, tmp_path, progress=False, in_process=True)
    assert len(frame) == len(small.episodes()) and (frame["status"] == "done").all(), frame["reason"].tolist()
    summary = summarize_sweep(small, frame)
    assert summary["episodes"].sum() == len(frame) and summary["success_fraction"].between(0, 1).all()


def test_holds_up_to_is_the_largest_value_with_every_smaller_one_passing():
    group = pd.DataFrame(
        {"param:eps": [1, 1, 2, 2, 3, 4], "status": ["done"] * 6, "success": [True, True, True, True, False, True]}
    )
    assert holds_up_to(group, "param:eps") == 2.0
    assert pd.isna(holds_up_to(group.assign(success=False), "param:eps"))


def test_the_sweep_command_runs_flags_and_the_report_shows_the_study(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--grid", "eps=1e-3,2e-3"]
    argv += ["--duration", "0.05", "--criterion", "min_obstacle_distance >= 0.099", "--workers", "0", "-q"]
    assert main([*argv, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "study sweep: 2 episodes (0 did not finish)" in printed and "ch4-single-obstacle" in printed
    study = json.loads((out / SWEEPS / "sweep.json").read_text())
    assert study["grid"] == {"eps": [0.001, 0.002]}
    assert main(["report", str(out), "--out", str(tmp_path / "report"), "-q"]) == 0
    markdown = (tmp_path / "report" / "report.md").read_text()
    assert "## Studies" in markdown and "`sweep`: a study. 2 episodes" in markdown
    assert (tmp_path / "report" / "figures" / "study-sweep.png").stat().st_size > 5000


@pytest.mark.parametrize(
    "fields",
    [
        {"grid": {"eps": [1e-3, 2e-3], "k": [4.0, 8.0]}},  # two parameters: heatmaps
        {"grid": {}, "random": {"count": 3, "obstacles.0.position.0": {"uniform": [-0.2, -0.105]}}},  # success rates
    ],
    ids=["heatmap", "random"],
)
def test_the_report_draws_two_parameter_and_random_studies(tmp_path, fields):
    run_sweep(study_from_dict(tiny(**fields)), tmp_path, progress=False, in_process=True)
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "report"), "-q"]) == 0
    assert (tmp_path / "report" / "figures" / "study-tiny.png").stat().st_size > 5000
    assert "success % [95% CI]" in (tmp_path / "report" / "report.md").read_text()


@pytest.mark.parametrize(
    "options, message",
    [
        (["--grid", "eps"], "--grid 'eps': expected PATH=VALUES"),
        (["--grid", "eps=fast"], "--grid 'eps=fast': could not convert string to float"),
        (["--random", "eps=gauss:0,1"], "random.eps: expected one of"),
        (["--random", "eps=0,1"], "--random 'eps=0,1': expected KIND:A,B"),
        (["--solver", "nope"], "nope"),
        (["--workers", "4096"], "cores, and a time is honest only"),
        (["--workers", "1", "--scheduler", "tcp://127.0.0.1:9"], "--workers and --scheduler exclude each other"),
    ],
    ids=["grid-no-values", "grid-not-numbers", "unknown-distribution", "no-kind", "unknown-solver", "cores", "two"],
)
def test_bad_sweep_flags_are_one_error_line_and_nothing_is_written(tmp_path, capsys, options, message):
    base = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "daqp", "--duration", "0.05", "-q"]
    assert main([*base, *options, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not list(tmp_path.glob(f"{SWEEPS}/*.parquet"))


@pytest.mark.parametrize(
    "text, message",
    [
        ("scenarios = [", "not a TOML study file"),
        (
            'scenarios = ["ch4-single-obstacle"]\nsolvers = ["daqp"]\n[grid]\nk = "fast"\n',
            "grid.k: expected a non-empty list",
        ),
    ],
    ids=["not-toml", "bad-grid"],
)
def test_a_bad_study_file_is_one_error_line(tmp_path, capsys, text, message):
    path = tmp_path / "study.toml"
    path.write_text(text)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: " in err and message in err and err.count("\n") == 1
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "out"), "-q"]) == 2
    assert "cannot read the study" in capsys.readouterr().err


def test_bench_sweep_measures_one_and_two_workers_in_one_run(tmp_path, capsys):
    assert main(["bench", "sweep", "--episodes", "4", "--duration", "0.05", "--out", str(tmp_path), "-q"]) == 0
    printed = capsys.readouterr().out
    assert "2 workers / 1 worker:" in printed and "Dask per task:" in printed and "At 100 workers:" in printed
    assert "4 episodes in one batch / one by one: the book's network" in printed
    table = pd.read_csv(tmp_path / "bench-sweep.csv")
    assert list(table["workers"].iloc[:3]) == [0, 1, 2] and list(table["episodes"].iloc[:3]) == [4, 4, 4]
    assert (table["episodes_per_s"].iloc[:3] > 0).all()
    figures = table.iloc[0]
    assert 0 <= figures["serial_fraction"] <= 1 and figures["speedup_2_over_1"] > 0
    assert figures["task_round_trip_ms"] > 0 and figures["scheduler_cpu_per_task_ms"] > 0
    assert list(table["batch"].iloc[3:5]) == [1, 4] and figures["batched_over_alone"] > 0
    assert figures["daqp_batched_over_alone"] > 0


@pytest.mark.parametrize("damage", ["parquet", "study"], ids=["bad-parquet", "no-study-file"])
def test_a_damaged_sweep_is_one_error_line_in_the_report(tmp_path, capsys, damage):
    run_sweep(study_from_dict(tiny()), tmp_path, progress=False, in_process=True)
    if damage == "parquet":
        (tmp_path / SWEEPS / "tiny.parquet").write_text("not parquet")
    else:
        (tmp_path / SWEEPS / "tiny.json").unlink()
    # Left out and named in one line; the rest of the report renders (exit 1: something was left out).
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "report"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "tiny.parquet: not a readable sweep" in err and err.count("\n") == 1
