"""Batched closed loops (issue 12): episodes of one scenario and network advanced together give
each episode the trajectory of its own loop (:func:`simulate`), bit for bit; what a batch cannot
run, it leaves to :func:`simulate`; a sweep's rows are the same with and without ``--batch``."""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
import pytest

from qpbench.cli import main
from qpbench.exceptions import ProblemError, QPBenchError
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import PointObstacle
from qpbench.problems.blocks.paths import CirclePath
from qpbench.problems.book import get_scenario
from qpbench.problems.experiments.study import study_from_dict
from qpbench.problems.experiments.sweep import run_sweep, summarize_sweep, summary_view
from qpbench.problems.loop.batch import simulate_batch
from qpbench.problems.loop.simulation import MIN_LOOP_LIMIT, loop_solver, simulate
from qpbench.problems.robots.chain import chain
from qpbench.problems.suites.scaling import loop_scenario
from qpbench.result import SolveStatus
from qpbench.rnn import TrackingRNN
from qpbench.tolerances import PROFILES

MID = PROFILES["mid"]
#: Row columns that depend on the wall clock or on how the episode ran.
TIMING = {"wall_time_s", "real_time_factor", "host", "batch"}


def draws(count: int, seed: int, duration: float = 0.5) -> list:
    """Chapter 4 at random obstacle positions and starts (the Monte Carlo study's distributions)."""
    rng = np.random.default_rng(seed)
    return [
        get_scenario(
            "ch4-single-obstacle",
            duration=duration,
            obstacles=(PointObstacle(np.array([rng.uniform(-0.2, -0.105), rng.uniform(0.05, 0.35)])),),
            theta0=np.array([np.pi / 2, -np.pi / 3, -np.pi / 4, 0.0]) + rng.normal(0.0, 0.02, 4),
        )
        for _ in range(count)
    ]


def mixed() -> list:
    """One batch whose episodes differ in network eps, class-K function, path and moving obstacles."""
    circle = CirclePath(np.array([0.4, 0.4]), 0.1, 1.0, np.eye(2))
    moving = (PointObstacle(np.array([-0.1, 0.2]), np.array([0.02, -0.01])), PointObstacle(np.array([0.3, 0.5])))
    still = (PointObstacle(np.array([-0.1, 0.25])), PointObstacle(np.array([0.3, 0.55])))
    return [
        get_scenario("ch4-single-obstacle", duration=0.4, obstacles=moving, g=ClassK("sigmoid", 200.0)),
        get_scenario("ch4-single-obstacle", duration=0.4, obstacles=still, eps=2e-3, g=ClassK("tanh5", 200.0)),
        get_scenario("ch4-single-obstacle", duration=0.4, obstacles=moving, eps=5e-4, path=circle),
        get_scenario("ch4-single-obstacle", duration=0.4, obstacles=still, g=ClassK("quadratic", 200.0)),
    ]


def spatial_chains() -> list:
    """A 7-link spatial chain with 12 obstacle points, two draws of the obstacles."""
    robot, theta0 = chain(7, spatial=True), np.linspace(0.3, -0.3, 7)
    limits = JointLimits.symmetric(7, 3.0, 1.0)
    return [loop_scenario("chain-7", robot, theta0, limits, 12, None, np.random.default_rng(s)) for s in (4, 5)]


def network(name: str, method: str = "euler", max_steps: int = 10_000):
    """Episode ``e``'s network ``name`` on its scenario's eps."""
    return lambda scenario, e: TrackingRNN(name, scenario.eps, method, max_steps)


def solvers(*names: str):
    """Episode ``e``'s loop solver: ``names`` in turn."""
    return lambda scenario, e: loop_solver(names[e % len(names)], scenario)


def each(solver, scenarios: list) -> list:
    return [solver(scenario, e) for e, scenario in enumerate(scenarios)]


def assert_same(batched, alone) -> None:
    assert np.array_equal(batched.t, alone.t)
    assert np.array_equal(batched.theta, alone.theta) and np.array_equal(batched.u, alone.u)
    assert batched.status == alone.status and batched.harvested == alone.harvested == []
    assert list(batched.measures) == list(alone.measures)
    for key, values in alone.measures.items():
        assert np.array_equal(batched.measures[key], values), key


@pytest.mark.parametrize(
    "make, solver",
    [
        (lambda: [*draws(5, 0), get_scenario("ch4-single-obstacle", duration=0.5)], network("rnn-ch4-printed")),
        (mixed, network("rnn-ch4-printed")),
        (mixed, network("rnn-generic", "rk4")),
        (lambda: [*draws(2, 4), get_scenario("ch4-single-obstacle", duration=0.5)], network("rnn-lvi")),  # LAPACK
        (lambda: [replace(s, duration=0.1) for s in spatial_chains()], network("rnn-generic")),
        (lambda: [*draws(3, 5), get_scenario("ch4-single-obstacle", duration=0.5)], solvers("daqp")),
        (lambda: [*draws(2, 7), get_scenario("ch4-single-obstacle", duration=0.5)], solvers("osqp")),
        (
            lambda: [*draws(2, 6), get_scenario("ch4-single-obstacle", duration=0.5)],
            solvers("rnn-ch4-printed", "rnn-lvi"),
        ),
    ],
    ids=[
        "random-draws",
        "mixed-eps-class-k-paths",
        "rk4-generic",
        "lvi",
        "spatial-chain",
        "daqp",
        "osqp",
        "two-networks",
    ],
)
def test_a_batch_gives_each_episode_its_own_loops_trajectory_bit_for_bit(make, solver):
    scenarios = make()
    trajectories, seconds = simulate_batch(scenarios, each(solver, scenarios), MID)
    assert seconds > 0 and all(trajectory is not None for trajectory in trajectories)
    for e, (scenario, batched) in enumerate(zip(scenarios, trajectories)):
        assert_same(batched, simulate(scenario, solver(scenario, e), MID))
    closest = min(trajectory.measures["min_distance"].min() for trajectory in trajectories)
    assert closest < scenarios[0].d + 1e-6 or scenarios[0].robot.n == 7  # an obstacle row was active


def test_an_episode_that_diverges_leaves_the_batch_and_the_others_go_on():
    """eps = 10 us over a 1 ms tick in at most 5 steps: that network diverges (its loop reports the
    ticks and falls back); the other two stay in the batch."""
    scenarios = draws(3, 1, duration=0.2)
    scenarios[1] = get_scenario("ch4-single-obstacle", duration=0.2, eps=1e-5)
    solver = network("rnn-ch4-printed", max_steps=5)
    trajectories, _ = simulate_batch(scenarios, each(solver, scenarios), MID)
    assert trajectories[1] is None
    alone = simulate(scenarios[1], solver(scenarios[1], 1), MID)
    assert "diverged" in {status.value for status in alone.status}
    for e in (0, 2):
        assert_same(trajectories[e], simulate(scenarios[e], solver(scenarios[e], e), MID))


def test_an_episode_whose_solver_finds_no_solution_leaves_the_batch():
    """ch4-two-obstacles starts inside d: DAQP finds no solution on its first tick (its loop falls
    back, every tick); the other episode, the book's obstacle and one far away, stays."""
    far = (PointObstacle(np.array([-0.1, 0.2])), PointObstacle(np.array([1.0, -0.5])))
    scenarios = [
        get_scenario("ch4-two-obstacles", duration=0.4),
        get_scenario("ch4-single-obstacle", duration=0.4, obstacles=far),
    ]
    trajectories, _ = simulate_batch(scenarios, [loop_solver("daqp", s) for s in scenarios], MID)
    assert trajectories[0] is None and simulate(scenarios[0], loop_solver("daqp", scenarios[0]), MID).failures > 0
    assert_same(trajectories[1], simulate(scenarios[1], loop_solver("daqp", scenarios[1]), MID))


def test_an_episode_whose_first_qp_does_not_build_leaves_the_batch():
    scenarios = draws(3, 2, duration=0.05)

    def raises(*args, **kwargs):
        raise ProblemError("G", "a NaN")

    scenarios[2].build_qp = raises
    trajectories, _ = simulate_batch(scenarios, [loop_solver("rnn-ch4-printed", s) for s in scenarios], MID)
    assert trajectories[2] is None and trajectories[0] is not None and trajectories[1] is not None


@pytest.mark.parametrize(
    "scenarios, solvers",
    [
        (draws(2, 3, 0.05), ["daqp", "rnn-lvi-equilibrated"]),  # a network without an array path
        (draws(2, 3, 0.05), ["daqp", "jmpi"]),  # a solver without one
        ([*draws(1, 3, 0.05), *draws(1, 3, 0.06)], ["rnn-ch4-printed"] * 2),  # two durations
        ([get_scenario("ch5-wall", duration=0.05)] * 2, ["rnn-ch5-corrected"] * 2),  # no tick engine
        (draws(1, 3, 0.05), ["rnn-ch4-printed"]),  # one episode
    ],
    ids=["equilibrated", "jmpi", "two-durations", "chapter-5", "one"],
)
def test_what_a_batch_cannot_run_it_leaves_to_simulate(scenarios, solvers):
    trajectories, _ = simulate_batch(scenarios, [loop_solver(name, s) for name, s in zip(solvers, scenarios)], MID)
    assert trajectories == [None] * len(scenarios)


def test_a_batch_needs_one_solver_per_scenario():
    with pytest.raises(QPBenchError, match="2 scenarios but 1 solvers"):
        simulate_batch(draws(2, 0, 0.05), [loop_solver("daqp", get_scenario("ch4-single-obstacle"))], MID)


def study(**fields):
    return study_from_dict(
        {
            "name": "batched",
            "scenarios": ["ch4-single-obstacle"],
            "solvers": ["daqp", "network"],
            "duration": 0.2,
            "criteria": ["min_obstacle_distance >= 0.099"],
            "random": {"count": 3, "obstacles.0.position.1": {"uniform": [0.05, 0.09]}},  # DAQP solves every tick
            **fields,
        }
    )


def test_a_batched_sweep_writes_the_rows_of_one_by_one(tmp_path):
    alone = run_sweep(study(), tmp_path / "alone", progress=False, in_process=True)
    batched = run_sweep(study(), tmp_path / "batched", progress=False, in_process=True, batch=2)
    columns = [c for c in alone.columns if c not in TIMING]
    assert batched[columns].equals(alone[columns]) and (batched["status"] == "done").all()
    network = batched["solver"] == "network"
    assert list(batched.loc[network, "batch"]) == [2, 2, 1] == list(batched.loc[~network, "batch"])
    assert (alone["batch"] == 1).all()
    assert "batch" not in summary_view(summarize_sweep(study(), alone))
    assert list(summary_view(summarize_sweep(study(), batched))["batch"]) == [2, 2]


def test_a_batch_that_raises_runs_its_episodes_one_by_one(tmp_path, monkeypatch, caplog):
    def broken(scenarios, solvers):
        raise RuntimeError("a bug in the batch")

    monkeypatch.setattr("qpbench.problems.experiments.sweep.simulate_batch", broken)
    with caplog.at_level(logging.WARNING, logger="qpbench.problems.experiments.sweep"):
        frame = run_sweep(study(solvers=["network"]), tmp_path, progress=False, batch=3, in_process=True)
    assert (frame["status"] == "done").all() and (frame["batch"] == 1).all()
    assert "a batch of 3 episodes failed; running them one by one" in caplog.text


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_a_bad_batch_size_is_one_error_line(tmp_path, capsys, value):
    argv = ["sweep", "--scenario", "ch4-single-obstacle", "--solver", "network", "--duration", "0.05", "-q"]
    with pytest.raises(SystemExit) as exit_:  # argparse: its usage, then one error line
        main([*argv, "--batch", value, "--out", str(tmp_path)])
    assert exit_.value.code == 2
    error = capsys.readouterr().err.splitlines()[-1]
    assert error.startswith("qpbench sweep: error: argument --batch: expected a positive integer, got")
    assert value in error
    assert not list(tmp_path.iterdir())


def test_a_batch_whose_worker_dies_costs_its_rows_and_the_sweep_goes_on(tmp_path, monkeypatch):
    """On a cluster a batch is one task: its worker's death is a ``crashed`` row for each of its
    episodes (Dask's report, :meth:`DaskExecutor.map`, stood in for here); the other tasks' rows stay."""

    class DiesOnFirstTask:
        def __init__(self, workers, scheduler):
            pass

        def map(self, function, tasks):
            for i, (key, args, limit) in enumerate(tasks):
                assert limit == len(args[1]) * MIN_LOOP_LIMIT  # a batch's limit: its episodes' together
                if i == 0:
                    yield key, None, SolveStatus.CRASHED, "the worker died"
                else:
                    yield key, function(*args), SolveStatus.SOLVED, ""

        def close(self):
            pass

    monkeypatch.setattr("qpbench.problems.experiments.sweep.DaskExecutor", DiesOnFirstTask)
    frame = run_sweep(study(solvers=["network"]), tmp_path, workers=2, progress=False, batch=2)
    assert list(frame["status"]) == ["crashed", "crashed", "done"]
    assert list(frame["reason"].iloc[:2]) == ["the worker died"] * 2 and frame["batch"].iloc[2] == 1


def test_a_sweep_with_a_reference_runs_its_episodes_one_by_one(tmp_path):
    """A reference solver answers every tick beside the one in the loop (the plain loop's job):
    ``--batch`` then leaves each episode alone, and its rows have the per-tick gap."""
    frame = run_sweep(study(solvers=["network"], reference="daqp"), tmp_path, progress=False, in_process=True, batch=3)
    assert (frame["status"] == "done").all() and (frame["batch"] == 1).all()
    assert frame["gap_to_optimum_max"].notna().all()
