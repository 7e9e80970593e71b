"""Beyond the book's arms: URDF arms and N-link chains (Jacobians against finite differences, the
chapter-4 QP against its CVXPY model), the nearest-rows selection, the robots and scaling suites."""

from __future__ import annotations

import time
from dataclasses import replace

import cvxpy as cp
import numpy as np
import pinocchio as pin
import pytest

from qpbench.bench.scaling import bench_scaling
from qpbench.cli import main
from qpbench.exceptions import ModelError
from qpbench.io import save_qp
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits, compute_escape_velocity_box
from qpbench.problems.blocks.obstacles import PointObstacle, compute_distances, obstacle_constraint
from qpbench.problems.ch4.obstacle import Ch4Inputs, build_ch4_cvxpy, build_ch4_qp
from qpbench.problems.ch4.pose import PoseInputs, PoseTracking, build_pose_qp
from qpbench.problems.loop.simulation import simulate
from qpbench.problems.robots import Robot
from qpbench.problems.robots.chain import chain
from qpbench.problems.robots.urdf import ARMS, urdf_arm, urdf_limits
from qpbench.problems.suites.scaling import ROWS, SIZES, loop_scenario
from qpbench.reference import compute_reference
from qpbench.solvers import Solver, get_solver
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES

ROBOTS = [*sorted(ARMS), "chain7", "spatial-chain7"]


def make(name: str) -> Robot:
    return chain(7, spatial=name.startswith("spatial")) if "chain" in name else urdf_arm(name)


def start(robot: Robot) -> np.ndarray:
    """A configuration inside the joint limits (the URDF's; any for a chain)."""
    if robot.dh is not None:
        return np.linspace(0.3, -0.4, robot.n)
    limits = urdf_limits(robot)
    return 0.5 * (limits.theta_min + limits.theta_max) + 0.1


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobians_match_finite_differences(name):
    robot = make(name)
    theta, h = start(robot), 1e-6
    J, (points, point_jacobians) = robot.compute_jacobian(theta), robot.compute_key_points(theta)
    for i in range(robot.n):
        step = np.eye(robot.n)[i] * h
        column = (robot.compute_position(theta + step) - robot.compute_position(theta - step)) / (2 * h)
        assert np.allclose(J[:, i], column, atol=1e-7)
        ahead, behind = robot.compute_key_points(theta + step)[0], robot.compute_key_points(theta - step)[0]
        assert np.allclose(point_jacobians[:, :, i], (ahead - behind) / (2 * h), atol=1e-7)
    assert len(points) == len(robot.key_points) > 0


@pytest.mark.parametrize("name", ROBOTS)
def test_the_chapter_4_qp_equals_its_cvxpy_model(name):
    robot = make(name)
    theta = start(robot)
    x = robot.compute_position(theta)
    key_points, _ = robot.compute_key_points(theta)
    side = np.eye(len(x))[1]
    clear = [p + 0.07 * side for p in key_points if np.min(np.linalg.norm(key_points - p - 0.07 * side, axis=1)) > 0.06]
    obstacles = tuple(PointObstacle(p) for p in clear[-2:])  # beyond d = 0.05 from every key point
    limits = urdf_limits(robot) if robot.dh is None else JointLimits.symmetric(robot.n, 3.0, 1.0)
    task = (x + 0.002 * side, 0.01 * side)  # 2.6 cm/s towards the obstacles: they bound it at 5 cm/s
    inputs = Ch4Inputs(robot, theta, *task, 8.0, limits, 8.0, obstacles, 0.05, ClassK("linear", 5.0))
    qp = build_ch4_qp(inputs, problem_id=name)
    reference = compute_reference(qp)
    problem, dtheta = build_ch4_cvxpy(inputs)
    problem.solve(solver="CLARABEL")
    assert reference.certified and problem.status == "optimal"
    assert np.allclose(reference.x, dtheta.value, atol=1e-5)
    assert qp.n_ineq == len(key_points) * len(obstacles) >= len(key_points)


def test_the_nearest_rows_are_kept_in_their_order():
    robot = chain(4)
    theta = np.array([0.4, 0.3, -0.2, 0.1])
    points, _ = robot.compute_key_points(theta)
    obstacles = tuple(PointObstacle(p + np.array([0.0, 0.08 + 0.01 * i])) for i, p in enumerate(points))
    full = obstacle_constraint(robot, theta, obstacles, 0.05, ClassK("linear", 5.0), "(4.11d)")
    kept = obstacle_constraint(robot, theta, obstacles, 0.05, ClassK("linear", 5.0), "(4.11d)", rows=3)
    nearest = np.sort(np.argsort(compute_distances(points, obstacles).reshape(-1))[:3])
    assert np.array_equal(kept.M, full.M[nearest]) and np.array_equal(kept.v, full.v[nearest])


def test_the_scaling_suite_has_every_size_and_row_count_and_each_is_certified():
    problems = load_suite("scaling")
    sizes = {(qp.n, qp.n_ineq) for qp in problems}
    assert sizes == {(n, rows) for n in SIZES for rows in ROWS}
    references = [compute_reference(qp) for qp in problems]
    assert all(r.certified for r in references), [
        qp.problem_id for qp, r in zip(problems, references) if not r.certified
    ]
    active = [qp for qp, r in zip(problems, references) if qp.G is not None and np.any(qp.h - qp.G @ r.x < 1e-7)]
    assert len(active) >= 5  # harvested from closed loops: obstacle rows bind on several


def test_the_robots_suite_exports(tmp_path):
    ids = {qp.problem_id for qp in load_suite("robots")}
    assert {f"robot-{name}" for name in ARMS} <= ids
    assert main(["export", "robots", "--format", "mat", "--out", str(tmp_path), "-q"]) == 0
    assert len(list(tmp_path.glob("*.mat"))) == len(ids)


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: chain(1), "a chain needs 2 to 200 links, got 1"),
        (lambda: urdf_arm("nope"), "unknown URDF arm 'nope'"),
        (lambda: Robot("both", chain(3).dh, (0, 1), model=chain(3).model), "not both"),
        (lambda: Robot("neither", None, (0, 1)), "not neither"),
    ],
    ids=["short-chain", "unknown-arm", "both", "neither"],
)
def test_a_bad_robot_is_a_model_error(build, message):
    with pytest.raises(ModelError, match=message):
        build()


class _Slow(Solver):
    """DAQP after a 20 ms sleep, reporting no time of its own (so the sleep is timed)."""

    name, version = "slow-daqp", "test"

    def solve(self, qp, profile):
        time.sleep(0.02)
        result = get_solver("daqp").solve(qp, profile)
        result.wall_time = float("nan")
        return result


def small_family() -> list:
    return [qp for qp in load_suite("scaling") if qp.n in (4, 7) and qp.n_ineq in (10, 100)]


def test_bench_scaling_fits_exponents_and_skips_what_is_larger_than_a_problem_past_the_limit():
    times, fits = bench_scaling(small_family(), ["daqp", _Slow()], repeats=1, time_limit=0.01)
    by_solver = fits.set_index("solver")
    assert np.isfinite(by_solver.loc["daqp", ["exponent_n", "exponent_rows"]].astype(float)).all()
    assert by_solver.loc["daqp", "certified"] == "4/4" and by_solver.loc["daqp", "largest_solved"] == "n=7, rows=100"
    slow = times[times["solver"] == "slow-daqp"].sort_values(["n", "rows"])
    assert list(slow["status"]) == ["over the time limit", "skipped", "skipped", "skipped"]
    assert by_solver.loc["slow-daqp", "largest_solved"] == "none"
    lu = times[times["solver"] == "kkt-lu"]
    assert len(lu) == 4 and (lu["time_s"] > 0).all() and (lu["kkt_flops"] > 0).all()


def test_bench_scaling_command_writes_both_tables_and_refuses_an_unknown_solver(tmp_path, capsys):
    suite = tmp_path / "family"
    for qp in small_family():
        save_qp(qp, suite / f"{qp.problem_id}.npz")
    argv = ["bench", "scaling", "--suite", str(suite), "--solver", "daqp", "--repeats", "1", "-q"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 0
    assert "exponent_n" in capsys.readouterr().out
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"bench-scaling.csv", "bench-scaling-times.csv"}
    assert main([*argv[:-3], "--solver", "nope", "-q"]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["bench", "scaling", "--suite", str(tmp_path / "no-such-suite"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "unknown suite" in err and err.count("\n") == 1
    with pytest.raises(SystemExit):  # argparse: exit 2 with its one line
        main(["bench", "sweep", "--episodes", "0"])
    assert "expected a positive integer, got 0" in capsys.readouterr().err


def test_a_network_too_slow_for_its_size_stops_at_the_time_limit():
    """Plain Euler spends its 100,000-step budget here in about 1 s (chunks of some 50 ms): at a
    limit of 0.2 s it stops at the chunk past the limit."""
    qp = next(qp for qp in load_suite("scaling") if qp.problem_id == "scaling-n04-r1000")
    solver = get_solver("rnn-generic")
    solver.prepare()  # compiling the kernels (some 2 min on an empty numba cache) is not the solve timed here
    start = time.perf_counter()
    result = solver.solve(qp, PROFILES["mid"].with_time_limit(0.2))
    assert result.status.value == "timeout" and "stopped at the time limit" in result.reason
    assert result.iterations < 100_000
    assert time.perf_counter() - start < 6.0  # building the network, then a chunk past the limit


def pose_jacobian_by_differences(robot: Robot, theta: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """``[dp/dtheta; omega/dtheta]`` by central differences (the oracle of the 6-row Jacobian)."""
    columns = []
    for i in range(robot.n):
        step = np.eye(robot.n)[i] * h
        ahead, behind = robot.compute_placement(theta + step), robot.compute_placement(theta - step)
        linear = (ahead.translation - behind.translation) / (2 * h)
        angular = pin.log3(ahead.rotation @ behind.rotation.T) / (2 * h)
        columns.append(np.concatenate([linear, angular]))
    return np.array(columns).T


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_the_full_pose_qp_equals_its_cvxpy_model(name):
    robot = urdf_arm(name)
    limits = urdf_limits(robot)
    theta = start(robot)
    J6 = pose_jacobian_by_differences(robot, theta)
    assert np.allclose(robot.compute_spatial_jacobian(theta), J6, atol=1e-6)
    placement = robot.compute_placement(theta)
    R_d = placement.rotation @ pin.utils.rotate("z", 0.01)
    p_d, v_d = placement.translation + np.array([0.0, 0.002, 0.0]), np.array([0.0, 0.01, 0.0, 0.0, 0.0, 0.02])
    ch4 = Ch4Inputs(robot, theta, p_d, v_d[:3], 8.0, limits, 8.0, (), 0.05, ClassK("linear", 5.0))
    inputs = PoseInputs(ch4, R_d, v_d[3:])
    qp = build_pose_qp(inputs, problem_id=name)
    reference = compute_reference(qp)
    error = np.concatenate([p_d - placement.translation, pin.log3(R_d @ placement.rotation.T)])
    lb, ub = compute_escape_velocity_box(theta, limits, 8.0)
    dtheta = cp.Variable(robot.n)
    problem = cp.Problem(
        cp.Minimize(cp.sum_squares(dtheta) / 2), [J6 @ dtheta == v_d + 8.0 * error, dtheta >= lb, dtheta <= ub]
    )
    problem.solve(solver="CLARABEL")
    assert reference.certified and problem.status == "optimal" and qp.n_eq == 6
    assert np.allclose(reference.x, dtheta.value, atol=1e-5)


def test_a_full_pose_loop_holds_the_orientation_while_the_position_tracks():
    robot = urdf_arm("xarm7")
    limits = urdf_limits(robot)
    theta0 = start(robot)
    scenario = loop_scenario("pose", robot, theta0, limits, 0, None, np.random.default_rng(0), kind=PoseTracking)
    trajectory = simulate(replace(scenario, duration=0.5), get_solver("daqp"), PROFILES["mid"])
    assert trajectory.failures == 0
    assert trajectory.measures["orientation_error"].max() < 1e-3 and trajectory.measures["tracking_error"].max() < 1e-3
    assert np.ptp(trajectory.theta, axis=0).max() > 1e-3  # the arm moved


def test_the_robots_suite_has_full_pose_problems_for_the_seven_joint_arms():
    pose = {qp.problem_id: qp for qp in load_suite("robots") if qp.problem_id.endswith("-pose")}
    assert set(pose) == {"robot-panda-pose", "robot-xarm7-pose"}
    assert all(qp.n_eq == 6 and qp.n == 7 and compute_reference(qp).certified for qp in pose.values())


def test_the_robots_suite_has_a_thousand_row_problem_per_arm():
    large = {qp.problem_id: qp for qp in load_suite("robots") if qp.problem_id.endswith("-r1000")}
    assert set(large) == {f"robot-{name}-r1000" for name in ARMS}
    for qp in large.values():
        reference = compute_reference(qp)
        assert qp.n_ineq == 1000 and reference.certified
        assert np.any(qp.h - qp.G @ reference.x < 1e-7)  # harvested from a loop: a row binds


def test_bench_steps_counts_the_nonzeros_each_step_costs():
    from qpbench.bench.networks import bench_steps
    from qpbench.rnn.variants import VARIANTS

    problems = small_family()
    frame = bench_steps(problems)
    assert len(frame) == 2 * len(problems) and (frame["us_per_step"] > 0).all()
    for name, group in frame.groupby("network"):  # a fit where two problems have 1,000 nonzeros or more
        assert np.isfinite(group["exponent_in_nnz"]).all() == ((group["nnz"] >= 1000).sum() >= 2), name
    for row in frame.itertuples():
        network = VARIANTS[row.network].build(next(qp for qp in problems if qp.problem_id == row.problem))
        dense = np.count_nonzero(network.K) + (np.count_nonzero(network.W) if network.W is not None else 0)
        assert row.nnz == dense < row.dense_entries
