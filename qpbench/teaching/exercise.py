"""What an exercise is: a prompt, the chapter's problems it is checked on, and a check that
returns a :class:`Grade` naming what is wrong."""

from __future__ import annotations

import functools
import itertools
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.suites import load_suite

#: Problems of the chapter an exercise is checked on (the first feasible ones of the default suite).
CASES = 3


@dataclass(frozen=True)
class Grade:
    """The verdict on an answer: whether it is correct, what is wrong (or what was checked), and
    on how many of the chapter's problems."""

    exercise: str
    correct: bool
    message: str
    checked: int = 0

    def __str__(self) -> str:
        return f"{self.exercise}: {'correct' if self.correct else 'not yet'}: {self.message}"


class Exercise(ABC):
    """One exercise: :attr:`name` (``chN-...``), :attr:`chapter`, :attr:`prompt` (what to write,
    with the signature), and :meth:`check`."""

    name: str
    chapter: int
    prompt: str

    @abstractmethod
    def check(self, answer: object) -> Grade:
        """The grade of ``answer``."""

    def fail(self, message: str, checked: int = 0) -> Grade:
        """A grade that names what is wrong."""
        return Grade(self.name, False, message, checked)

    def call(self, answer: Callable, *args) -> tuple[object, Grade | None]:
        """``answer(*args)``, or the failing grade that says what it raised."""
        try:
            return answer(*args), None
        except Exception as error:  # a student's mistake is a grade, not a crash
            where = traceback.extract_tb(error.__traceback__)[-1]
            return None, self.fail(f"your function raised {type(error).__name__}: {error} (line {where.lineno})")


@functools.cache
def chapter_problems(chapter: int) -> tuple[QP, ...]:
    """The first :data:`CASES` feasible problems of ``chapter`` in the default suite (the first call
    in a fresh cache builds the suite: some 35 s, with a progress bar)."""
    chapter_qps = (qp for qp in load_suite() if qp.metadata.chapter == chapter)
    return tuple(itertools.islice((qp for qp in chapter_qps if compute_reference(qp).certified), CASES))


def state_entry(qp: QP, index: int) -> str:
    """What entry ``index`` of a network state ``[x; multipliers of A; multipliers of G]`` is."""
    if index < qp.n:
        return f"theta_dot[{index}] (the {qp.box_name} box)"
    row = index - qp.n
    kind, blocks = ("equality", qp.eq_blocks) if row < qp.n_eq else ("inequality", qp.ineq_blocks)
    row -= 0 if row < qp.n_eq else qp.n_eq
    block = next(b for b in blocks if b.start <= row < b.stop)
    return f"multiplier of {kind} block '{block.name}', row {row - block.start}"
