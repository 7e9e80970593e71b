"""The claims table: every claim has a verdict; the ones the simulation reproduces are asserted."""

from __future__ import annotations

from qpbench.problems.chapter.sampling import loop_solver_name
from qpbench.problems.experiments.claims import CLAIMS, NOT_MEASURABLE, REPRODUCED, Claim, evaluate_claims
from qpbench.solvers import get_solver


def test_every_claim_is_data_with_a_measurement_or_a_reason():
    keys = [claim.key for claim in CLAIMS]
    assert len(keys) == len(set(keys))
    for claim in CLAIMS:
        assert claim.section and claim.text and claim.book_value
        assert bool(claim.missing) != bool(claim.scenarios and claim.measure and claim.holds)


def test_a_claim_without_its_experiment_is_not_measurable_with_the_reason():
    claim = Claim("ch9-x", "9.9", "a claim", "a quantity", "1", missing="the experiment is not simulated")
    rows = evaluate_claims(lambda scenario: get_solver("daqp"), (claim,))
    assert rows[0]["verdict"] == NOT_MEASURABLE and rows[0]["reason"] == "the experiment is not simulated"


def test_claims_the_simulation_reproduces_are_reproduced_with_a_reference_solver():
    claims = tuple(
        c
        for c in CLAIMS
        if c.key
        in (
            "ch1-error-corrected",
            "ch1-repeat-corrected",
            "ch2-fixed-point-settling",
            "ch3-limits",
            "ch3-comparison-limits",
            "ch4-steady-error",
            "ch4-distance",
            "ch5-distance",
            "ch5-force",
            "ch6-fixed-point-torque",
            "ch6-fixed-point-torque-baseline",
        )
    )
    rows = evaluate_claims(lambda scenario: get_solver(loop_solver_name()), claims)
    assert [r["verdict"] for r in rows] == [REPRODUCED] * len(claims), rows


def test_every_scenario_runs_a_second_with_a_reference_solver():
    """Every experiment of SCENARIOS builds its QPs and completes (short runs)."""
    from qpbench.problems.book import SCENARIOS, get_scenario
    from qpbench.problems.loop.simulation import simulate
    from qpbench.tolerances import PROFILES

    for name in SCENARIOS:
        scenario = get_scenario(name, duration=0.2)
        trajectory = simulate(scenario, get_solver(loop_solver_name()), PROFILES["mid"])
        assert len(trajectory.t) == round(0.2 / scenario.dt) and "tracking_error" in trajectory.measures, name


def test_each_chapter_owns_its_claims_and_their_scenarios():
    from qpbench.problems.book import CHAPTERS

    keys = [claim.key for claim in CLAIMS]
    assert len(keys) == len(set(keys)) == 27
    for chapter in CHAPTERS:
        for claim in chapter.claims:
            assert claim.key.startswith(f"ch{chapter.number}-")
            assert set(claim.scenarios) <= set(chapter.scenarios), claim.key  # one chapter file holds it all


def test_an_unknown_claim_is_one_error_line(capsys):
    from qpbench.cli import main

    assert main(["claims", "--claim", "ch9-nothing", "-q"]) == 2
    assert "unknown claim(s) ['ch9-nothing'], expected some of ['ch1-error'" in capsys.readouterr().err
