"""The claims table: every claim has a verdict; the ones the simulation reproduces are asserted."""

from __future__ import annotations

from problems.claims import CLAIMS, NOT_MEASURABLE, REPRODUCED, evaluate_claims
from problems.suite import loop_solver_name
from qpbench.solvers import get_solver


def test_every_claim_is_data_with_a_measurement_or_a_reason():
    keys = [claim.key for claim in CLAIMS]
    assert len(keys) == len(set(keys))
    for claim in CLAIMS:
        assert claim.section and claim.text and claim.book_value
        assert bool(claim.missing) != bool(claim.scenarios and claim.measure and claim.holds)


def test_unsimulated_claims_are_not_measurable_with_a_reason():
    rows = evaluate_claims(lambda scenario: get_solver("daqp"), tuple(c for c in CLAIMS if c.missing))
    assert rows and all(r["verdict"] == NOT_MEASURABLE and r["reason"] for r in rows)


def test_chapter_4_claims_are_reproduced_with_a_reference_solver():
    claims = tuple(c for c in CLAIMS if c.key.startswith("ch4-"))
    rows = evaluate_claims(lambda scenario: get_solver(loop_solver_name()), claims)
    assert [r["verdict"] for r in rows] == [REPRODUCED] * len(claims), rows
