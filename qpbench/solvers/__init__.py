"""Solvers qpbench can time and certify."""

from .base import Solver
from .qpsolvers_backend import QpsolversSolver
from .registry import default_solvers, get_solver, list_solvers, reference_backends, register_solver

__all__ = [
    "QpsolversSolver",
    "Solver",
    "default_solvers",
    "get_solver",
    "list_solvers",
    "reference_backends",
    "register_solver",
]
