"""Solver registry: qpsolvers backends discovered at run time, plus registered solvers.

Registered solvers come from plugin packages imported on first use (this project's
``rnn_solvers``) and from :func:`register_solver` calls.
"""

from __future__ import annotations

import importlib
from typing import Callable

import qpsolvers

from ..exceptions import SolverNotFound
from .base import Solver
from .jmpi import JmpiSolver
from .qpsolvers_backend import QpsolversSolver

#: Packages whose import registers solvers.
PLUGINS = ("rnn_solvers",)

_REGISTERED: dict[str, Callable[[], Solver]] = {}
_NOT_DEFAULT: set[str] = set()
_loaded = False


def _load_plugins() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for name in PLUGINS:
            importlib.import_module(name)


def register_solver(name: str, factory: Callable[[], Solver], default: bool = True) -> None:
    """Make ``factory()`` available as solver ``name``.

    ``default=False`` keeps it out of :func:`default_solvers` (slow reference integrations).
    """
    _REGISTERED[name] = factory
    if not default:
        _NOT_DEFAULT.add(name)


def reference_backends() -> list[str]:
    """qpsolvers backends installed on this machine, sorted by name."""
    return sorted(qpsolvers.available_solvers)


def list_solvers() -> list[str]:
    """Names of every solver qpbench can run: installed backends, then registered ones."""
    _load_plugins()
    return reference_backends() + sorted(set(_REGISTERED) - set(reference_backends()))


def default_solvers() -> list[str]:
    """Solvers that ``qpbench run`` uses when none is named."""
    return [name for name in list_solvers() if name not in _NOT_DEFAULT]


register_solver("jmpi", JmpiSolver, default=False)  # the book's baseline, not a QP solver


def get_solver(name: str) -> Solver:
    """Return the solver called ``name``.

    Raises
    ------
    SolverNotFound
        If ``name`` is neither an installed qpsolvers backend nor registered.
    """
    _load_plugins()
    if name in _REGISTERED:
        solver = _REGISTERED[name]()
        solver.name = name  # results carry the name the solver was asked for by
        return solver
    if name in qpsolvers.available_solvers:
        return QpsolversSolver(name)
    raise SolverNotFound(f"unknown solver '{name}', available: {', '.join(list_solvers())}")
