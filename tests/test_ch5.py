"""Chapter 5 compliance QP: the impedance model is met, walls and corridors bind."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import HalfPlaneObstacle, compute_distances
from qpbench.problems.ch5.compliance import Ch5Inputs, build_ch5_qp
from qpbench.problems.robots import planar4
from qpbench.reference import compute_reference

THETA0 = np.array([1.57, -0.628, -0.524, -0.524])  # Sect. 5.4.2
FORCE = 20.0 * np.array([1.0, -1.0]) / np.sqrt(2.0)
WALL = HalfPlaneObstacle(np.array([-0.05, 0.0]), np.array([1.0, 0.0]))  # Sect. 5.4.3: x = -0.05


def _inputs(theta=THETA0, obstacles=(WALL,), K_p=5000.0, K_d=50.0) -> Ch5Inputs:
    robot = planar4()
    x = robot.compute_position(theta)
    return Ch5Inputs(
        robot,
        theta,
        x + np.array([0.002, -0.001]),
        np.array([0.01, 0.01]),
        FORCE,
        K_p,
        K_d,
        JointLimits.symmetric(4, 3.0, 1.0),
        8.0,
        obstacles,
        0.01,
        ClassK("linear", 200.0),
    )


def test_solution_realises_the_impedance_model():
    inputs = _inputs()
    qp = build_ch5_qp(inputs)
    x_dot = qp.A @ compute_reference(qp).x
    x = inputs.robot.compute_position(inputs.theta)
    # K_d (x_dot - xd_dot) + K_p (x - x_d) = F_d: the environment's spring-damper gives F_d (5.3)
    assert np.allclose(inputs.K_d * (x_dot - inputs.xd_dot) + inputs.K_p * (x - inputs.x_d), inputs.F_d)


def test_half_plane_rows_keep_key_points_off_the_wall():
    robot = planar4()
    theta = np.array([2.2, -0.9, -0.6, -0.5])
    key_points, _ = robot.compute_key_points(theta)
    wall = HalfPlaneObstacle(np.array([key_points[:, 0].min() - 0.011, 0.0]), np.array([1.0, 0.0]))
    qp = build_ch5_qp(_inputs(theta, (wall,)))
    assert np.allclose(compute_distances(key_points, (wall,))[:, 0], key_points[:, 0] - wall.point[0])
    reference = compute_reference(qp)
    assert reference.certified
    rates = -(qp.G @ reference.x)  # d(distance)/dt of each key point
    distances = key_points[:, 0] - wall.point[0] - 0.01
    assert np.all(rates >= -200.0 * distances - 1e-9)  # (5.10): D' >= -k D


def test_corridor_has_two_rows_per_key_point():
    corridor = (
        HalfPlaneObstacle(np.array([0.0, 0.15]), np.array([0.0, -1.0])),
        HalfPlaneObstacle(np.array([0.0, -0.15]), np.array([0.0, 1.0])),
    )
    theta = np.array([0.393, -1.05, 1.57, -0.785])  # Sect. 5.4.5
    qp = build_ch5_qp(_inputs(theta, corridor))
    assert qp.block("obstacle").size == 14 and qp.block("compliance").size == 2


def test_bad_interaction_parameters_raise():
    with pytest.raises(ModelError, match="K_p and K_d"):
        build_ch5_qp(_inputs(K_d=0.0))
