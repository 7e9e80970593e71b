"""The exercises by name and :func:`grade`."""

from __future__ import annotations

from qpbench.exceptions import QPBenchError

from .empty_box import EmptyBox
from .euler_step import EulerStep
from .exercise import Exercise, Grade
from .obstacle_row import ObstacleRow

#: The network each chapter's Euler-step exercise runs: the generic projection network, on the
#: equilibrated QP for chapter 6 (whose plain network does not converge within any budget).
STEP_NETWORK = {1: "rnn-generic", 2: "rnn-generic", 3: "rnn-generic", 4: "rnn-generic", 5: "rnn-generic",
                6: "rnn-generic-equilibrated"}  # fmt: skip

EXERCISES: dict[str, Exercise] = {
    exercise.name: exercise
    for exercise in (
        *(EulerStep(f"ch{c}-euler-step", c, variant) for c, variant in STEP_NETWORK.items()),
        *(EmptyBox(f"ch{c}-empty-box", c) for c in STEP_NETWORK),
        ObstacleRow(),
    )
}


def grade(exercise: str, answer: object) -> Grade:
    """Grade ``answer`` to the exercise named ``exercise`` (see :data:`EXERCISES`).

    Raises
    ------
    QPBenchError
        If no exercise has that name.
    """
    if exercise not in EXERCISES:
        raise QPBenchError(f"unknown exercise '{exercise}', expected one of {sorted(EXERCISES)}")
    return EXERCISES[exercise].check(answer)
