"""The book's numeric claims, evaluated: run the scenarios they need, measure, give a verdict.

The claims themselves are data in each chapter's record (:attr:`Chapter.claims
<qpbench.problems.chapter.record.Chapter.claims>`, built from :class:`~qpbench.problems.chapter.claim.Claim`).
A claim whose experiment qpbench does not simulate yet is reported ``not measurable``, with the
reason; one measured but off the book's value is ``not reproduced``, with the numbers and what
qpbench found behind it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from qpbench.problems.book import CHAPTERS, get_scenario
from qpbench.problems.chapter.claim import Claim
from qpbench.problems.loop.simulation import fixed_controller, simulate
from qpbench.progress import progress_bar
from qpbench.tolerances import PROFILES

#: Verdicts.
REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE = "reproduced", "not reproduced", "not measurable"

#: Every chapter's claims, in the book's order.
CLAIMS: tuple[Claim, ...] = tuple(claim for chapter in CHAPTERS for claim in chapter.claims)


def evaluate_claims(make_solver: Callable, claims: tuple[Claim, ...] = CLAIMS, runs: dict | None = None) -> list[dict]:
    """Run the scenarios the claims need (each once) with ``make_solver(scenario)`` in the loop.

    Returns one row per claim: key, section, claim, book value, measured value, verdict, reason.
    ``runs``, if given, receives ``{scenario: (trajectory, scenario object)}`` (for figures), and
    scenarios already in it are not run again.
    """
    runs = {} if runs is None else runs
    rows = []
    for claim in progress_bar(claims, desc="qpbench claims", unit="claim"):
        row = {
            "claim": claim.key,
            "section": claim.section,
            "text": claim.text,
            "quantity": claim.quantity,
            "book": claim.book_value,
            "measured": np.nan,
        }
        if claim.missing:
            rows.append({**row, "verdict": NOT_MEASURABLE, "reason": claim.missing})
            continue
        for name in claim.scenarios:
            if name not in runs:
                scenario = get_scenario(name)
                solver = fixed_controller(scenario) or make_solver(scenario)
                runs[name] = (simulate(scenario, solver, PROFILES["mid"]), scenario)
        diverged = [f"{name} {runs[name][0].divergence}" for name in claim.scenarios if runs[name][0].divergence]
        try:
            value = claim.measure(runs)
        except (ValueError, IndexError, KeyError):
            if not diverged:
                raise
            value = np.nan  # a loop that stopped early may lack what the claim reads
        failed = sum(runs[name][0].failures for name in claim.scenarios)
        holds = not diverged and np.isfinite(value) and claim.holds(value)  # a diverged loop reproduces nothing
        verdict = REPRODUCED if holds else NOT_REPRODUCED
        reasons = [*diverged, f"{failed} failed ticks (least-violation fallback)"] if failed else list(diverged)
        if np.isnan(value) and not diverged:
            reasons.append("undefined: the baseline run is zero (no contact force ever built up)")
        elif np.isinf(value):
            reasons.append("never settles within the run")
        if verdict == NOT_REPRODUCED and claim.note:
            reasons.append(claim.note)
        reason = "; ".join(reasons)
        rows.append({**row, "measured": value, "verdict": verdict, "reason": reason})
    return rows
