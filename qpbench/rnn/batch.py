"""Batch mode: advance many same-shape networks at once in one compiled call."""

from __future__ import annotations

import numpy as np

from qpbench.exceptions import ProblemError
from qpbench.qp import QP

from . import kernels
from .integrators import OUTCOMES
from .network import AffineNetwork, stable_step
from .variants import VARIANTS


def solve_batch(
    problems: list[QP], variant: str = "rnn-generic", tol: float = 1e-6, max_steps: int = 100_000, rk4: bool = False
) -> tuple[list[AffineNetwork], np.ndarray, list[str], np.ndarray]:
    """Integrate ``variant`` cold on every problem (same sizes) until its natural residual is ``<= tol``.

    Returns the networks, the final states ``(B, N)``, each outcome and each step count.

    Raises
    ------
    ProblemError
        If the problems do not all have the same sizes (n, equality and inequality rows).
    """
    networks = [VARIANTS[variant].build(qp) for qp in problems]
    shapes = {(net.n, net.n_eq, net.n_ineq) for net in networks}
    if len(shapes) != 1:
        raise ProblemError("problems", f"batch mode needs same-shape problems, got shapes {sorted(shapes)}")
    has_W = networks[0].W is not None
    N, B = networks[0].size, len(networks)
    W = np.stack([net.W for net in networks if net.W is not None]) if has_W else np.zeros((B, 0, 0))
    xi = np.stack([net.initial_state() for net in networks])
    tau = np.array([stable_step(net) for net in networks])
    outcome, steps, residual = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64), np.zeros(B)
    kernels.run_batch(
        np.stack([net.K for net in networks]),
        np.stack([net.c for net in networks]),
        np.stack([net.lower for net in networks]),
        np.stack([net.upper for net in networks]),
        W,
        has_W,
        xi,
        tau,
        max_steps,
        tol,
        rk4,
        outcome,
        steps,
        residual,
    )
    return networks, xi.reshape(B, N), [OUTCOMES[int(o)] for o in outcome], steps
