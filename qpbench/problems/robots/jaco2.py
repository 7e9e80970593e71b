"""Kinova JACO2, 6 DOF, of chapter 2 (Table 2.1), position task (m = 3)."""

from __future__ import annotations

import numpy as np

from qpbench.problems.robots.dh import DHTable
from qpbench.problems.robots.robot import LengthParameter, Robot

DH = DHTable(
    a=(0.0, 0.41, 0.0, 0.0, 0.0, 0.0),
    d=(0.2755, 0.0, -0.0098, -0.2501, -0.0856, -0.2028),
    alpha=(np.pi / 2, np.pi, np.pi / 2, np.pi / 3, np.pi / 3, np.pi),
    offset=(0.0, np.pi / 2, -np.pi / 2, 0.0, np.pi, -np.pi / 2),
)

#: Uncertain lengths a_k = [d1, a2, d3, d4, d5, d6] (Sect. 2.4.1).
PARAMETERS = (
    LengthParameter("d", 0),
    LengthParameter("a", 1),
    LengthParameter("d", 2),
    LengthParameter("d", 3),
    LengthParameter("d", 4),
    LengthParameter("d", 5),
)

#: Nominal estimate a_k(0) (m), Sect. 2.4.1.
NOMINAL_PARAMETERS = np.array([0.25, 0.2, 0.0, -0.2, -0.1, -0.2])


def jaco2() -> Robot:
    """The JACO2 arm with its true DH lengths and the uncertain parameters of chapter 2."""
    return Robot("jaco2", DH, task_axes=(0, 1, 2), parameters=PARAMETERS)
