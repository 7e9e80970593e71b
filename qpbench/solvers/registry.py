"""Solver registry: qpsolvers backends discovered at run time, plus registered solvers."""

from __future__ import annotations

from typing import Callable

import qpsolvers

from ..exceptions import SolverNotFound
from .base import Solver
from .qpsolvers_backend import QpsolversSolver

_REGISTERED: dict[str, Callable[[], Solver]] = {}


def register_solver(name: str, factory: Callable[[], Solver]) -> None:
    """Make ``factory()`` available as solver ``name`` (e.g. an RNN variant)."""
    _REGISTERED[name] = factory


def reference_backends() -> list[str]:
    """qpsolvers backends installed on this machine, sorted by name."""
    return sorted(qpsolvers.available_solvers)


def list_solvers() -> list[str]:
    """Names of every solver qpbench can run: installed backends, then registered ones."""
    return reference_backends() + sorted(set(_REGISTERED) - set(reference_backends()))


def get_solver(name: str) -> Solver:
    """Return the solver called ``name``.

    Raises
    ------
    SolverNotFound
        If ``name`` is neither an installed qpsolvers backend nor registered.
    """
    if name in _REGISTERED:
        solver = _REGISTERED[name]()
        solver.name = name  # results carry the name the solver was asked for by
        return solver
    if name in qpsolvers.available_solvers:
        return QpsolversSolver(name)
    raise SolverNotFound(f"unknown solver '{name}', available: {', '.join(list_solvers())}")
