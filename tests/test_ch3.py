"""Chapter 3 admittance QP on the iiwa: 6-D task, the admittance law along the normal."""

from __future__ import annotations

import numpy as np
import pytest

from problems.ch3_admittance import Ch3Inputs, build_ch3_qp
from problems.limits import JointLimits
from problems.robots import iiwa
from problems.robots.iiwa import NOMINAL_PARAMETERS
from qpbench.exceptions import ModelError
from qpbench.reference import compute_reference

THETA0 = np.array([0, np.pi / 3, 0, np.pi / 3, 0, np.pi / 3, 0])  # touches z = 0.094 (SPEC 3)
NORMAL = np.array([0.0, 0.0, 1.0])


def _inputs(a_hat=None, **changes) -> Ch3Inputs:
    robot = iiwa()
    placement = robot.compute_placement(THETA0)
    inputs = Ch3Inputs(
        robot, THETA0, robot.true_parameters if a_hat is None else a_hat, placement.translation, placement.rotation,
        placement.translation + np.array([0.01, 0.0, 0.0]), np.array([0.0, 0.02, 0.0]), placement.rotation,
        NORMAL, 20.0, 5000.0, 20.0, JointLimits.symmetric(7, 2.9, 2.0), 8.0,
    )
    return Ch3Inputs(**{**inputs.__dict__, **changes})


def test_qp_is_six_rows_on_seven_joints_and_realises_the_admittance_law():
    inputs = _inputs()
    qp = build_ch3_qp(inputs)
    assert qp.n == 7 and qp.block("admittance").size == 6
    x = compute_reference(qp).x
    velocity = qp.A @ x
    # along the normal: K_d (z' - zd') + K_p (z - z_d) = -F_d (pressing), (3.4) with (3.9)
    assert inputs.K_d * (velocity[2] - inputs.xd_dot[2]) + inputs.K_p * (inputs.x[2] - inputs.x_d[2]) == pytest.approx(-20.0)
    assert velocity[0] == pytest.approx(8.0 * 0.01)  # tangential position feedback
    assert np.allclose(velocity[3:], 0.0, atol=1e-9)  # orientation held


def test_estimated_lengths_change_only_the_linear_rows():
    qp_true = build_ch3_qp(_inputs())
    qp_hat = build_ch3_qp(_inputs(NOMINAL_PARAMETERS))
    assert np.allclose(qp_true.A[3:], qp_hat.A[3:]) and not np.allclose(qp_true.A[:3], qp_hat.A[:3])


def test_bad_interaction_parameters_raise():
    with pytest.raises(ModelError, match="K_p and K_d"):
        build_ch3_qp(_inputs(K_p=-1.0))
