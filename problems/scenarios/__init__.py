"""The book's experiments as closed-loop scenarios, one file per chapter.

A scenario owns the plant and controller state (joint angles, estimates, contact force),
builds the chapter QP each tick (``build_qp``), advances the state from the commanded joint
velocity (``advance``) and reports what the book plots (``measure``).
"""

from __future__ import annotations

from qpbench.exceptions import ScenarioError
from qpbench.solvers import Solver, get_solver

from .ch1 import CH1_SCENARIOS, Ch1Adaptive
from .ch2 import CH2_SCENARIOS, Ch2Circle
from .ch3 import CH3_SCENARIOS, Ch3Admittance
from .ch4 import CH4_SCENARIOS, Ch4SingleObstacle
from .ch5 import CH5_SCENARIOS, Ch5Compliance
from .ch6 import CH6_SCENARIOS, Ch6MotionForce

#: Scenarios by name (``qpbench simulate NAME``).
SCENARIOS = {**CH1_SCENARIOS, **CH2_SCENARIOS, **CH3_SCENARIOS, **CH4_SCENARIOS, **CH5_SCENARIOS, **CH6_SCENARIOS}


def get_scenario(name: str, **overrides):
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


def fixed_controller(scenario) -> Solver | None:
    """The solver a baseline scenario always runs (``controller``, e.g. ``jmpi``), else None."""
    name = getattr(scenario, "controller", None)
    return get_solver(name) if name else None


__all__ = [
    "fixed_controller",
    "SCENARIOS",
    "Ch1Adaptive",
    "Ch2Circle",
    "Ch3Admittance",
    "Ch4SingleObstacle",
    "Ch5Compliance",
    "Ch6MotionForce",
    "get_scenario",
]
