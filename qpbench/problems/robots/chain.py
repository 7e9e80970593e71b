"""N-link chains for size scaling (``n = 4 ... 50``): planar, and spatial with twisted joints.

Both are DH arms of ``n`` equal links of total length 1 m with a key point at the middle of
every link. The planar chain's task is (x, y) (m = 2); the spatial one alternates the joint
twist ``alpha = +-pi/2`` and its task is the 3-D position (m = 3).
"""

from __future__ import annotations

import numpy as np

from qpbench.exceptions import ModelError
from qpbench.problems.robots.dh import DHTable, KeyPoint
from qpbench.problems.robots.robot import Robot

#: Sizes the scaling family uses.
SIZES = (4, 7, 12, 25, 50)


def chain(n: int, spatial: bool = False) -> Robot:
    """The chain of ``n`` links (module docstring); named ``chainN`` or ``spatial-chainN``."""
    if not 2 <= n <= 200:
        raise ModelError(f"a chain needs 2 to 200 links, got {n}")
    length = 1.0 / n
    if spatial:
        alpha = tuple((np.pi / 2 if i % 2 == 0 else -np.pi / 2) if i < n - 1 else 0.0 for i in range(n))
        dh = DHTable(a=(length,) * n, d=(0.0,) * n, alpha=alpha, offset=(0.0,) * n)
    else:
        dh = DHTable(a=(length,) * n, d=(0.0,) * n, alpha=(0.0,) * n, offset=(0.0,) * n)
    key_points = tuple(KeyPoint(f"K{i}", i, 0.5) for i in range(1, n + 1))
    name = f"{'spatial-' if spatial else ''}chain{n}"
    return Robot(name, dh, task_axes=(0, 1, 2) if spatial else (0, 1), key_points=key_points)
