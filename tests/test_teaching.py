"""The graded exercises: each passes with its solution (examples/solutions) and fails, saying what
is wrong, with a planted mistake."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from qpbench.exceptions import QPBenchError
from qpbench.teaching import EXERCISES, grade

SOLUTIONS = Path(__file__).resolve().parent.parent / "examples" / "solutions"


def solution(kind: str):
    spec = importlib.util.spec_from_file_location(kind, SOLUTIONS / f"{kind}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def answer_to(name: str):
    kind = name.split("-", 1)[1].replace("-", "_")
    module = solution(kind)
    return module.ANSWER if kind == "empty_box" else getattr(module, kind)


def test_every_chapter_has_at_least_two_exercises():
    chapters = [exercise.chapter for exercise in EXERCISES.values()]
    assert all(chapters.count(c) >= 2 for c in range(1, 7))


@pytest.mark.parametrize("name", sorted(EXERCISES))
def test_the_solution_is_graded_correct(name):
    result = grade(name, answer_to(name))
    assert result.correct, str(result)
    assert result.checked >= 1 and str(result).startswith(f"{name}: correct: ")


def unprojected_step(xi, K, c, lower, upper, tau):
    return xi + tau * ((K @ xi + c) - xi)  # the projection forgotten


def test_a_step_without_the_projection_names_the_entry_and_the_box():
    result = grade("ch4-euler-step", unprojected_step)
    assert not result.correct
    assert "one step from a random state differs at" in result.message and "projected onto it?" in result.message


def test_a_step_that_goes_the_wrong_way_is_named():
    result = grade(
        "ch2-euler-step", lambda xi, K, c, lower, upper, tau: xi - tau * (np.clip(K @ xi + c, lower, upper) - xi)
    )
    assert not result.correct and "differs at" in result.message


def test_an_obstacle_row_of_the_wrong_sign_is_named_with_its_key_point():
    right = solution("obstacle_row").obstacle_row

    def flipped(A, J_A, O, d, g):
        row, bound = right(A, J_A, O, d, g)
        return -row, bound

    result = grade("ch4-obstacle-row", flipped)
    assert not result.correct
    assert "key point A1 and obstacle O1 (row 0 of 'obstacle')" in result.message
    assert "the opposite sign: the row is -u^T J_A" in result.message


def test_an_obstacle_bound_without_the_class_k_function_is_named():
    right = solution("obstacle_row").obstacle_row
    result = grade("ch4-obstacle-row", lambda A, J_A, O, d, g: (right(A, J_A, O, d, g)[0], np.linalg.norm(A - O) - d))
    assert not result.correct and "the bound is" in result.message and "expected sgn(D) g(|D|)" in result.message


def test_a_wrong_prediction_says_why():
    result = grade("ch4-empty-box", "solved")
    assert not result.correct
    assert "you predicted 'solved', qpbench finds 'primal_infeasible'" in result.message
    assert "theta_dot = 0 is the only point of the box" in result.message


@pytest.mark.parametrize(
    "name, answer, text",
    [
        ("ch4-euler-step", lambda *args: None, "one step returned None, expected an array of shape (13,)"),
        ("ch4-euler-step", lambda *args: 1 / 0, "your function raised ZeroDivisionError: division by zero"),
        ("ch4-euler-step", 3.0, "the answer is a float, expected a function"),
        ("ch4-obstacle-row", lambda *args: "row", "the function returned 'row', expected (row of shape (4,), bound)"),
        ("ch4-obstacle-row", lambda *args: (np.zeros(3), 0.0), "the row has shape (3,), expected (4,)"),
        ("ch1-empty-box", "maybe", "the answer 'maybe' is not a status"),
    ],
)
def test_an_answer_that_is_not_one_is_graded_not_a_crash(name, answer, text):
    result = grade(name, answer)
    assert not result.correct and text in result.message


def test_an_unknown_exercise_is_one_error_naming_the_known_ones():
    with pytest.raises(QPBenchError, match=r"unknown exercise 'ch9-nothing', expected one of \['ch1-empty-box'"):
        grade("ch9-nothing", None)


def test_the_velocity_set_figure_puts_the_optimum_nearest_to_the_least_norm_velocity(default_suite):
    from qpbench.reference import compute_reference
    from qpbench.reports.velocity_set import half_planes, plot_velocity_set, task_plane

    qp = next(qp for qp in default_suite if qp.problem_id == "ch4-single-obstacle-t00.600")
    x_star = compute_reference(qp).x
    x_p, N = task_plane(qp)
    assert np.allclose(qp.A @ (x_p + N @ np.array([0.3, -0.2])), qp.b)  # the plane meets the task rows
    w_star = N.T @ (x_star - x_p)
    assert np.allclose(x_p + N @ w_star, x_star, atol=1e-9)
    planes = half_planes(qp, x_p, N)
    assert all(a @ w_star <= beta + 1e-9 for _, a, beta in planes)  # the optimum is feasible in the plane
    rng = np.random.default_rng(1)
    for w in rng.uniform(-2, 2, size=(2000, 2)):  # no feasible point is nearer to w = 0
        if all(a @ w <= beta for _, a, beta in planes):
            assert np.linalg.norm(w) >= np.linalg.norm(w_star) - 1e-9
    assert plot_velocity_set(qp, x_star, np.zeros((1, qp.n))).startswith(b"\x89PNG")


def test_the_velocity_set_figure_refuses_a_qp_without_two_degrees_of_freedom(default_suite):
    from qpbench.exceptions import ProblemError
    from qpbench.reports.velocity_set import plot_velocity_set

    ch2 = next(qp for qp in default_suite if qp.metadata.chapter == 2)  # JACO2: 6 joints, 3 task rows
    with pytest.raises(ProblemError, match="leave 3 degrees of freedom, the figure needs 2"):
        plot_velocity_set(ch2)


def test_a_state_entry_is_named_by_its_block_and_row(default_suite):
    from qpbench.teaching.exercise import state_entry

    qp = next(qp for qp in default_suite if qp.problem_id == "ch4-single-obstacle-t00.000")  # n 4, task 2, obstacle 7
    assert state_entry(qp, 3) == "theta_dot[3] (the escape_velocity box)"
    assert state_entry(qp, 5) == "multiplier of equality block 'task', row 1"
    assert state_entry(qp, 6) == "multiplier of inequality block 'obstacle', row 0"
    assert state_entry(qp, 12) == "multiplier of inequality block 'obstacle', row 6"
