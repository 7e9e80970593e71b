"""The closed loop's shortcuts change nothing: a robot's kinematics computed once per state, QPs
of a validated layout built without shape checks (:func:`qpbench.qp.same_layout`), solver
settings built once. The oracle is the plain loop: a fresh robot model every tick, every QP
checked in full."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from faulty_solvers import ReturnsNaN, WrongShape

from qpbench.exceptions import ProblemError, ScenarioError
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import HalfPlaneObstacle, PointObstacle
from qpbench.problems.book import get_scenario
from qpbench.problems.ch4.pose import PoseTracking
from qpbench.problems.ch4.tick import Ch4TickEngine
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.problems.robots import planar4
from qpbench.problems.robots.chain import chain
from qpbench.problems.suites.scaling import loop_scenario
from qpbench.qp import QP, Constraint, same_layout
from qpbench.rnn import VARIANTS, TrackingRNN
from qpbench.solvers import QpsolversSolver, get_solver
from qpbench.tolerances import PROFILES, rounding_tolerance


def plain_loop(scenario, solver, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and commands of ``ticks`` ticks, every QP built from a fresh arm and checked."""
    state, thetas, commands = scenario.initial_state(), [], []
    solver.start_episode(scenario.dt)
    for tick in range(ticks):
        t = tick * scenario.dt
        scenario.robot = planar4()  # no kinematics carried over from the last call
        result = solver.solve(scenario.build_qp(state, t, f"t{tick}"), PROFILES["mid"])
        thetas.append(state["theta"])
        commands.append(result.x)
        state = scenario.advance(state, result.x, t, scenario.dt)
    return np.array(thetas), np.array(commands)


@pytest.mark.parametrize("solver", ["daqp", "rnn-ch4-printed"])
def test_the_fast_loop_gives_the_plain_loops_trajectory(solver):
    ticks = 400  # the distance row becomes active at about t = 0.3 s
    fast = simulate(
        get_scenario("ch4-single-obstacle", duration=ticks * 1e-3),
        loop_solver(solver, get_scenario("ch4-single-obstacle")),
        PROFILES["mid"],
    )
    theta, u = plain_loop(
        get_scenario("ch4-single-obstacle"), loop_solver(solver, get_scenario("ch4-single-obstacle")), ticks
    )
    assert fast.failures == 0
    assert np.abs(fast.theta - theta).max() <= 1e-12 and np.abs(fast.u - u).max() <= 1e-12
    assert fast.measures["min_distance"].min() < 0.1 + 1e-6  # the obstacle row was active


def test_a_robot_asked_at_another_state_recomputes():
    robot = planar4()
    first, second = np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.4, 0.3, 0.2, 0.1])
    position = robot.compute_position(first)
    points, jacobians = robot.compute_key_points(second)
    assert not np.allclose(robot.compute_position(second), position)
    assert np.array_equal(robot.compute_position(first), position)
    assert np.array_equal(planar4().compute_key_points(second)[1], jacobians)
    with pytest.raises(ValueError):
        points[0, 0] = 1.0  # shared by every call at this state: read-only


def test_a_same_layout_build_still_checks_values():
    good = [Constraint("row", np.ones((1, 2)), np.ones(1))]
    with same_layout():
        qp = QP.from_blocks(np.eye(2), np.zeros(2), inequalities=good, lb=-np.ones(2), ub=np.ones(2))
        assert qp.ineq_blocks[0].name == "row" and not qp.G.flags.writeable
        with pytest.raises(ProblemError, match="G.*NaN|row.M.*NaN|NaN"):
            QP.from_blocks(
                np.eye(2), np.zeros(2), inequalities=[Constraint("row", np.full((1, 2), np.nan), np.ones(1))]
            )
        with pytest.raises(ProblemError, match="lb > ub"):
            QP.from_blocks(np.eye(2), np.zeros(2), lb=np.ones(2), ub=-np.ones(2))
    checked = QP.from_blocks(np.eye(2), np.zeros(2), inequalities=good, lb=-np.ones(2), ub=np.ones(2))
    assert checked.content_hash == qp.content_hash and checked.ineq_blocks == qp.ineq_blocks


# The tick engine (chapter 4's compiled tick, ``qpbench.problems.ch4.tick``) and the solvers' array path.

FIELDS = ("P", "q", "G", "h", "A", "b", "lb", "ub")


def moving_obstacles():
    """Chapter 4 with two obstacle points, one of them moving (its velocity enters the bounds)."""
    obstacles = (PointObstacle(np.array([-0.1, 0.2]), np.array([0.02, -0.01])), PointObstacle(np.array([0.3, 0.5])))
    return get_scenario("ch4-single-obstacle", obstacles=obstacles, g=ClassK("sigmoid", 200.0))


def spatial_chain():
    """A 7-link spatial chain with a 3-D position task and 12 obstacle points (the robots suite's scenario)."""
    robot = chain(7, spatial=True)
    theta0 = np.linspace(0.3, -0.3, 7)
    return loop_scenario(
        "chain-7", robot, theta0, JointLimits.symmetric(7, 3.0, 1.0), 12, None, np.random.default_rng(4)
    )


ENGINE_SCENARIOS = {
    **{name: (lambda name=name: get_scenario(name)) for name in ("ch4-single-obstacle", "ch4-rectangle")},
    **{f"classk-{kind}": (lambda kind=kind: get_scenario(f"ch4-classk-{kind}")) for kind in ("quadratic", "tanh10")},
    "moving-obstacles": moving_obstacles,
    "spatial-chain": spatial_chain,
}


@pytest.mark.parametrize("make", ENGINE_SCENARIOS.values(), ids=ENGINE_SCENARIOS.keys())
def test_the_tick_engine_writes_build_qps_arrays_up_to_rounding(make):
    """The compiled tick and the NumPy builder are two code paths: their arrays agree to a few ulps
    (sums in another order, another libm's sigmoid), not bit for bit."""
    scenario = make()
    engine = scenario.tick_engine(200)
    rng = np.random.default_rng(0)
    for tick in range(200):  # states along the start, then random states within the limits
        theta = scenario.theta0 + (0.0 if tick < 20 else rng.uniform(-0.8, 0.8, len(scenario.theta0)))
        t = 0.037 * tick
        engine.fill(tick, theta, t)
        qp = scenario.build_qp({"theta": theta}, t, "x")
        for name in FIELDS:
            got, expected = getattr(engine.problem, name), getattr(qp, name)
            atol = rounding_tolerance(expected)
            np.testing.assert_allclose(got, expected, rtol=0, atol=atol, err_msg=f"tick {tick}, {name}")
        assert engine.is_plain()
        expected = scenario.measure({"theta": theta}, t)
        assert list(engine.measures()) == list(expected)
        for key, value in expected.items():
            assert engine.measures()[key][tick] == pytest.approx(value, rel=1e-12, abs=1e-15), key


@pytest.mark.parametrize(
    "name, duration, solver",
    [
        ("ch4-single-obstacle", 0.6, "daqp"),
        ("ch4-two-obstacles", 0.2, "daqp"),
        ("ch4-classk-quadratic", 2.0, "daqp"),
        ("ch4-single-obstacle", 0.6, "rnn-ch4-printed"),
        ("ch4-rectangle", 0.6, "rnn-lvi"),
        ("ch4-classk-tanh5", 0.6, "rnn-generic"),
        ("ch4-single-obstacle", 0.3, "rnn-lvi-equilibrated"),
    ],
)
def test_the_fast_path_gives_the_plain_loop_itself(name, duration, solver):
    """Same trajectory, statuses, measures and harvest with the engine as without, for DAQP (its
    array path) and the networks (the engine's arrays as QPs); ch4-two-obstacles fails every tick
    (its start is inside d), ch4-classk-quadratic fails some."""
    scenario = get_scenario(name, duration=duration)
    fast, plain = (
        simulate(scenario, loop_solver(solver, scenario), PROFILES["mid"], harvest_every=50, fast=f)
        for f in (True, False)
    )
    assert np.array_equal(fast.theta, plain.theta) and np.array_equal(fast.u, plain.u)
    assert fast.status == plain.status
    assert list(fast.measures) == list(plain.measures)
    for key, values in plain.measures.items():
        assert np.allclose(fast.measures[key], values, rtol=1e-12, atol=1e-15), key
    assert [qp.content_hash for qp in fast.harvested] == [qp.content_hash for qp in plain.harvested]
    assert [qp.metadata for qp in fast.harvested] == [qp.metadata for qp in plain.harvested]
    if name == "ch4-classk-quadratic":
        assert 0 < plain.failures < len(plain.t)


class PathThatEnds:
    """Chapter 4's circle until ``end`` (s); past it, a path that raises :class:`ScenarioError`."""

    def __init__(self, path, end: float) -> None:
        self.path, self.end = path, end

    def __call__(self, t: float):
        if t > self.end:
            raise ScenarioError(f"no path past {self.end} s")
        return self.path(t)


def test_a_path_that_raises_ends_the_fast_loop_where_it_ends_the_plain_one():
    """The engine samples the path before the episode; a path that raises at 0.1 s still ends the
    episode at that tick, as a divergence, on either path."""
    scenario = get_scenario("ch4-single-obstacle", duration=0.2)
    scenario = replace(scenario, path=PathThatEnds(scenario.path, 0.1))
    fast, plain = (simulate(scenario, get_solver("daqp"), PROFILES["mid"], fast=f) for f in (True, False))
    assert fast.divergence is not None and plain.divergence is not None
    assert fast.divergence.tick == plain.divergence.tick and fast.divergence.t > 0.1 >= fast.t[-1]
    assert "no path past 0.1 s" in fast.divergence.reason
    assert np.array_equal(fast.theta, plain.theta) and fast.status == plain.status
    engine = scenario.tick_engine(3)
    engine.fill(0, scenario.theta0, 0.0)
    engine.fill(1, scenario.theta0, 0.05)  # a time off the sampled ticks: the path is asked there
    expected = scenario.measure(scenario.initial_state(), 0.05)["tracking_error"]
    assert engine.measures()["tracking_error"][1] == pytest.approx(expected, rel=1e-12)


def test_only_scenarios_the_engine_reproduces_get_one():
    assert get_scenario("ch4-single-obstacle").tick_engine(10) is not None
    assert get_scenario("ch4-single-obstacle", rows=1).tick_engine(10) is None  # nearest pairs only
    assert get_scenario("ch4-single-obstacle", obstacles=()).tick_engine(10) is None
    wall = HalfPlaneObstacle(np.zeros(2), np.array([1.0, 0.0]))
    assert get_scenario("ch4-single-obstacle", obstacles=(wall,)).tick_engine(10) is None
    robot = chain(7, spatial=True)
    pose = loop_scenario("pose", robot, np.full(7, 0.2), JointLimits.symmetric(7, 3.0, 1.0), 3, None,
                         np.random.default_rng(1), kind=PoseTracking)  # fmt: skip
    assert pose.tick_engine(10) is None  # a QP of its own
    assert get_solver("daqp").array_solver(PROFILES["mid"]) is not None
    ch4 = get_scenario("ch4-single-obstacle")
    assert loop_solver("rnn-ch4-printed", ch4).array_solver(PROFILES["mid"]) is not None  # an array form
    assert loop_solver("rnn-lvi", ch4).array_solver(PROFILES["mid"]) is not None
    assert loop_solver("rnn-lvi-equilibrated", ch4).array_solver(PROFILES["mid"]) is None  # none
    assert TrackingRNN("rnn-ch4-printed", method="anderson").array_solver(PROFILES["mid"]) is None
    assert ReturnsNaN().array_solver(PROFILES["mid"]) is None  # its own solve() must see every tick


@pytest.mark.parametrize("name", ["rnn-ch4-printed", "rnn-ch4-424-printed", "rnn-generic", "rnn-lvi"])
def test_a_networks_array_form_is_its_builders_network_bit_for_bit(name):
    scenario, variant = get_scenario("ch4-rectangle"), VARIANTS[name]
    engine, rng = scenario.tick_engine(30), np.random.default_rng(2)
    for tick in range(30):
        theta = scenario.theta0 + rng.uniform(-0.5, 0.5, 4)
        engine.fill(tick, theta, 0.01 * tick)
        p, network = engine.problem, variant.build(scenario.build_qp({"theta": theta}, 0.01 * tick, "x"))
        K, W = np.empty_like(network.K), np.empty_like(network.K)
        c, lower, upper = np.empty(network.size), np.empty(network.size), np.empty(network.size)
        assert variant.array_form.fill(p.P, p.q, p.A, p.b, p.G, p.h, p.lb, p.ub, K, c, lower, upper, W)
        pairs = [(K, network.K), (c, network.c), (lower, network.lower), (upper, network.upper)]
        assert variant.array_form.has_W == (network.W is not None)
        for mine, builders in pairs + ([(W, network.W)] if network.W is not None else []):
            assert np.array_equal(mine, builders) and np.array_equal(np.signbit(mine), np.signbit(builders))
    if variant.array_form.blocks is not None:
        P = p.P.copy()
        P[0, 1] = 1e-9  # not the MVN objective: the builder raises, the array form declines
        assert not variant.array_form.fill(P, p.q, p.A, p.b, p.G, p.h, p.lb, p.ub, K, c, lower, upper, W)


def test_a_diverging_network_leaves_its_tick_to_solve():
    """Ten Euler steps of 0.1 s on a network of eps = 1 ms diverge: the array path answers None and
    keeps the state; solve() then reports the divergence and resets it."""
    scenario = get_scenario("ch4-single-obstacle")
    network = TrackingRNN("rnn-ch4-printed", eps=1e-3, max_steps_per_tick=1)
    network.start_episode(0.1)
    engine = scenario.tick_engine(1)
    engine.fill(0, scenario.theta0, 0.0)
    qp = scenario.build_qp(scenario.initial_state(), 0.0, "x")
    network.solve(qp, PROFILES["mid"])  # the first tick: the state's blocks are this QP's
    network.state["x"][:] = 1e11
    solve_arrays = network.array_solver(PROFILES["mid"])
    assert solve_arrays(engine.problem) is None
    assert network.state["x"][0] == 1e11
    assert network.solve(qp, PROFILES["mid"]).status.value == "diverged" and network.state == {}


@pytest.mark.parametrize("name", ["rnn-ch4-printed", "rnn-lvi"])  # a saddle rate, and one that is not
def test_the_array_path_answers_as_solve_and_declines_another_objective(name):
    """A tick on the array path gives solve()'s command and state; on arrays whose objective is
    not the network's premise it answers None and leaves the state alone."""
    scenario = get_scenario("ch4-single-obstacle")
    engine, state = scenario.tick_engine(2), scenario.initial_state()
    networks = [TrackingRNN(name, eps=1e-3) for _ in range(2)]
    for network in networks:
        network.start_episode(scenario.dt)
        network.solve(scenario.build_qp(state, 0.0, "x"), PROFILES["mid"])
    theta = state["theta"] + 0.01
    engine.fill(1, theta, scenario.dt)
    by_arrays = networks[0].array_solver(PROFILES["mid"])(engine.problem)
    by_solve = networks[1].solve(scenario.build_qp({**state, "theta": theta}, scenario.dt, "x"), PROFILES["mid"]).x
    assert by_arrays is not None and by_arrays.tobytes() == by_solve.tobytes()
    carried = {key: value.copy() for key, value in networks[0].state.items()}
    engine.problem.P[0, 1] = 1e-9
    answer = networks[0].array_solver(PROFILES["mid"])(engine.problem)
    if name == "rnn-ch4-printed":  # P = I is (4.15)'s premise
        assert answer is None
        assert all(np.array_equal(carried[key], value) for key, value in networks[0].state.items())
    else:  # the LVI network takes any convex objective
        assert answer is not None


class NaNAfter(QpsolversSolver):
    """DAQP whose answers turn to NaN from the 5th call on, on either path."""

    def __init__(self) -> None:
        super().__init__("daqp")
        self.calls = 0

    def _spoil(self, x):
        self.calls += 1
        return np.full_like(x, np.nan) if self.calls >= 5 and x is not None else x

    def solve(self, qp, profile):
        result = super().solve(qp, profile)
        result.x = self._spoil(result.x)
        return result

    def array_solver(self, profile):
        solve = QpsolversSolver("daqp").array_solver(profile)  # this class's own solve() disables the inherited one
        return lambda problem: self._spoil(solve(problem))


@pytest.mark.parametrize("fast", [True, False])
def test_a_nan_command_is_a_failed_tick_on_either_path(fast):
    """From the 5th answer on the solver's commands are NaN: each such tick is the solver's error,
    and its command is the fallback's (whose answers are NaN too: the arm holds still)."""
    trajectory = simulate(get_scenario("ch4-single-obstacle", duration=0.01), NaNAfter(), PROFILES["mid"], fast=fast)
    statuses = [status.value for status in trajectory.status]
    assert statuses[:4] == ["solved"] * 4 and set(statuses[4:]) == {"solver_error"}
    assert np.isfinite(trajectory.theta).all() and np.array_equal(trajectory.u[4:], np.zeros((6, 4)))


def test_a_command_of_the_wrong_shape_is_the_solvers_error():
    trajectory = simulate(get_scenario("ch4-single-obstacle", duration=0.005), WrongShape(), PROFILES["mid"])
    assert {status.value for status in trajectory.status} == {"solver_error"} and not trajectory.u.any()


def test_an_engine_that_disagrees_with_the_builder_is_dropped(monkeypatch, caplog):
    monkeypatch.setattr(Ch4TickEngine, "matches", lambda self, qp: False)
    scenario = get_scenario("ch4-single-obstacle", duration=0.05)
    with caplog.at_level("WARNING"):
        dropped = simulate(scenario, get_solver("daqp"), PROFILES["mid"])
    assert "differs from build_qp's; plain loop" in caplog.text
    plain = simulate(scenario, get_solver("daqp"), PROFILES["mid"], fast=False)
    assert np.array_equal(dropped.theta, plain.theta) and list(dropped.measures) == list(plain.measures)


@pytest.mark.parametrize("name", ["ch4-single-obstacle", "ch4-two-obstacles"])
@pytest.mark.parametrize("solver", ["daqp", "rnn-ch4-printed", "rnn-lvi-equilibrated"])
def test_the_fast_path_builds_only_the_first_ticks_qp(name, solver, monkeypatch, caplog):
    """The engine is not dropped in silence: build_qp runs once, on the first tick, whatever the
    solver's path (array path, or the engine's arrays as QPs) and even on failed ticks (every
    tick of ch4-two-obstacles)."""
    scenario, times = get_scenario(name, duration=0.05), []
    build = type(scenario).build_qp
    monkeypatch.setattr(
        type(scenario),
        "build_qp",
        lambda self, state, t, problem_id: times.append(t) or build(self, state, t, problem_id),
    )
    with caplog.at_level("WARNING"):
        simulate(scenario, loop_solver(solver, scenario), PROFILES["mid"], harvest_every=10)
    assert times == [0.0] and "plain loop" not in caplog.text


class RaisingArrayPath(QpsolversSolver):
    """DAQP whose array path raises (a plug-in's bug): solve() answers every tick instead."""

    def __init__(self) -> None:
        super().__init__("daqp")

    def array_solver(self, profile):
        def solve(problem):
            raise RuntimeError("array path bug")

        return solve


class ScribblingArrayPath(QpsolversSolver):
    """DAQP whose array path writes into every array it is given once it has answered (a plug-in's bug)."""

    def __init__(self) -> None:
        super().__init__("daqp")

    def array_solver(self, profile):
        solve_arrays = super().array_solver(profile)

        def solve(problem):
            x = solve_arrays(problem)
            for name in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
                getattr(problem, name)[...] = 7.0
            return x

        return solve


@pytest.mark.parametrize("faulty", [RaisingArrayPath, ScribblingArrayPath])
def test_an_array_path_that_raises_or_writes_into_its_arrays_costs_nothing_but_time(faulty):
    """A tick whose array path raises goes through solve(); one that writes into its arrays changes
    no later tick (the engine writes every array of a tick again, P = I and q = 0 included)."""
    scenario = get_scenario("ch4-single-obstacle", duration=0.05)
    faults = simulate(scenario, faulty(), PROFILES["mid"])
    plain = simulate(scenario, get_solver("daqp"), PROFILES["mid"], fast=False)
    assert np.array_equal(faults.theta, plain.theta) and faults.status == plain.status


@pytest.mark.parametrize("kind", ["linear", "quadratic", "tanh5", "sigmoid"])
def test_the_signed_class_k_term_is_sgn_d_times_g_of_abs_d(kind):
    """``ClassK.signed`` is ``sgn(D) g(|D|)`` for every kind; the linear one, computed as ``K D``, gives
    the same numbers (the engine writes ``K D`` in its kernel where ``linear_gain`` is set)."""
    g = ClassK(kind, 200.0)
    D = np.array([-0.3, -1e-9, 0.0, 2e-7, 0.05, 4.0])
    assert g.signed(D).tobytes() == (np.sign(D) * g(D)).tobytes()
    assert g.linear_gain == (200.0 if kind == "linear" else 0.0)
