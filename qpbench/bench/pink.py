"""Chapter 4's loop on a URDF arm against Pink's differential IK on the same arm, in one run.

For each arm scenario of :mod:`~qpbench.problems.ch4.arms` (``ch4-ur5-circle``,
``ch4-panda-circle``): the wall time of a tick of qpbench's loop with DAQP and with chapter 4's
network in the loop, and of a tick of `Pink <https://github.com/stephane-caron/pink>`_'s
``solve_ik`` loop on the same Pinocchio model following the same circle, at the same period and
for the same duration: a ``FrameTask`` on the ``ee`` frame (position only), a ``PostureTask``
(cost 1e-3) towards the start, Pink's default limits (the URDF's configuration and velocity
limits), DAQP through qpsolvers, ``Configuration.integrate_inplace`` as the plant. Each loop runs
untimed, then timed, in turn with the others, :data:`ARM_ROUNDS` times (the median run is kept).

Pink has no point-obstacle task: its QP has the arm's ``n`` variables and limits only, where
qpbench's has the task rows and one row per (key point, obstacle point) pair as well
(``obstacle_rows``). Pink is optional (``pip install qpbench[bench]``); without it the table says so.
"""

from __future__ import annotations

import statistics
import time
from functools import partial
from importlib import metadata

import numpy as np
import pandas as pd

from qpbench.problems.book import get_chapter, get_scenario
from qpbench.problems.ch4.arms import STARTS
from qpbench.problems.ch4.chapter import Ch4SingleObstacle
from qpbench.problems.loop.metrics import compute_metrics
from qpbench.problems.loop.simulation import simulate
from qpbench.progress import progress_bar
from qpbench.rnn.tracking import TrackingRNN
from qpbench.solvers import get_solver
from qpbench.tolerances import PROFILES

#: The arm scenarios timed against Pink.
ARM_SCENARIOS = tuple(f"ch4-{arm}-circle" for arm in STARTS)
#: Weight of Pink's posture task (its examples' usual 1e-3) and the QP solver both loops use.
POSTURE_COST, PINK_SOLVER = 1e-3, "daqp"
#: Timed runs of each of an arm's three loops (qpbench's with DAQP, with the network, Pink's), in turn,
#: each after its untimed run; a loop's median run is kept. Timed once each, the Panda loop with the
#: network read 163, 208 and 220 us a tick in three runs of the same code, and Pink's 181-221.
ARM_ROUNDS = 3


def pink_version() -> str | None:
    """The installed pin-pink's version, or None."""
    try:
        return metadata.version("pin-pink")
    except metadata.PackageNotFoundError:
        return None


def settled(scenario: Ch4SingleObstacle) -> float:
    """When the tracking errors start to count (s): after 1 s, or half of a shorter run."""
    return min(1.0, 0.5 * scenario.duration)


def time_pink_loop(scenario: Ch4SingleObstacle) -> tuple[float, float]:
    """``(us per tick, largest tracking error after settled() in m)`` of Pink's loop on the scenario's
    arm and path (module docstring): the error from an untimed run, the time from a second run that
    measures nothing but the clock (qpbench's loop records its measures in compiled code)."""
    import pink
    from pink.tasks import FrameTask, PostureTask

    def run(measure: bool) -> tuple[float, float]:
        model = scenario.robot.model
        configuration = pink.Configuration(model, model.createData(), scenario.theta0.copy())
        ee = FrameTask("ee", position_cost=1.0, orientation_cost=0.0)
        posture = PostureTask(cost=POSTURE_COST)
        ee.set_target_from_configuration(configuration)
        posture.set_target(scenario.theta0.copy())
        target, dt = ee.transform_target_to_world.copy(), scenario.dt
        ticks, error, previous = int(round(scenario.duration / dt)), 0.0, None
        start = time.perf_counter()
        for tick in range(ticks):
            target.translation = scenario.path(tick * dt)[0]
            if measure and previous is not None and tick * dt >= settled(scenario):  # where the last tick got to
                error = max(error, float(np.linalg.norm(previous - target.translation)))
            ee.set_target(target)
            velocity = pink.solve_ik(configuration, [ee, posture], dt, solver=PINK_SOLVER)
            configuration.integrate_inplace(velocity, dt)
            if measure:
                previous = configuration.get_transform_frame_to_world("ee").translation.copy()
        return 1e6 * (time.perf_counter() - start) / ticks, error

    _, error = run(measure=True)
    return run(measure=False)[0], error


def time_qpbench_loop(scenario: Ch4SingleObstacle, solver) -> tuple[float, float]:
    """``(us per tick, largest tracking error after settled() in m)`` of qpbench's loop, after one untimed run."""
    simulate(scenario, solver, PROFILES["mid"])
    start = time.perf_counter()
    trajectory = simulate(scenario, solver, PROFILES["mid"])
    elapsed = time.perf_counter() - start
    error = compute_metrics(trajectory, scenario, steady_after=settled(scenario))["steady_tracking_error_max"]
    return 1e6 * elapsed / len(trajectory.t), float(error)


def bench_pink(duration: float | None = None) -> pd.DataFrame:
    """One row per arm scenario (``duration`` s each, default the scenario's): the ratios of qpbench's
    tick with DAQP and with the network to Pink's, the obstacle rows, us per tick of each loop (the
    median of :data:`ARM_ROUNDS` runs taken in turn), and each loop's largest tracking error after
    :func:`settled` (m)."""
    version, rows = pink_version(), []
    network = get_chapter(4).loop_network
    for name in progress_bar(ARM_SCENARIOS, desc="qpbench bench: the arms against Pink", unit="arm"):
        scenario = get_scenario(name) if duration is None else get_scenario(name, duration=duration)
        assert isinstance(scenario, Ch4SingleObstacle)  # the arm scenarios are chapter 4's
        row: dict[str, object] = {"scenario": name, "joints": scenario.robot.n}
        row["obstacle_rows"] = len(scenario.robot.key_points) * len(scenario.obstacles)
        loops = {
            "daqp": partial(time_qpbench_loop, scenario, get_solver("daqp")),
            "net": partial(time_qpbench_loop, scenario, TrackingRNN(network, scenario.eps)),
        }
        if version:
            loops["pink"] = partial(time_pink_loop, scenario)
        runs: dict[str, list[tuple[float, float]]] = {label: [] for label in loops}
        for _ in range(ARM_ROUNDS):
            for label, loop in loops.items():
                runs[label].append(loop())
        for label in ("daqp", "net", "pink"):  # a loop's error is the same in each run: the first run's
            timed = runs.get(label)
            row[f"us_{label}"] = statistics.median(us for us, _ in timed) if timed else np.nan
            row[f"error_{label}"] = timed[0][1] if timed else np.nan
        row.update(network=network, pink=version or "not installed (pip install qpbench[bench])")
        rows.append(row)
    frame = pd.DataFrame(rows)
    frame.insert(1, "daqp_to_pink", frame["us_daqp"] / frame["us_pink"])  # the ratios first: a narrow
    frame.insert(2, "net_to_pink", frame["us_net"] / frame["us_pink"])  # terminal drops the last columns
    return frame
