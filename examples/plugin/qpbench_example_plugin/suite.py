"""``example-equality``: seeded minimum-norm problems ``min 1/2 |x|^2 s.t. J x = v``.

Importing this module registers the suite (entry point ``qpbench.suites``); qpbench builds it
on first use and caches it. ``J`` is a random 3 x 7 matrix standing in for a Jacobian.
"""

from __future__ import annotations

import numpy as np

from qpbench.qp import QP, Metadata
from qpbench.suites import register_suite


def build_suite(count: int = 5, seed: int = 7) -> list[QP]:
    """``count`` problems with n = 7 joints and 3 task rows."""
    rng = np.random.default_rng(seed)
    problems = []
    for i in range(count):
        J, v = rng.standard_normal((3, 7)), rng.standard_normal(3)
        problems.append(
            QP(
                np.eye(7),
                np.zeros(7),
                A=J,
                b=v,
                metadata=Metadata(problem_id=f"example-mvn-{i}", description="random minimum norm"),
            )
        )
    return problems


register_suite("example-equality", build_suite)
