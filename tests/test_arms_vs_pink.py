"""Chapter 4's loop on the URDF arms (UR5, Panda) and its timing against Pink's on the same arm."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from qpbench.bench import pink as pink_bench
from qpbench.bench.goals import judge_goals
from qpbench.cli import main
from qpbench.problems.book import get_scenario
from qpbench.problems.ch4.arms import D
from qpbench.problems.loop.metrics import compute_metrics
from qpbench.problems.loop.simulation import simulate
from qpbench.solvers import get_solver
from qpbench.tolerances import CHECKS, PROFILES


@pytest.mark.parametrize("name", ["ch4-ur5-circle", "ch4-panda-circle"])
def test_an_arm_tracks_its_circle_past_the_obstacles_within_its_limits(name):
    scenario = get_scenario(name, duration=0.4)
    trajectory = simulate(scenario, get_solver("daqp"), PROFILES["mid"])
    metrics = compute_metrics(trajectory, scenario, steady_after=0.2)
    assert trajectory.failures == 0 and trajectory.divergence is None
    assert metrics["steady_tracking_error_max"] < CHECKS["ch4_steady_tracking_error"]
    assert metrics["min_obstacle_distance"] >= D - CHECKS["ch4_distance_dip"]
    assert metrics["theta_limit_violation"] == 0 and metrics["dtheta_limit_violation"] == 0
    assert len(scenario.obstacles) == 10 and scenario.robot.name == name.split("-")[1]


def test_the_arm_scenarios_are_listed_and_the_same_every_time(capsys):
    assert main(["list", "scenarios"]) == 0
    listed = capsys.readouterr().out
    assert "ch4-ur5-circle" in listed and "ch4-panda-circle" in listed and "ch6-fixed-point" in listed
    assert main(["list", "problems", "--chapter", "6"]) == 0
    assert "(12)" in capsys.readouterr().out  # the README's `qpbench list problems --chapter 4` works
    first, again = get_scenario("ch4-ur5-circle"), get_scenario("ch4-ur5-circle")
    assert all(np.array_equal(a.position, b.position) for a, b in zip(first.obstacles, again.obstacles))


def test_bench_loop_times_both_loops_against_pink_in_one_run(tmp_path):
    out = tmp_path / "bench"
    assert main(["bench", "loop", "--duration", "0.05", "--out", str(out), "-q"]) == 0
    arms = pd.read_csv(out / "bench-arms.csv")
    assert list(arms["scenario"]) == ["ch4-ur5-circle", "ch4-panda-circle"]
    assert (arms[["us_daqp", "us_net", "us_pink"]] > 0).all().all()
    assert np.allclose(arms["daqp_to_pink"], arms["us_daqp"] / arms["us_pink"])
    assert (arms["obstacle_rows"] == [11 * 10, 13 * 10]).all()  # every key point against every point
    assert (arms[["error_daqp", "error_pink"]] < 1e-3).all().all()  # both loops track the circle
    goals = pd.read_csv(out / "bench-goals.csv").set_index("goal")
    assert len(goals) == 2 and set(goals["verdict"]) <= {"met", "not met"}  # only the goals of its table


def test_without_pink_the_table_says_so_and_its_goals_are_not_measured(monkeypatch):
    monkeypatch.setattr(pink_bench, "pink_version", lambda: None)
    arms = pink_bench.bench_pink(duration=0.02)
    assert arms["pink"].str.startswith("not installed (pip install qpbench[bench])").all()
    assert arms["daqp_to_pink"].isna().all() and (arms["us_daqp"] > 0).all()
    assert set(judge_goals({"arms": arms})["verdict"]) == {"not measured"}


def test_the_goals_on_pink_judge_the_worst_arm_and_chapter_6_needs_every_problem():
    arms = pd.DataFrame({"scenario": ["a", "b"], "daqp_to_pink": [0.4, 0.6], "net_to_pink": [0.3, 0.45]})
    judged = judge_goals({"arms": arms}).set_index("goal")
    assert judged.loc["arm tick with DAQP / Pink's on the same arm (x)", "verdict"] == "not met"
    assert judged.loc["arm tick with DAQP / Pink's on the same arm (x)", "of"] == "b"
    assert judged.loc["arm tick with the network / Pink's on the same arm (x)", "verdict"] == "met"
    cold = pd.DataFrame(
        {
            "chapter": [6, 6, 6],
            "solver": ["daqp", "rnn-generic-equilibrated", "rnn-generic-anderson"],
            "problems": [11, 11, 11],
            "certified": [11, 11, 3],
            "ratio_to_daqp": [1.0, 1.8, 0.5],  # the fast one certifies 3 of 11: it does not count
        }
    )
    judged = judge_goals({"cold": cold}).set_index("goal")
    assert judged.loc["ch. 6 network certifying all / DAQP (x)", "verdict"] == "met"  # 1.8 <= 2
    assert judged.loc["fastest network certifying all of ch. 6 / DAQP (x)", "verdict"] == "not met"
    assert judged.loc["feasible ch. 6 problems one network certifies (share)", "measured"] == 1.0
    assert judged.loc["fastest network certifying all of ch. 4 / DAQP (x)", "verdict"] == "not measured"
