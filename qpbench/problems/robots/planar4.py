"""Planar 4-link arm of chapters 1, 4, 5, 6 (SPEC Sect. 3).

Link lengths ``[0.3, 0.3, 0.15, 0.15]`` m, all ``d = alpha = 0``; task space (x, y), m = 2.
Key points (Fig. 4.2): A1, A3, A5, A7 at the link centres, A2, A4, A6 at joints 2-4.
"""

from __future__ import annotations

from qpbench.problems.robots.dh import DHTable, KeyPoint
from qpbench.problems.robots.robot import LengthParameter, Robot

LINK_LENGTHS = (0.3, 0.3, 0.15, 0.15)
#: Chapter 1's nominal estimate of the link lengths (m).
NOMINAL_LINK_LENGTHS = (0.25, 0.25, 0.12, 0.18)

KEY_POINTS = (
    KeyPoint("A1", 1, 0.5),
    KeyPoint("A2", 2, 0.0),
    KeyPoint("A3", 2, 0.5),
    KeyPoint("A4", 3, 0.0),
    KeyPoint("A5", 3, 0.5),
    KeyPoint("A6", 4, 0.0),
    KeyPoint("A7", 4, 0.5),
)


def planar4(link_lengths: tuple[float, ...] = LINK_LENGTHS) -> Robot:
    """The planar 4-link arm with key points A1-A7 and uncertain lengths ``a_1 ... a_4``."""
    dh = DHTable(a=tuple(link_lengths), d=(0.0,) * 4, alpha=(0.0,) * 4, offset=(0.0,) * 4)
    parameters = tuple(LengthParameter("a", i) for i in range(4))
    return Robot("planar4", dh, task_axes=(0, 1), key_points=KEY_POINTS, parameters=parameters)
