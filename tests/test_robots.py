"""Pinocchio models from the book's DH tables, checked against finite differences and the book."""

from __future__ import annotations

import numpy as np
import pytest
from oracles import planar4_jacobian_oracle

from qpbench.exceptions import ModelError
from qpbench.problems.robots import iiwa, jaco2, planar4
from qpbench.problems.robots.jaco2 import NOMINAL_PARAMETERS
from qpbench.tolerances import CHECKS

RNG = np.random.default_rng(7)
ROBOTS = [planar4, jaco2, iiwa]


def finite_difference_jacobian(robot, theta, frame, h=1e-6):
    columns = []
    for i in range(robot.n):
        step = np.zeros(robot.n)
        step[i] = h
        columns.append(
            (robot.compute_position(theta + step, frame) - robot.compute_position(theta - step, frame)) / (2 * h)
        )
    return np.column_stack(columns)


@pytest.mark.parametrize("make", ROBOTS)
def test_jacobians_match_finite_differences(make):
    robot = make()
    for _ in range(3):
        theta = RNG.uniform(-np.pi, np.pi, robot.n)
        J = robot.compute_jacobian(theta)
        assert np.max(np.abs(J - finite_difference_jacobian(robot, theta, "ee"))) < CHECKS["jacobian_fd"]


def test_key_point_jacobians_match_finite_differences():
    robot = planar4()
    theta = RNG.uniform(-np.pi, np.pi, 4)
    positions, jacobians = robot.compute_key_points(theta)
    assert positions.shape == (7, 2) and jacobians.shape == (7, 2, 4)
    for name, A, J in zip(robot.key_point_names, positions, jacobians):
        assert np.allclose(A, robot.compute_position(theta, name))
        assert np.max(np.abs(J - finite_difference_jacobian(robot, theta, name))) < CHECKS["jacobian_fd"]


def test_planar_key_points_sit_at_link_centres_and_joints():
    robot = planar4()
    theta = RNG.uniform(-np.pi, np.pi, 4)
    A, _ = robot.compute_key_points(theta)
    c = np.cumsum(theta)
    joints = np.cumsum([[0, 0]] + [[l * np.cos(a), l * np.sin(a)] for l, a in zip((0.3, 0.3, 0.15, 0.15), c)], axis=0)
    assert np.allclose(A[[1, 3, 5]], joints[1:4])  # A2, A4, A6 at joints 2, 3, 4
    assert np.allclose(A[[0, 2, 4, 6]], 0.5 * (joints[:4] + joints[1:5]))  # link centres


def test_planar_jacobian_matches_book_appendix():
    robot = planar4()
    for _ in range(5):
        theta = RNG.uniform(-np.pi, np.pi, 4)
        oracle = planar4_jacobian_oracle(theta)
        assert np.max(np.abs(robot.compute_jacobian(theta) - oracle)) < CHECKS["kinematics_oracle"]


def test_spec_positions():
    """SPEC Sect. 3: ch. 1 start at [0.6, 0.3]; iiwa theta0 touches z = 0.094 pointing down."""
    assert np.allclose(planar4().compute_position(np.array([np.pi / 2, -np.pi / 2, 0, 0])), [0.6, 0.3])
    placement = iiwa().compute_placement(np.array([0, np.pi / 3, 0, np.pi / 3, 0, np.pi / 3, 0]))
    assert np.allclose(placement.translation, [0.710, 0.0, 0.094], atol=5e-4)
    assert np.allclose(placement.rotation[:, 2], [0.0, 0.0, -1.0])


@pytest.mark.parametrize("make", ROBOTS)
def test_regressor_times_parameters_equals_jacobian_times_velocity(make):
    robot = make()
    for _ in range(3):
        theta, v = RNG.normal(size=robot.n), RNG.normal(size=robot.n)
        Y = robot.compute_regressor(theta, v)
        assert Y.shape == (robot.m, len(robot.parameters))
        assert np.allclose(
            Y @ robot.true_parameters, robot.compute_jacobian(theta) @ v, atol=CHECKS["kinematics_oracle"]
        )


def test_estimated_jacobian_equals_model_built_with_those_lengths():
    robot = jaco2()
    theta = RNG.normal(size=6)
    estimate = type(robot)(
        "jaco2-hat",
        robot.dh.with_lengths(
            [0.0, NOMINAL_PARAMETERS[1], 0, 0, 0, 0], [NOMINAL_PARAMETERS[0], 0.0, *NOMINAL_PARAMETERS[2:]]
        ),
        robot.task_axes,
    )
    assert np.allclose(robot.compute_estimated_jacobian(theta, NOMINAL_PARAMETERS), estimate.compute_jacobian(theta))


def test_a_tick_of_estimates_and_time_variations_gives_what_fresh_robots_give():
    """The estimated Jacobian is kept for its (theta, a_hat), read only, and a time variation (on a data
    of its own) leaves the placements and Jacobians where they were: each answer is a fresh robot's."""
    robot = jaco2()
    theta, v = RNG.normal(size=6), RNG.normal(size=6)
    a_hat = np.array(NOMINAL_PARAMETERS)
    J_hat = robot.compute_estimated_jacobian(theta, a_hat)
    assert robot.compute_estimated_jacobian(theta, a_hat) is J_hat and not J_hat.flags.writeable
    dJ = robot.compute_jacobian_time_variation(theta, v, a_hat)
    Y = robot.compute_regressor(theta, v)
    other = robot.compute_estimated_jacobian(theta, 1.1 * a_hat)
    fresh = jaco2()
    assert np.array_equal(J_hat, fresh.compute_estimated_jacobian(theta, a_hat))
    assert np.array_equal(dJ, jaco2().compute_jacobian_time_variation(theta, v, a_hat))
    assert np.array_equal(Y, jaco2().compute_regressor(theta, v))
    assert np.array_equal(other, jaco2().compute_estimated_jacobian(theta, 1.1 * a_hat))
    assert np.array_equal(robot.compute_jacobian(theta), jaco2().compute_jacobian(theta))


def _jaco2_book_regressor(theta, v):
    """Entries Y11-Y14, Y21-Y23, Y31-Y34 of the chapter 2 appendix (a test oracle)."""
    c, s = np.cos(theta), np.sin(theta)
    c1, c2, c3 = c[:3]
    s1, s2, s3 = s[:3]
    t1, t2, t3 = v[:3]
    return {
        (0, 0): 0.0,
        (0, 1): -t2 * c1 * c2 + t1 * s1 * s2,
        (0, 2): -t1 * c1,
        (0, 3): t2 * (c1 * c2 * c3 + c1 * s2 * s3)
        + t1 * (c2 * s1 * s3 - c3 * s1 * s2)
        - t3 * (c1 * c2 * c3 + c1 * s2 * s3),
        (1, 0): 0.0,
        (1, 1): -t1 * c1 * s2 - t2 * c2 * s1,
        (1, 2): -t1 * s1,
        (2, 0): 0.0,
        (2, 1): -t2 * s2,
        (2, 2): 0.0,
        (2, 3): t3 * (c2 * s3 - c3 * s2) - t2 * (c2 * s3 - c3 * s2),
    }


def test_jaco2_regressor_matches_book_appendix():
    robot = jaco2()
    for _ in range(5):
        theta, v = RNG.uniform(-np.pi, np.pi, 6), RNG.normal(size=6)
        Y = robot.compute_regressor(theta, v)
        for index, value in _jaco2_book_regressor(theta, v).items():
            assert Y[index] == pytest.approx(value, abs=CHECKS["kinematics_oracle"]), index


def test_bad_inputs_raise_model_errors():
    robot = planar4()
    with pytest.raises(ModelError, match=r"shape \(4,\)"):
        robot.compute_jacobian(np.zeros(3))
    with pytest.raises(ModelError, match="no frame 'A9'"):
        robot.compute_position(np.zeros(4), "A9")
    with pytest.raises(ModelError, match="a_hat"):
        robot.compute_estimated_jacobian(np.zeros(4), np.zeros(2))
