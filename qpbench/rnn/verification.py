"""Does each network reach the reference optimum? Verdicts per chapter suite, from running it."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
import pandas as pd

from qpbench.certificate import compute_certificate
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.result import SolveStatus
from qpbench.tolerances import CHECKS, PROFILES

from .equilibration import equilibrate
from .static import RNNSolver
from .variants import VARIANTS

#: Verdicts, in the order the summary reports them.
VERDICTS = (
    "converges to the reference optimum",
    "converges to another optimum",  # certified at high, same objective: the optimum is not unique
    "converges elsewhere",
    "does not converge within budget",
    "diverges",
    "undefined at the start",
    "not applicable",
)


@dataclass(frozen=True)
class Verdict:
    """What one network did on one problem."""

    problem: str
    variant: str
    verdict: str
    primal_distance: float
    steps: int | None
    time_eps: float
    certified_high: bool
    reason: str


def judge(
    variant: str, qp: QP, x_ref: np.ndarray, tolerance: float = CHECKS["rnn_primal_distance"], method: str = "euler"
) -> Verdict:
    """Run ``variant`` cold at the ``high`` profile and classify what it converged to.

    ``converges to the reference optimum`` means the network reached an equilibrium whose
    ``x`` is within ``tolerance`` (max-norm, rad/s) of the reference optimum; ``converges to
    another optimum`` that its answer is certified at ``high`` with the reference's objective
    (a merely PSD ``P`` has a set of optima).
    """
    result = RNNSolver(variant, method=method).solve(qp, PROFILES["high"])
    steps = result.iterations
    time_eps = float(result.extras.get("time_eps", np.nan))
    distance, certified = np.nan, False
    if result.status is SolveStatus.UNSUPPORTED:
        verdict = "not applicable"
    elif result.status is SolveStatus.DIVERGED:
        verdict = "undefined at the start" if (steps or 0) <= 1 else "diverges"
    elif result.status in (SolveStatus.SOLVED, SolveStatus.INACCURATE) and result.x is not None:  # an equilibrium
        distance = float(np.max(np.abs(result.x - x_ref)))
        cert = compute_certificate(qp, result.x, result.y, result.z, result.z_box, x_ref=x_ref)
        certified = cert.passes(PROFILES["high"])
        if distance <= tolerance:
            verdict = VERDICTS[0]
        elif certified and cert.objective_gap is not None and abs(cert.objective_gap) <= tolerance:
            verdict = "converges to another optimum"
        else:
            verdict = "converges elsewhere"
    else:
        verdict = "does not converge within budget"
    return Verdict(qp.problem_id, variant, verdict, distance, steps, time_eps, certified, result.reason)


def verify(problems: list[QP], variants: list[str], method: str = "euler") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-problem verdicts and the per-(chapter, variant) summary on the feasible problems.

    ``method`` integrates the networks (``euler`` as the book's simulations, or ``lsoda``
    to tell a network that cannot converge from one that is only too stiff for Euler).
    An equilibrated variant is judged on the equilibrated copy of each problem, against that
    copy's reference optimum (same minimizer set; certified with the copy's scaling).
    """
    rows = []
    for original in progress_bar(problems, desc="qpbench verify-rnn", unit="problem"):
        copies = {False: original, True: equilibrate(original)[0]}
        references = {}
        for variant in variants:
            scaled = VARIANTS[variant].equilibrated if variant in VARIANTS else False
            qp = copies[scaled]
            if scaled not in references:
                references[scaled] = compute_reference(qp)
            x_ref = references[scaled].x
            if not references[scaled].certified or x_ref is None:
                continue  # infeasible (or uncertifiable) instances have no optimum to reach
            verdict = judge(variant, qp, x_ref, method=method)
            rows.append({"chapter": qp.metadata.chapter, **verdict.__dict__})
    detail = pd.DataFrame(rows)
    return detail, summarize_verdicts(detail)


def summarize_verdicts(detail: pd.DataFrame) -> pd.DataFrame:
    """Per (chapter, network): the most common verdict and its counts, from :func:`verify`'s rows."""
    summary: list[dict] = []
    if detail.empty:
        return pd.DataFrame(summary)
    for (chapter, variant), group in detail.groupby(["chapter", "variant"], sort=True):
        counts = Counter(group["verdict"])
        if counts["not applicable"] == len(group):
            continue
        main = max(VERDICTS, key=lambda v: (counts[v], -VERDICTS.index(v)))
        summary.append(
            {
                "chapter": chapter,
                "variant": variant,
                "verdict": main,
                "problems": len(group),
                "at_optimum": counts[VERDICTS[0]],
                "max_primal_distance": group["primal_distance"].max(),
                "certified_high": int(group["certified_high"].sum()),
                "median_steps": group["steps"].median(),
                "median_time_eps": group["time_eps"].median(),
            }
        )
    return pd.DataFrame(summary)
