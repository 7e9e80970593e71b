"""The package root: the public API in ``qpbench.__all__``, and an import that does no work."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_the_python_api():
    import qpbench

    assert qpbench.__version__ and set(qpbench.__all__) == set(qpbench._EXPORTS) <= set(dir(qpbench))
    for name in ("QP", "get_solver", "load_suite", "certify", "PROFILES", "QPBenchError", "get_problem"):
        assert getattr(qpbench, name) is not None
    with pytest.raises(qpbench.ProfileNotFound, match=r"unknown profile 'medium', expected one of \['high', 'low'"):
        qpbench.PROFILES["medium"]
    qp = qpbench.get_problem("ch4-single-obstacle-t00.600")
    result = qpbench.get_solver("daqp").solve(qp, qpbench.PROFILES["mid"])
    assert qpbench.certify(qp, result.x).passes(qpbench.PROFILES["mid"])  # x alone: duals recovered
    with pytest.raises(qpbench.ProblemNotFound, match="no problem 'nope'"):
        qpbench.get_problem("nope")


def test_importing_qpbench_loads_no_kernel_and_reads_no_cache():
    # numba's cache is checked where kernels are declared (qpbench.kernel_cache.njit), not at import
    code = (
        "import sys, qpbench; "
        "print(sorted(m for m in ('numba', 'qpbench.kernel_cache', 'qpbench.qp', 'qpbench.version', 'pinocchio') "
        "if m in sys.modules))"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert loaded.stdout.strip() == "[]"
    names = subprocess.run(
        [sys.executable, "-c", "import qpbench; print(qpbench.QP.__module__, qpbench.PROFILES['mid'].name)"],
        capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    assert names.stdout.split() == ["qpbench.qp", "mid"]  # a name loads its module on first use


def test_the_book_loads_without_its_cross_check_dependency():
    # cvxpy states chapters 2 and 4 declaratively for the cross-checks; building the suite needs none of it
    code = "import sys, qpbench.problems.book, qpbench.problems.suites.book, qpbench.cli; print('cvxpy' in sys.modules)"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert loaded.stdout.strip() == "False"
