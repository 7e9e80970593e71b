"""Solution of ``chN-euler-step``: one explicit-Euler step of ``eps xi' = P(K xi + c) - xi``."""

import numpy as np


def euler_step(xi, K, c, lower, upper, tau):
    """``xi + tau (P(K xi + c) - xi)``, ``P`` the projection onto ``[lower, upper]`` (``np.clip``)."""
    return xi + tau * (np.clip(K @ xi + c, lower, upper) - xi)
