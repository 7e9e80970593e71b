"""Reference optimum of a QP: the first high-accuracy answer that passes the high certificate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .certificate import compute_certificate
from .qp import QP
from .solvers import get_solver, reference_backends
from .tolerances import PROFILES

#: Solvers tried for the reference, in order (exact active-set and interior-point first).
REFERENCE_SOLVERS = ("proxqp", "clarabel", "piqp", "daqp", "quadprog", "osqp")


@dataclass(frozen=True)
class Reference:
    """Reference answer of one problem.

    ``x`` is ``None`` when no reference solver found a solution; ``certified`` says whether
    it passes the ``high`` profile (else it is the answer with the smallest KKT residual).
    """

    x: np.ndarray | None
    solver: str
    certified: bool
    status: str


def compute_reference(qp: QP, solvers: tuple[str, ...] = REFERENCE_SOLVERS) -> Reference:
    """Solve ``qp`` at the ``high`` profile with each reference solver until one is certified."""
    profile = PROFILES["high"]
    best, best_error, statuses = None, np.inf, []
    for name in (s for s in solvers if s in reference_backends()):
        result = get_solver(name).solve(qp, profile)
        statuses.append(f"{name}: {result.status.value}")
        if not result.found:
            continue
        cert = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
        if cert.passes(profile):
            return Reference(result.x, name, True, "solved")
        error = max(cert.primal_residual, cert.dual_residual, cert.duality_gap)
        if error < best_error:
            best, best_error = Reference(result.x, name, False, "solved, not certified at high"), error
    return best if best is not None else Reference(None, "", False, "; ".join(statuses) or "no reference solver")
