"""Every qpsolvers backend as a qpbench solver, with qpbenchmark's settings per profile."""

from __future__ import annotations

import functools
import time
import warnings
from importlib import metadata

import numpy as np
import qpsolvers
from qpbenchmark.solver_settings import SolverSettings

from ..diagnostics import compute_feasibility
from ..qp import QP
from ..result import SolveResult, SolveStatus
from ..tolerances import Profile
from .base import ArraySolver, Solver

#: Distribution that ships each backend, for its version.
DISTRIBUTIONS = {
    "clarabel": "clarabel",
    "cvxopt": "cvxopt",
    "daqp": "daqp",
    "ecos": "ecos",
    "gurobi": "gurobipy",
    "highs": "highspy",
    "hpipm": "hpipm_python",
    "jaxopt_osqp": "jaxopt",
    "kvxopt": "kvxopt",
    "mosek": "mosek",
    "osqp": "osqp",
    "piqp": "piqp",
    "proxqp": "proxsuite",
    "pyqpmad": "pyqpmad",
    "qpalm": "qpalm",
    "qpax": "qpax",
    "qpoases": "qpoases",
    "qpswift": "qpSWIFT",
    "qtqp": "qtqp",
    "quadprog": "quadprog",
    "scs": "scs",
    "sip": "sip",
}

#: Algorithm family of each backend: the reference optimum needs two families to agree.
FAMILIES = {
    "daqp": "active-set",
    "quadprog": "active-set",
    "qpoases": "active-set",
    "highs": "active-set",
    "pyqpmad": "active-set",
    "clarabel": "interior-point",
    "piqp": "interior-point",
    "cvxopt": "interior-point",
    "ecos": "interior-point",
    "kvxopt": "interior-point",
    "qpswift": "interior-point",
    "hpipm": "interior-point",
    "mosek": "interior-point",
    "gurobi": "interior-point",
    "qpax": "interior-point",
    "sip": "interior-point",
    "osqp": "admm-proximal",
    "proxqp": "admm-proximal",
    "scs": "admm-proximal",
    "qpalm": "admm-proximal",
    "jaxopt_osqp": "admm-proximal",
    "qtqp": "admm-proximal",
}

#: Words in a solver's status text, in the order they are tried, and what they mean.
STATUS_WORDS = (
    ("dual_infeas", SolveStatus.DUAL_INFEASIBLE),
    ("dualinfeas", SolveStatus.DUAL_INFEASIBLE),
    ("unbounded", SolveStatus.DUAL_INFEASIBLE),
    ("infeas", SolveStatus.PRIMAL_INFEASIBLE),
    ("inconsistent", SolveStatus.PRIMAL_INFEASIBLE),
    ("time", SolveStatus.TIMEOUT),
    ("iter", SolveStatus.MAX_ITER),
)


def profile_settings(profile: Profile) -> SolverSettings:
    """qpbenchmark's solver settings for ``profile``: its absolute and relative tolerances, time limit.

    Solvers are asked for what the certificate checks: ``eps_abs`` and ``eps_rel``; an
    absolute profile (``eps_rel = 0``) gives exactly qpbenchmark's settings.
    """
    settings = SolverSettings()
    settings.set_eps_abs(profile.eps_abs)
    settings.set_eps_rel(profile.eps_rel)
    settings.set_param("piqp", "check_duality_gap", True)
    settings.set_param("proxqp", "check_duality_gap", True)
    settings.set_time_limit(profile.time_limit)
    settings.set_verbosity(False)
    return settings


@functools.lru_cache(maxsize=256)
def _settings(profile: Profile, backend: str) -> tuple[tuple[str, object], ...]:
    """``backend``'s settings at ``profile``, built once (a closed loop asks every tick)."""
    return tuple(profile_settings(profile)[backend].items())


class QpsolversSolver(Solver):
    """A qpsolvers backend (``osqp``, ``proxqp``, ``daqp``, ...).

    Parameters
    ----------
    backend :
        Name in :data:`qpsolvers.available_solvers`.
    """

    def __init__(self, backend: str) -> None:
        self.name = self.backend = backend
        self.family = FAMILIES.get(backend, "")
        self.version = _version(backend)
        self.tuned = SolverSettings.is_implemented(backend)

    def settings(self, profile: Profile) -> dict:
        """Keyword settings passed to :func:`qpsolvers.solve_problem` at ``profile``."""
        return dict(_settings(profile, self.backend)) if self.tuned else {}

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Solve through :func:`qpsolvers.solve_problem`; exceptions become results."""
        problem = qp.to_qpsolvers()
        settings = self.settings(profile)
        result = SolveResult(qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED)
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                solution = qpsolvers.solve_problem(problem, solver=self.backend, **settings)
            except qpsolvers.ProblemError as error:
                result.wall_time = time.perf_counter() - start
                result.status, result.reason = SolveStatus.UNSUPPORTED, str(error)
                return result
            except Exception as error:  # noqa: BLE001 - a solver crash costs one result, never the run
                result.wall_time = time.perf_counter() - start
                result.status = SolveStatus.SOLVER_ERROR
                result.reason = f"{type(error).__name__}: {error}"
                return result
        result.wall_time = time.perf_counter() - start
        result.build_time, result.solve_time = solution.build_time, solution.solve_time
        result.iterations = _iterations(solution.extras)
        status_text = _status_text(solution.extras, caught)
        if solution.found and solution.x is not None:
            result.status = SolveStatus.SOLVED
            result.x, result.y, result.z, result.z_box = solution.x, solution.y, solution.z, solution.z_box
        else:
            result.status = _classify(status_text)
            result.reason = status_text or "solver returned no solution and no status"
            if result.status is SolveStatus.NOT_SOLVED and compute_feasibility(qp) is False:
                result.status = SolveStatus.PRIMAL_INFEASIBLE
                result.reason += "; qpbench's LP check finds the constraints infeasible"
        if result.wall_time > profile.time_limit:
            result.status = SolveStatus.TIMEOUT
            result.reason = f"wall time {result.wall_time:.3g} s > limit {profile.time_limit} s"
        return result

    def array_solver(self, profile: Profile) -> ArraySolver | None:
        """:func:`qpsolvers.solve_problem` on the arrays as given, with :meth:`solve`'s settings:
        the same call :meth:`solve` makes on its copies of a QP, without the result around it."""
        if type(self).solve is not QpsolversSolver.solve:  # a subclass's own solve() sees every tick
            return None
        settings, backend, limit = self.settings(profile), self.backend, profile.time_limit

        def solve(problem: qpsolvers.Problem) -> np.ndarray | None:
            start = time.perf_counter()
            try:
                solution = qpsolvers.solve_problem(problem, solver=backend, **settings)
            except Exception:  # noqa: BLE001 - solve() gives the tick its status and reason
                return None
            if time.perf_counter() - start > limit or not solution.found:
                return None
            return solution.x

        return solve


def _version(backend: str) -> str:
    try:
        return metadata.version(DISTRIBUTIONS.get(backend, backend))
    except metadata.PackageNotFoundError:
        return "unknown"


def _classify(text: str) -> SolveStatus:
    lowered = text.lower().replace(" ", "_")
    for word, status in STATUS_WORDS:
        if word in lowered:
            return status
    return SolveStatus.NOT_SOLVED


def _status_text(extras: dict, caught: list) -> str:
    """Best human-readable status a backend left: its status field, else its warnings."""
    for key in ("status", "exitflag", "model_status"):
        if key in extras and extras[key] is not None:
            return str(extras[key])
    info = extras.get("info")
    if info is not None:
        status = getattr(info, "status", None)
        if status is None and isinstance(info, dict):
            status = info.get("status")
        if status is not None:
            return str(status)
    messages = (str(w.message) for w in caught)
    return "; ".join(m for m in messages if "for best performance" not in m)


def _iterations(extras: dict) -> int | None:
    for source in (extras, extras.get("info")):
        if source is None:
            continue
        for key in ("iterations", "iter", "iter_count", "iters", "num_iter"):
            value = source.get(key) if isinstance(source, dict) else getattr(source, key, None)
            if isinstance(value, (int, float)):
                return int(value)
    return None
