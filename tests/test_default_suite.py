"""The default suite and the closed loop it is harvested from (book Sect. 4.4.2)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from qpbench.problems.book import CHAPTERS
from qpbench.problems.chapter.sampling import classify_active_set
from qpbench.suites import load_suite
from qpbench.tolerances import CHECKS


def test_ch4_single_obstacle_reproduces_the_book(ch4_trajectory):
    """Sect. 4.4.2: distance held at d = 0.1 m, steady tracking error < 1e-4 m (t > 5 s)."""
    trajectory = ch4_trajectory
    assert trajectory.failures == 0
    distance = trajectory.measures["min_distance"]
    assert distance.min() >= 0.1 - CHECKS["ch4_distance_dip"]
    assert np.mean(np.abs(distance - 0.1) < 1e-3) > 0.2  # the distance is held at d for a while
    steady = trajectory.measures["tracking_error"][trajectory.t > 5.0]
    assert steady.max() < CHECKS["ch4_steady_tracking_error"]


def test_suite_is_deterministic_and_cached(default_suite):
    rebuilt = load_suite("default", use_cache=False)
    assert [qp.problem_id for qp in rebuilt] == [qp.problem_id for qp in default_suite]
    for a, b in zip(rebuilt[::7], default_suite[::7]):
        assert np.array_equal(a.P, b.P) and np.array_equal(a.lb, b.lb)
        assert (a.A is None and b.A is None) or np.allclose(a.A, b.A, rtol=0, atol=1e-14)


def test_suite_covers_chapters_active_sets_and_infeasible_instances(default_suite):
    ids = [qp.problem_id for qp in default_suite]
    assert len(ids) == len(set(ids))
    assert {qp.metadata.chapter for qp in default_suite} == {1, 2, 3, 4, 5, 6}
    harvested = {name for chapter in CHAPTERS for name, _ in chapter.harvest}
    assert harvested == {
        "ch4-single-obstacle",
        "ch2-circle",
        "ch1-circle-estimation-filter-only",
        "ch3-fixed-points",
        "ch5-wall",
        "ch6-fixed-point",
    }
    assert {qp.metadata.scenario for qp in default_suite} == {"random", *harvested}
    labels = Counter(classify_active_set(qp) for qp in default_suite)
    assert labels["rows"] + labels["rows+bounds"] >= 5  # obstacle rows bind
    assert labels["bounds"] + labels["rows+bounds"] >= 5  # escape-velocity bounds bind
    assert labels["infeasible"] >= 1  # labelled, kept: a verdict to classify
