"""The book's chapters, one module each; this is the one list of them.

Each module ``chN.py`` holds chapter N's closed-loop scenarios (dataclasses meeting the
:class:`~qpbench.problems.scenario.Scenario` protocol), its random instances, its claims, and
ends with its :class:`~qpbench.problems.chapter.Chapter` record. Everything that goes over the
chapters reads :data:`CHAPTERS`.
"""

from __future__ import annotations

from qpbench.exceptions import ScenarioError
from qpbench.solvers import Solver, get_solver

from ..chapter import Chapter
from ..scenario import Scenario
from . import ch1, ch2, ch3, ch4, ch5, ch6
from .ch1 import Ch1Adaptive
from .ch2 import Ch2Circle
from .ch3 import Ch3Admittance
from .ch4 import Ch4SingleObstacle
from .ch5 import Ch5Compliance
from .ch6 import Ch6MotionForce

#: The chapters, in the book's order.
CHAPTERS: tuple[Chapter, ...] = (ch1.CHAPTER, ch2.CHAPTER, ch3.CHAPTER, ch4.CHAPTER, ch5.CHAPTER, ch6.CHAPTER)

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


def fixed_controller(scenario: Scenario) -> Solver | None:
    """The solver a baseline scenario always runs (its ``controller``, e.g. ``jmpi``), else None."""
    return get_solver(scenario.controller) if scenario.controller else None


__all__ = [
    "CHAPTERS",
    "SCENARIOS",
    "Ch1Adaptive",
    "Ch2Circle",
    "Ch3Admittance",
    "Ch4SingleObstacle",
    "Ch5Compliance",
    "Ch6MotionForce",
    "fixed_controller",
    "get_chapter",
    "get_scenario",
]
