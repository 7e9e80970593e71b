"""Chapter 1: the repeatability QP's optimum is the book's pseudo-inverse command."""

from __future__ import annotations

import numpy as np
import pytest
from oracles import compute_pseudo_inverse_command

from qpbench.exceptions import ModelError
from qpbench.problems.ch1.repeatability import Ch1Inputs, build_ch1_qp, compute_repeatability_weight
from qpbench.problems.robots import planar4
from qpbench.problems.robots.planar4 import NOMINAL_LINK_LENGTHS
from qpbench.reference import compute_reference
from qpbench.tolerances import CHECKS

RNG = np.random.default_rng(5)


@pytest.mark.parametrize("K", [0.0, 3.0, 10.0])
def test_qp_optimum_is_the_pseudo_inverse_command(K):
    robot = planar4()
    theta_ini = np.array([np.pi / 2, -np.pi / 2, 0.0, 0.0])  # Sect. 1.4: x = [0.6, 0.3]
    for _ in range(3):
        inputs = Ch1Inputs(
            robot,
            theta_ini + RNG.normal(0, 0.3, 4),
            theta_ini,
            np.array(NOMINAL_LINK_LENGTHS),
            RNG.normal(0, 0.2, 2),
            K,
        )
        reference = compute_reference(build_ch1_qp(inputs))
        assert reference.certified
        oracle = compute_pseudo_inverse_command(inputs)
        assert np.max(np.abs(reference.x - oracle)) < CHECKS["solver_agreement"]


def test_repeatability_weight_schedule():
    T, K_max = np.pi, 10.0
    assert compute_repeatability_weight(0.2 * T, T, K_max) == 0.0
    assert compute_repeatability_weight(0.5 * T, T, K_max) == pytest.approx(0.0)
    assert compute_repeatability_weight(0.999999 * T, T, K_max) == pytest.approx(K_max, rel=1e-5)
    assert compute_repeatability_weight(2.75 * T, T, K_max) == pytest.approx(K_max * (1 - np.cos(np.pi / 4)))
    with pytest.raises(ModelError):
        compute_repeatability_weight(1.0, 0.0, K_max)
