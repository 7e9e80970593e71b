"""Exercise ``ch4-obstacle-row``: one row of the obstacle block (4.9).

The student writes ``obstacle_row(A, J_A, O, d, g)``: for a key point at ``A`` (m) with Jacobian
``J_A`` (m x n) and an obstacle point ``O`` (m), safety distance ``d`` (m) and class-K function
``g`` (:class:`~qpbench.problems.blocks.class_k.ClassK`, ``g.signed(D)`` is ``sgn(D) g(|D|)``), the
row ``J_o`` (n,) and bound ``B`` of ``J_o theta_dot <= B``:

.. math::
    -u^T J_A \\dot\\theta \\le \\mathrm{sgn}(D)\\, g(|D|), \\qquad u = (A - O)/|AO|, \\quad D = |AO| - d.

It is checked against qpbench's own rows on the chapter's problems, key point by key point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.problems.blocks.obstacles import compute_obstacle_rows
from qpbench.problems.book import get_scenario
from qpbench.problems.ch4.chapter import Ch4SingleObstacle

from .exercise import Exercise, Grade, chapter_problems


@dataclass(frozen=True)
class ObstacleRow(Exercise):
    """The obstacle-row exercise on chapter 4's scenario ``ch4-single-obstacle`` at its problems' states."""

    name: str = "ch4-obstacle-row"
    chapter: int = 4
    prompt: str = (
        "def obstacle_row(A, J_A, O, d, g): return (row, bound) of J_o theta_dot <= B for key point A "
        "(Jacobian J_A) and obstacle point O, book (4.7)-(4.9)"
    )

    def check(self, answer: object) -> Grade:
        """Compare every (key point, obstacle) row with qpbench's, at each problem's joint angles."""
        if not callable(answer):
            return self.fail(
                f"the answer is a {type(answer).__name__}, expected a function obstacle_row(A, J_A, O, d, g)"
            )
        scenario = get_scenario("ch4-single-obstacle")
        assert isinstance(scenario, Ch4SingleObstacle)  # chapter 4's own
        checked = 0
        for qp in chapter_problems(4):
            theta = np.asarray(qp.metadata.theta)
            points, jacobians = scenario.robot.compute_key_points(theta)
            rows, bounds = compute_obstacle_rows(points, jacobians, scenario.obstacles, scenario.d, scenario.g)
            for i, name in enumerate(scenario.robot.key_point_names):
                for j, obstacle in enumerate(scenario.obstacles):
                    k = i * len(scenario.obstacles) + j
                    args = (points[i].copy(), jacobians[i].copy(), obstacle.position.copy(), scenario.d, scenario.g)
                    got, failed = self.call(answer, *args)
                    if failed is not None:
                        return failed
                    wrong = _compare(got, rows[k], bounds[k])
                    if wrong:
                        where = f"{qp.problem_id}, key point {name} and obstacle O{j + 1} (row {k} of 'obstacle')"
                        return self.fail(f"{where}: {wrong}", checked)
                    checked += 1
        return Grade(self.name, True, f"all {checked} rows agree with qpbench's (4.9)", checked)


def _compare(got: object, row: np.ndarray, bound: float) -> str:
    """What is wrong with ``got`` against the row and bound of qpbench ('' if nothing)."""
    try:
        parts: tuple = tuple(got)  # type: ignore[arg-type]  # a tuple, a list: what the student returned
        if len(parts) != 2:
            raise ValueError
        got_row, got_bound = np.asarray(parts[0], dtype=np.float64), float(parts[1])
    except (TypeError, ValueError):
        return f"the function returned {got!r}, expected (row of shape {row.shape}, bound)"
    if got_row.shape != row.shape:
        return f"the row has shape {got_row.shape}, expected {row.shape} (one entry per joint)"
    messages = []
    if not np.allclose(got_row, row, rtol=1e-9, atol=1e-12):
        sign = " (the opposite sign: the row is -u^T J_A, u pointing from O to A)" if np.allclose(got_row, -row) else ""
        messages.append(f"the row is {np.round(got_row, 6)}, expected {np.round(row, 6)}{sign}")
    if not np.isclose(got_bound, bound, rtol=1e-9, atol=1e-12):
        messages.append(f"the bound is {got_bound:.6g}, expected sgn(D) g(|D|) = {bound:.6g}")
    return "; ".join(messages)
