"""qpbench: build, solve and certify the QPs of redundant-manipulator control.

The names most programs need, importable from here (loaded on first use, so that
``import qpbench`` stays light)::

    import qpbench

    qp = qpbench.get_problem("ch4-single-obstacle-t00.600")
    result = qpbench.get_solver("daqp").solve(qp, qpbench.PROFILES["mid"])
    certificate = qpbench.certify(qp, result.x, result.y, result.z, result.z_box)
    certificate.passes(qpbench.PROFILES["mid"])
"""

from __future__ import annotations

import importlib
from typing import Any

from .kernel_cache import refresh_kernel_cache
from .version import __version__

refresh_kernel_cache()  # before any kernel loads from numba's disk cache

#: Where each public name lives.
_EXPORTS = {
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

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'qpbench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
