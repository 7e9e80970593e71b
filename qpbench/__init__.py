"""qpbench: build, solve and certify the QPs of redundant-manipulator control.

The names most programs need, importable from here. Each loads its module on first use, so
``import qpbench`` reads no file and loads no solver, robot or compiled kernel::

    import qpbench

    qp = qpbench.get_problem("ch4-single-obstacle-t00.600")
    result = qpbench.get_solver("daqp").solve(qp, qpbench.PROFILES["mid"])
    certificate = qpbench.certify(qp, result.x, result.y, result.z, result.z_box)
    certificate.passes(qpbench.PROFILES["mid"])
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from .certificate import Certificate, compute_certificate
    from .check import run_checks
    from .duals import certify, recover_duals
    from .exceptions import (
        ProblemError,
        ProblemFileError,
        ProblemNotFound,
        ProfileNotFound,
        QPBenchError,
        ResultsError,
        SolverNotFound,
        SuiteError,
    )
    from .finding import Finding
    from .qp import QP, Constraint, Metadata
    from .result import SolveResult, SolveStatus
    from .solvers import Solver, get_solver, list_solvers, register_solver
    from .suites import get_problem, load_suite
    from .tolerances import PROFILES, Profile, get_profile
    from .version import __version__

#: Where each public name lives.
_EXPORTS = {
    "__version__": "qpbench.version",
    "QP": "qpbench.qp",
    "Constraint": "qpbench.qp",
    "Metadata": "qpbench.qp",
    "SolveResult": "qpbench.result",
    "SolveStatus": "qpbench.result",
    "Solver": "qpbench.solvers",
    "get_solver": "qpbench.solvers",
    "list_solvers": "qpbench.solvers",
    "register_solver": "qpbench.solvers",
    "load_suite": "qpbench.suites",
    "get_problem": "qpbench.suites",
    "certify": "qpbench.duals",
    "recover_duals": "qpbench.duals",
    "compute_certificate": "qpbench.certificate",
    "Certificate": "qpbench.certificate",
    "PROFILES": "qpbench.tolerances",
    "Profile": "qpbench.tolerances",
    "get_profile": "qpbench.tolerances",
    "run_checks": "qpbench.check",
    "Finding": "qpbench.finding",
    "QPBenchError": "qpbench.exceptions",
    "ProblemError": "qpbench.exceptions",
    "ProblemFileError": "qpbench.exceptions",
    "ProblemNotFound": "qpbench.exceptions",
    "SolverNotFound": "qpbench.exceptions",
    "ProfileNotFound": "qpbench.exceptions",
    "ResultsError": "qpbench.exceptions",
    "SuiteError": "qpbench.exceptions",
}

__all__ = [
    "__version__",
    "QP",
    "Constraint",
    "Metadata",
    "SolveResult",
    "SolveStatus",
    "Solver",
    "get_solver",
    "list_solvers",
    "register_solver",
    "load_suite",
    "get_problem",
    "certify",
    "recover_duals",
    "compute_certificate",
    "Certificate",
    "PROFILES",
    "Profile",
    "get_profile",
    "run_checks",
    "Finding",
    "QPBenchError",
    "ProblemError",
    "ProblemFileError",
    "ProblemNotFound",
    "SolverNotFound",
    "ProfileNotFound",
    "ResultsError",
    "SuiteError",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'qpbench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
