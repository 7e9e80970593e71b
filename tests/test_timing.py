"""Timing measures a reader can trust: performance profiles, means over shared problems, failures listed."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from qpbench.timing import (
    compare_runs,
    environment_differences,
    incorrect_answers,
    network_standing,
    performance_profiles,
    shared_means,
    size_exponents,
)


def rows(*answers: tuple[str, str, float, str]) -> pd.DataFrame:
    """A run's rows at the mid profile: (problem, solver, wall time in s, outcome) each."""
    table = []
    for problem, solver, seconds, outcome in answers:
        table.append(
            {
                "problem": problem,
                "chapter": 4,
                "solver": solver,
                "profile": "mid",
                "wall_time": seconds,
                "status": {"correct": "solved", "wrong": "solved", "infeasible": "primal_infeasible"}.get(
                    outcome, "unsupported" if outcome == "unsupported" else "max_iter"
                ),
                "reason": "" if outcome != "none" else "iteration limit",
                "certified": outcome == "correct",
                "failed_fields": "primal_residual" if outcome == "wrong" else "",
                "reference_certified": True,
                "primal_feasible": True,
                "convex": True,
                "unique_optimum": True,
            }
        )
    return pd.DataFrame(table)


RUN = rows(
    ("p1", "fast", 1e-5, "correct"),
    ("p1", "slow", 4e-5, "correct"),
    ("p1", "own", 2e-5, "correct"),
    ("p2", "fast", 2e-5, "none"),
    ("p2", "slow", 2e-5, "correct"),
    ("p2", "own", 1e-5, "unsupported"),
    ("p3", "fast", 1e-5, "correct"),
    ("p3", "slow", 1e-4, "infeasible"),
    ("p3", "own", 1e-5, "unsupported"),
    ("p4", "fast", 1e-5, "correct"),
    ("p4", "slow", 1e-5, "correct"),
    ("p4", "own", 1e-5, "wrong"),
)


def test_a_performance_profile_counts_correct_answers_within_tau_of_the_fastest():
    profiles = performance_profiles(RUN, "mid")
    taus, fractions = profiles["fast"]
    assert taus.tolist() == [1.0, 1.0, 1.0] and fractions.tolist() == [0.25, 0.5, 0.75]  # p2 never reached
    taus, fractions = profiles["slow"]
    assert taus.tolist() == [1.0, 1.0, 4.0] and fractions[-1] == 0.75  # p3 claimed infeasible: never
    taus, fractions = profiles["own"]
    assert taus.tolist() == [2.0] and fractions.tolist() == [0.5]  # of the 2 problems it applies to


def test_the_shared_mean_compares_speed_where_everyone_answered_and_leaves_out_partial_solvers():
    means = shared_means(RUN).set_index("solver")
    assert means.loc["fast", "shared_problems"] == 2  # p1 and p4: both compared solvers correct
    assert means.loc["fast", "gm_time_shared"] == 1.0
    assert means.loc["slow", "gm_time_shared"] == pytest.approx(2.0)  # sqrt(4 * 1)
    assert not means.loc["own", "compared"] and np.isnan(means.loc["own", "gm_time_shared"])


def test_every_answer_that_is_not_correct_is_listed_with_why():
    table = incorrect_answers(RUN)
    assert table[["problem", "solver", "outcome"]].values.tolist() == [
        ["p2", "fast", "no_answer"],
        ["p3", "slow", "wrong"],
        ["p4", "own", "wrong"],
    ]
    why = dict(zip(table["solver"], table["why"]))
    assert why == {
        "fast": "iteration limit",
        "slow": "claims infeasible; qpbench's LP check finds it feasible",
        "own": "certificate fails: primal_residual",
    }


def test_two_runs_compare_on_the_problems_both_answered_correctly():
    later = RUN.assign(wall_time=RUN["wall_time"] * 2.0)
    later.loc[(later["problem"] == "p1") & (later["solver"] == "slow"), "certified"] = False  # now wrong
    table = compare_runs(RUN, later).set_index("solver")
    assert table.loc["fast", "shared"] == 3 and table.loc["fast", "gm_ratio"] == pytest.approx(2.0)
    assert table.loc["slow", "shared"] == 2  # p2, p4: p1 no longer correct, p3 never was
    assert table.loc["slow", "median_ratio"] == pytest.approx(2.0)


def test_what_differs_between_two_machines_is_said_line_by_line():
    before = {"cpu": "AMD EPYC", "cores": 2, "commit": "a", "packages": {"daqp": "0.11.0", "osqp": "1.1.3"}}
    after = {"cpu": "Intel Xeon", "cores": 2, "commit": "a", "packages": {"daqp": "0.12.0", "osqp": "1.1.3"}}
    assert environment_differences(before, after) == ["cpu: AMD EPYC -> Intel Xeon", "daqp: 0.11.0 -> 0.12.0"]
    assert environment_differences(before, before) == []


def test_the_size_exponent_is_the_slope_of_time_against_size_in_logs():
    sizes = np.array([10.0, 100.0, 1000.0])
    frame = pd.concat(
        [
            rows(*((f"p{k}", solver, 1e-6 * size**power, "correct") for k, size in enumerate(sizes)))
            for solver, power in (("linear", 1.0), ("square", 2.0))
        ]  # fmt: skip
    )
    frame["n"], frame["n_eq"], frame["n_ineq"] = np.tile(sizes, 2).astype(int), 0, 0
    table = size_exponents(frame, "mid").set_index("solver")
    assert table.loc["linear", "exponent"] == pytest.approx(1.0) and table.loc["square", "exponent"] == pytest.approx(
        2.0
    )
    assert table.loc["square", "largest"] == 1000 and table.loc["square", "answers"] == 3


def test_an_iterations_profile_holds_only_the_solvers_that_count_them():
    frame = RUN.assign(iterations=np.where(RUN["solver"] == "slow", np.nan, 5.0))
    assert set(performance_profiles(frame, "mid", "iterations")) == {"fast", "own"}


def test_the_networks_standing_counts_their_answers_outside_the_book_only():
    sizes = {"p1": 10, "p2": 100, "p3": 1000}
    frame = rows(
        ("p1", "rnn-a", 1e-5, "correct"),
        ("p2", "rnn-a", 1e-3, "correct"),
        ("p3", "rnn-a", 1.0, "none"),
        ("p1", "daqp", 1e-5, "correct"),
        ("p2", "daqp", 1e-4, "correct"),
        ("p3", "daqp", 1e-3, "correct"),
        ("b1", "rnn-a", 1e-5, "wrong"),  # a problem of the book: not counted
    )
    frame["chapter"] = [None] * 6 + [4]
    frame["n"], frame["n_eq"], frame["n_ineq"] = [sizes.get(p, 5) for p in frame["problem"]], 0, 0
    table = network_standing(frame)
    assert list(table["solver"]) == ["rnn-a"]
    row = table.iloc[0]
    assert (row["problems"], row["correct"], row["wrong"], row["no_answer"]) == (3, 2, 0, 1)
    assert row["largest_correct"] == 100 and row["correct_problems"] == "p1, p2"
    assert row["exponent"] == pytest.approx(2.0)


def test_a_profile_with_no_correct_answer_has_empty_profiles_in_time_and_iterations():
    frame = rows(("p1", "a", 1e-5, "wrong"), ("p1", "b", 1e-5, "none")).assign(iterations=[3.0, np.nan])
    for metric in ("wall_time", "iterations"):
        profiles = performance_profiles(frame, "mid", metric)
        assert all(len(reached) == 0 for reached, _ in profiles.values()), metric
