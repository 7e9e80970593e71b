"""qpbenchmark test sets as suites: ``--suite FILE.py`` runs a :class:`qpbenchmark.TestSet` class.

The file is loaded as qpbenchmark loads it (:func:`qpbenchmark.benchmark.load_test_set`: the class
is named after the file, ``maros_meszaros.py`` holding ``MarosMeszaros``). Its problems become
:class:`~qpbench.qp.QP` objects (dense; an infinite box is no box, as in qpbench's files), named as
the test set names them. Its known solver
issues and known timeouts are honoured as qpbenchmark honours them: such a solve is not run, and
its row says why (status ``not_solved``, so it counts as no answer, as qpbenchmark counts it).
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .exceptions import SuiteError
from .io import as_dense, qp_from_arrays
from .qp import QP
from .tolerances import QPBENCHMARK_SETTINGS, Profile

#: The parts of a problem that are vectors.
VECTORS = ("q", "h", "b", "lb", "ub")


@dataclass(frozen=True)
class KnownIssues:
    """A test set's known solver issues and timeouts (qpbenchmark's ``known_solver_issues`` and
    ``known_solver_timeouts``).

    Attributes
    ----------
    issues :
        ``(problem, solver)`` pairs known to fail.
    timeouts :
        Seconds a solver is known to take, by ``(problem, solver, settings)``; settings ``*`` for all.
    source :
        The test set's class, for the reasons.
    """

    issues: frozenset[tuple[str, str]] = frozenset()
    timeouts: Mapping[tuple[str, str, str], float] = field(default_factory=dict)
    source: str = ""

    def reason(self, problem: str, solver: str, profile: Profile) -> str | None:
        """Why ``solver`` is not run on ``problem`` at ``profile``, or None where it is run."""
        if (problem, solver) in self.issues:
            return f"not run: a known issue of {self.source} (known_solver_issues)"
        settings = QPBENCHMARK_SETTINGS.get(profile.name.removesuffix("-absolute"), "")
        seconds = self.timeouts.get((problem, solver, settings), self.timeouts.get((problem, solver, "*"), 0.0))
        if seconds > profile.time_limit:
            return f"not run: known to take {seconds:g} s > the {profile.time_limit:g} s limit ({self.source})"
        return None


def is_test_set(name: str) -> bool:
    """Whether a suite name is a test-set file (``FILE.py``)."""
    return name.endswith(".py") and Path(name).is_file()


def _instance(path: str):
    """The test set of ``path``: the class qpbenchmark would load (named after the file), from the
    file itself. Unlike :func:`qpbenchmark.benchmark.load_test_set`, the module is imported under a
    name of its own path, so two files of one name in one process are two test sets; the file's
    directory is on ``sys.path`` while it is imported only (qpbenchmark's own test sets import their
    siblings: ``maros_meszaros_dense.py`` imports ``maros_meszaros``).

    Raises
    ------
    SuiteError
        If the file cannot be imported or holds no test-set class of its name.
    """
    resolved = Path(path).resolve()
    class_name = resolved.stem.title().replace("_", "")
    name = f"qpbench_test_set_{hashlib.sha256(str(resolved).encode()).hexdigest()[:12]}"
    try:
        spec = importlib.util.spec_from_file_location(name, resolved)
        assert spec is not None and spec.loader is not None  # a .py file always has both
        module = importlib.util.module_from_spec(spec)
        sys.path.insert(0, str(resolved.parent))
        try:
            spec.loader.exec_module(module)
        finally:
            sys.path.remove(str(resolved.parent))
    except Exception as error:  # noqa: BLE001 - a user's file: whatever it raises is its fault
        raise SuiteError(f"{path}: cannot load the test set ({type(error).__name__}: {error})") from None
    if not hasattr(module, class_name):
        raise SuiteError(f"{path}: no class '{class_name}' (qpbenchmark names a test set's class after its file)")
    try:
        return getattr(module, class_name)()
    except Exception as error:  # noqa: BLE001
        raise SuiteError(f"{path}: cannot make a {class_name} ({type(error).__name__}: {error})") from None


def load_test_set(path: str) -> list[QP]:
    """The problems of the test set in ``path`` (:mod:`qpbench.test_sets`).

    Raises
    ------
    SuiteError
        If the test set cannot be loaded, holds no problem, or a problem is not a QP.
    """
    test_set = _instance(path)
    title = getattr(test_set, "title", type(test_set).__name__)
    problems = []
    try:
        for problem in test_set:
            arrays = {key: _optional(getattr(problem, key)) for key in ("P", "q", "G", "h", "A", "b", "lb", "ub")}
            arrays = {key: value.reshape(-1) if key in VECTORS and value is not None else value
                      for key, value in arrays.items()}  # fmt: skip
            meta = {"metadata": {"problem_id": problem.name, "description": f"{title}: {problem.name}"}}
            problems.append(qp_from_arrays(arrays, meta, f"{path}: {problem.name}"))
    except Exception as error:  # noqa: BLE001 - a user's test set: whatever it raises is its fault
        kind = type(test_set).__name__
        raise SuiteError(f"{path}: a problem of {kind} is not a QP ({type(error).__name__}: {error})") from None
    if not problems:
        raise SuiteError(f"{path}: {type(test_set).__name__} holds no problem")
    return problems


def known_issues(path: str) -> KnownIssues:
    """The known solver issues and timeouts of the test set in ``path``."""
    test_set = _instance(path)
    return KnownIssues(
        frozenset(test_set.known_solver_issues),
        dict(test_set.known_solver_timeouts),
        f"{type(test_set).__name__} ({Path(path).name})",
    )


def _optional(value: object) -> np.ndarray | None:
    return None if value is None else as_dense(value)
