"""Batch mode: advance many same-shape networks at once in one compiled call.

:func:`solve_batch` integrates a variant's Euler network (built in Python) on each problem;
:func:`solve_batch_anderson` cold-solves them as the Anderson solvers do, built, iterated and
certified in compiled code, the problems spread over the cores.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.certificate import kernel_arrays
from qpbench.exceptions import ProblemError
from qpbench.qp import QP
from qpbench.tolerances import Profile

from . import compiled, kernels
from .integrators import OUTCOMES
from .network import MAX_STEP, AffineNetwork, stable_step
from .static import TIGHTENING, Budget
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


@dataclass(frozen=True)
class BatchSolves:
    """What :func:`solve_batch_anderson` gives for each problem of the batch, in order."""

    states: np.ndarray  # (B, N): each network's final state, its first n entries the answer's x
    outcomes: list[str]  # converged, budget, diverged, or not applicable
    steps: np.ndarray  # evaluations of the map
    rejected: np.ndarray  # mixed steps the Anderson safeguard refused or undid
    certified: np.ndarray  # whether the certificate passes the profile (convexity apart)


def solve_batch_anderson(
    problems: list[QP], variant: str, profile: Profile, budget: Budget | None = None
) -> BatchSolves:
    """Cold-solve every problem as ``RNNSolver(variant, method="anderson")`` does, in one parallel
    compiled call (:func:`~qpbench.rnn.compiled.solve_batch`): the same network, step, budget,
    natural-residual targets and certificate, without a Python object per problem.

    Raises
    ------
    ProblemError
        If the variant has no array form of its own QP (or is equilibrated), or the problems do not
        share their sizes and block layout.
    """
    budget = budget or Budget()
    form = VARIANTS[variant].array_form
    if form is None or VARIANTS[variant].equilibrated:
        raise ProblemError("variant", f"{variant} has no array form of its own QP: its batch cannot be compiled")
    arrays = [kernel_arrays(qp) for qp in problems]
    # The block stops as bytes and the stacks by np.array: this preparation is part of the batch's time
    # (with np.stack and tuples of the stops it was some 7 us a problem, as much as the kernel's work).
    layouts = {
        (qp.n, qp.n_eq, qp.n_ineq, qp.lb is not None, a[8].tobytes(), a[9].tobytes()) for qp, a in zip(problems, arrays)
    }
    if len(layouts) != 1:
        raise ProblemError("problems", f"a batch needs one size and block layout, got {len(layouts)}")
    B, N = len(problems), problems[0].n + problems[0].n_eq + problems[0].n_ineq
    outcome, steps, rejected = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64)
    passed = np.zeros(B, dtype=np.bool_)
    stacked = [np.array([a[k] for a in arrays]) for k in range(8)]
    compiled.solve_batch(
        form.form, form.has_W, form.y_sign, *stacked, arrays[0][8], arrays[0][9],
        np.array([qp.P_norm for qp in problems]), compiled.limits_of(profile), profile.eps_rel,
        np.array(TIGHTENING) * profile.primal, budget.max_steps, budget.max_time_eps, MAX_STEP,
        states := np.zeros((B, N)), outcome, steps, rejected, passed,
    )  # fmt: skip
    names = {**OUTCOMES, compiled.NOT_APPLICABLE: "not applicable"}
    return BatchSolves(states, [names[int(o)] for o in outcome], steps, rejected, passed)
