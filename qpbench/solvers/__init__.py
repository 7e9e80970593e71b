"""Solvers qpbench can time and certify."""

from .base import Solver
from .qpsolvers_backend import QpsolversSolver
from .registry import get_solver, list_solvers, reference_backends, register_solver

__all__ = ["QpsolversSolver", "Solver", "get_solver", "list_solvers", "reference_backends", "register_solver"]
