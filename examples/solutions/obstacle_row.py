"""Solution of ``ch4-obstacle-row``: the row of (4.9) for one key point and one obstacle point."""

import numpy as np


def obstacle_row(A, J_A, O, d, g):
    """``(-u^T J_A, sgn(D) g(|D|))`` with ``u = (A - O)/|AO|`` and ``D = |AO| - d``, book (4.7)-(4.9)."""
    distance = np.linalg.norm(A - O)
    u = (A - O) / distance
    return -u @ J_A, g.signed(distance - d)
