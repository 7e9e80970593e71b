"""The book's chapters, one package each; this is the one list of them.

Each package ``chN/`` holds chapter N's QP builder and, in ``chN/chapter.py``, its closed-loop
scenarios (dataclasses meeting the :class:`~qpbench.problems.loop.scenario.Scenario` protocol),
its random instances, its claims, and at its end its :class:`~qpbench.problems.chapter.record.Chapter`
record. Everything that goes over the chapters reads :data:`CHAPTERS`.
"""

from __future__ import annotations

from qpbench.exceptions import ScenarioError
from qpbench.problems.ch1.chapter import CHAPTER as CH1
from qpbench.problems.ch1.chapter import Ch1Adaptive
from qpbench.problems.ch2.chapter import CHAPTER as CH2
from qpbench.problems.ch2.chapter import Ch2Circle
from qpbench.problems.ch3.chapter import CHAPTER as CH3
from qpbench.problems.ch3.chapter import Ch3Admittance
from qpbench.problems.ch4.chapter import CHAPTER as CH4
from qpbench.problems.ch4.chapter import Ch4SingleObstacle
from qpbench.problems.ch5.chapter import CHAPTER as CH5
from qpbench.problems.ch5.chapter import Ch5Compliance
from qpbench.problems.ch6.chapter import CHAPTER as CH6
from qpbench.problems.ch6.chapter import Ch6MotionForce
from qpbench.problems.chapter.record import Chapter
from qpbench.problems.loop.scenario import Scenario

#: The chapters, in the book's order.
CHAPTERS: tuple[Chapter, ...] = (CH1, CH2, CH3, CH4, CH5, CH6)

#: Scenarios by name (``qpbench simulate NAME``), over all chapters.
SCENARIOS = {name: factory for chapter in CHAPTERS for name, factory in chapter.scenarios.items()}


def get_chapter(number: int) -> Chapter:
    """The record of chapter ``number``.

    Raises
    ------
    ScenarioError
        If the book has no such chapter.
    """
    for chapter in CHAPTERS:
        if chapter.number == number:
            return chapter
    raise ScenarioError(f"no chapter {number}, expected one of {[c.number for c in CHAPTERS]}")


def get_scenario(name: str, **overrides) -> Scenario:
    """A fresh scenario ``name`` with some fields overridden (``duration=5.0``, ...).

    Raises
    ------
    ScenarioError
        If ``name`` is unknown or an override is not a field of the scenario.
    """
    if name not in SCENARIOS:
        raise ScenarioError(f"unknown scenario '{name}', expected one of {sorted(SCENARIOS)}")
    try:
        return SCENARIOS[name](**overrides)
    except TypeError as error:
        raise ScenarioError(f"scenario '{name}': {error}") from None


__all__ = [
    "CHAPTERS",
    "SCENARIOS",
    "Ch1Adaptive",
    "Ch2Circle",
    "Ch3Admittance",
    "Ch4SingleObstacle",
    "Ch5Compliance",
    "Ch6MotionForce",
    "get_chapter",
    "get_scenario",
]
