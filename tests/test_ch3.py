"""Chapter 3 admittance QP on the iiwa: 6-D task, the admittance law along the normal."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.ch3.admittance import Ch3Inputs, build_ch3_qp
from qpbench.problems.robots import iiwa
from qpbench.problems.robots.iiwa import NOMINAL_PARAMETERS
from qpbench.reference import compute_reference

THETA0 = np.array([0, np.pi / 3, 0, np.pi / 3, 0, np.pi / 3, 0])  # touches z = 0.094 (SPEC 3)
NORMAL = np.array([0.0, 0.0, 1.0])


def _inputs(a_hat=None, **changes) -> Ch3Inputs:
    robot = iiwa()
    placement = robot.compute_placement(THETA0)
    inputs = Ch3Inputs(
        robot,
        THETA0,
        robot.true_parameters if a_hat is None else a_hat,
        placement.translation,
        placement.rotation,
        placement.translation + np.array([0.01, 0.0, 0.0]),
        np.array([0.0, 0.02, 0.0]),
        placement.rotation,
        NORMAL,
        20.0,
        5000.0,
        20.0,
        JointLimits.symmetric(7, 2.9, 2.0),
        8.0,
    )
    return Ch3Inputs(**{**inputs.__dict__, **changes})


def test_qp_is_six_rows_on_seven_joints_and_realises_the_admittance_law():
    inputs = _inputs()
    qp = build_ch3_qp(inputs)
    assert qp.n == 7 and qp.block("admittance").size == 6
    x = compute_reference(qp).x
    velocity = qp.A @ x
    # along the normal: K_d (z' - zd') + K_p (z - z_d) = -F_d (pressing), (3.4) with (3.9)
    assert inputs.K_d * (velocity[2] - inputs.xd_dot[2]) + inputs.K_p * (inputs.x[2] - inputs.x_d[2]) == pytest.approx(
        -20.0
    )
    assert velocity[0] == pytest.approx(8.0 * 0.01)  # tangential position feedback
    assert np.allclose(velocity[3:], 0.0, atol=1e-9)  # orientation held


def test_estimated_lengths_change_only_the_linear_rows():
    qp_true = build_ch3_qp(_inputs())
    qp_hat = build_ch3_qp(_inputs(NOMINAL_PARAMETERS))
    assert np.allclose(qp_true.A[3:], qp_hat.A[3:]) and not np.allclose(qp_true.A[:3], qp_hat.A[:3])


def test_bad_interaction_parameters_raise():
    with pytest.raises(ModelError, match="K_p and K_d"):
        build_ch3_qp(_inputs(K_p=-1.0))


def test_position_only_task_has_three_rows_and_jmpi_is_the_pseudo_inverse():
    from qpbench.solvers import get_solver
    from qpbench.tolerances import PROFILES

    qp = build_ch3_qp(_inputs(orientation=False))
    assert qp.block("admittance").size == 3
    x = get_solver("jmpi").solve(qp, PROFILES["mid"]).x
    assert np.allclose(x, np.linalg.pinv(qp.A) @ qp.b, atol=1e-12)


def test_adaptation_moves_the_estimates_toward_the_true_interaction():
    """(3.11c) with eta along the inward normal: F = W^T eta, so K_p_hat climbs from 4500 toward 5000."""
    from qpbench.problems.book import get_scenario
    from qpbench.problems.loop.simulation import simulate
    from qpbench.solvers import get_solver
    from qpbench.tolerances import PROFILES

    trajectory = simulate(get_scenario("ch3-fixed-points", duration=2.0), get_solver("daqp"), PROFILES["mid"])
    K_p_hat, force_error = trajectory.measures["K_p_hat"], trajectory.measures["force_error"]
    settled = trajectory.t > 1.0
    assert 4500.0 < K_p_hat[settled][0] < K_p_hat[-1] < 5000.0
    assert np.all(np.diff(force_error[settled]) < 0)
