"""Solver registry: qpsolvers backends discovered at run time, plus registered solvers.

Registered solvers come from :func:`register_solver` calls, made by the plug-ins of the
``qpbench.solvers`` entry-point group when they are first needed (this project's networks,
``qpbench.rnn``, register that way; see :mod:`qpbench.plugins`). A name ``module:callable`` loads a
user's solver without registering it: ``callable`` is a :class:`Solver` subclass or a
zero-argument Python function returning a :class:`Solver`, never a builtin such as ``sys:exit``
(``qpbench run --solver mypkg.qp:MySolver``),
imported from the Python path or the working directory.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
from collections.abc import Callable

import qpsolvers

from ..exceptions import SolverNotFound
from ..plugins import load_plugins
from .base import Solver
from .jmpi import JmpiSolver
from .qpsolvers_backend import QpsolversSolver

_REGISTERED: dict[str, Callable[[], Solver]] = {}
_NOT_DEFAULT: set[str] = set()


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
    load_plugins("solvers")
    return reference_backends() + sorted(set(_REGISTERED) - set(reference_backends()))


def default_solvers() -> list[str]:
    """Solvers that ``qpbench run`` uses when none is named."""
    return [name for name in list_solvers() if name not in _NOT_DEFAULT]


register_solver("jmpi", JmpiSolver, default=False)  # the book's baseline, not a QP solver


def load_user_solver(spec: str) -> Solver:
    """The solver ``module:callable`` names (see the module docstring).

    Raises
    ------
    SolverNotFound
        If the module does not import, has no such attribute, or the callable gives no Solver.
    """
    module_name, _, attribute = spec.partition(":")
    if os.getcwd() not in sys.path:
        sys.path.append(os.getcwd())  # modules of the working directory, after the installed ones
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - a user's module may raise anything while it imports
        raise SolverNotFound(
            f"solver '{spec}': cannot import module '{module_name}' ({type(error).__name__}: {error})"
        ) from None
    factory = getattr(module, attribute, None)
    if factory is None or not callable(factory):
        raise SolverNotFound(f"solver '{spec}': module '{module_name}' has no attribute '{attribute}' to call")
    if not (isinstance(factory, type) and issubclass(factory, Solver)) and not inspect.isfunction(factory):
        raise SolverNotFound(
            f"solver '{spec}': '{attribute}' is a {type(factory).__name__}, expected a Solver subclass or a "
            "zero-argument Python function returning a Solver"
        )
    try:
        solver = factory()
    except SystemExit as error:  # a factory that tries to end the process names no solver
        raise SolverNotFound(
            f"solver '{spec}': {attribute}() tried to end the process (sys.exit({error.code!r}))"
        ) from None
    except Exception as error:  # noqa: BLE001
        raise SolverNotFound(f"solver '{spec}': {attribute}() raised {type(error).__name__}: {error}") from None
    if not isinstance(solver, Solver):
        raise SolverNotFound(
            f"solver '{spec}': expected a qpbench.solvers.Solver from {attribute}(), got {type(solver).__name__}"
        )
    if not solver.name:
        solver.name = spec
    elif solver.name in list_solvers():
        raise SolverNotFound(
            f"solver '{spec}' calls itself '{solver.name}', the name of a built-in solver: "
            "give it a name of its own (results would be mixed up)"
        )
    return solver


def get_solver(name: str) -> Solver:
    """Return the solver called ``name`` (registered, a qpsolvers backend, or ``module:callable``).

    Raises
    ------
    SolverNotFound
        If ``name`` is neither an installed qpsolvers backend nor registered nor loadable.
    """
    if ":" in name:
        return load_user_solver(name)
    load_plugins("solvers")
    if name in _REGISTERED:
        solver = _REGISTERED[name]()
        solver.name = name  # results carry the name the solver was asked for by
        return solver
    if name in qpsolvers.available_solvers:
        return QpsolversSolver(name)
    raise SolverNotFound(f"unknown solver '{name}', available: {', '.join(list_solvers())}")
