"""Solvers qpbench can time and certify."""

from .base import ArraySolver, Solver
from .qpsolvers_backend import QpsolversSolver
from .registry import default_solvers, get_solver, list_solvers, reference_backends, register_solver

__all__ = [
    "ArraySolver",
    "QpsolversSolver",
    "Solver",
    "default_solvers",
    "get_solver",
    "list_solvers",
    "reference_backends",
    "register_solver",
]
