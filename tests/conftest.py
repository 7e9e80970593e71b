"""Shared fixtures: small QPs, the default suite, the chapter-4 closed loop; the ``qpbench``
logger as it was before each test; a cache of the test run's own."""

from __future__ import annotations

import logging
import os
import shutil
import tempfile

import numpy as np
import pytest

from qpbench.problems.book import Ch4SingleObstacle
from qpbench.problems.chapter.sampling import loop_solver_name
from qpbench.problems.loop.simulation import simulate
from qpbench.qp import QP, Constraint, Metadata
from qpbench.solvers import get_solver
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES

pytest_plugins = ["pytester"]  # tests/test_ci_gate.py runs the qpbench plugin in a pytest of its own

#: The test run's own cache of suites and references (``$QPBENCH_CACHE``), empty at its start and
#: shared by pytest-xdist's workers (they inherit the variable), so that no result depends on
#: what an earlier run, another checkout or the user left in ``~/.cache/qpbench``.
if "QPBENCH_TEST_CACHE" not in os.environ:
    os.environ["QPBENCH_CACHE"] = os.environ["QPBENCH_TEST_CACHE"] = tempfile.mkdtemp(prefix="qpbench-test-cache-")
    _OWN_CACHE = os.environ["QPBENCH_CACHE"]
else:
    _OWN_CACHE = None


def pytest_unconfigure(config):
    """The process that made the run's cache removes it at the end."""
    if _OWN_CACHE is not None:
        shutil.rmtree(_OWN_CACHE, ignore_errors=True)


#: The ``qpbench`` logger as the process starts: level, propagation, handlers.
_LOGGER = logging.getLogger("qpbench")
_PRISTINE = _LOGGER.level, _LOGGER.propagate, list(_LOGGER.handlers)


@pytest.fixture(autouse=True)
def qpbench_logger():
    """The ``qpbench`` logger's level, propagation and handlers as the process started, before and
    after each test: a command run by ``main()`` sets them for its process (``-q``: errors only,
    not propagated), which would hide later tests' records from ``caplog`` (a module fixture that
    runs a command sets them before any test's own fixtures)."""
    _restore_logger()
    yield
    _restore_logger()


def _restore_logger() -> None:
    _LOGGER.setLevel(_PRISTINE[0])
    _LOGGER.propagate = _PRISTINE[1]
    _LOGGER.handlers[:] = _PRISTINE[2]


@pytest.fixture
def small_qp() -> QP:
    """A 3-variable QP with one equality, one inequality and a box, two of them active."""
    return QP.from_blocks(
        np.eye(3),
        np.array([1.0, -2.0, 0.0]),
        equalities=[Constraint("task", np.array([[1.0, 0.0, 1.0]]), np.array([0.2]))],
        inequalities=[Constraint("obstacle", np.array([[1.0, 1.0, 1.0]]), np.array([0.5]))],
        lb=-np.ones(3),
        ub=np.array([1.0, 1.0, 0.1]),
        box_name="escape_velocity",
        metadata=Metadata(problem_id="small"),
    )


@pytest.fixture(scope="session")
def default_suite() -> list[QP]:
    """The default suite (built once, then read from the cache)."""
    return load_suite("default")


@pytest.fixture(scope="session")
def ch4_trajectory():
    """The Sect. 4.4.2 single-obstacle run with a reference solver in the loop (15 s)."""
    return simulate(Ch4SingleObstacle(), get_solver(loop_solver_name()), PROFILES["high"])
