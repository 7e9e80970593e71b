"""KUKA LBR iiwa, 7 DOF, of chapter 3 (Fig. 3.3); position + orientation task (m = 6)."""

from __future__ import annotations

import numpy as np

from qpbench.problems.robots.dh import DHTable
from qpbench.problems.robots.robot import LengthParameter, Robot

DH = DHTable(
    a=(0.0,) * 7,
    d=(0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.276),
    alpha=(-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0),
    offset=(0.0,) * 7,
)

#: Uncertain lengths a_k = [d1, d3, d5, d7] (chapter 3).
PARAMETERS = tuple(LengthParameter("d", i) for i in (0, 2, 4, 6))
NOMINAL_PARAMETERS = np.array([0.36, 0.4, 0.42, 0.25])


def iiwa() -> Robot:
    """The iiwa arm; its task rows here are the 3-D position (orientation comes with chapter 3)."""
    return Robot("iiwa", DH, task_axes=(0, 1, 2), parameters=PARAMETERS)
