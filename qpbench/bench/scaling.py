"""``qpbench bench scaling``: how solve time grows with the number of joints and of obstacle rows.

Every reference solver and the generic networks solve the ``scaling`` suite
(:mod:`qpbench.problems.suites.scaling`: planar chains of ``n`` links x ``rows`` obstacle rows) at the
``mid`` profile, in this process, median of the repeats after a warm-up. Per solver:

- the exponents ``a`` and ``b`` of ``t ~ n^a rows^b``, a least-squares fit of ``log t`` on
  ``log n`` and ``log rows`` over its certified answers with ``rows > 0``;
- the largest problem (``n + rows``) it answers, certified, within the profile's time limit.

A solver past the time limit on a problem is not run on the problems at least as large in both
``n`` and ``rows`` (their rows say ``skipped``): a network stops at the limit, but its
warm-up and timed solve still cost twice the limit on every such problem.

The physical reference, on the same machine: one dense LU factorisation of the problem's KKT
matrix (``[[P, A^T, G^T], [A, 0, 0], [G, 0, 0]]``, every row of the problem), its time and the
``2/3 N^3`` flops it takes.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence

import numpy as np
import pandas as pd
import scipy.linalg

from qpbench.diagnostics import compute_diagnostics
from qpbench.execution import time_solve
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.runner import result_row
from qpbench.solvers import Solver, get_solver
from qpbench.solvers.registry import reference_backends
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES

#: Networks timed beside the reference solvers: the ones built for any QP, plain and accelerated.
NETWORKS = ("rnn-generic", "rnn-lvi", "rnn-generic-anderson", "rnn-lvi-anderson")


def bench_scaling(
    problems: Sequence[QP] | None = None,
    solvers: Sequence[str | Solver] | None = None,
    repeats: int = 3,
    time_limit: float | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The times (one row per problem and solver, and the KKT factorisation as the solver
    ``kkt-lu``) and the fits (one row per solver): module docstring. ``time_limit`` (s) replaces
    the ``mid`` profile's."""
    problems = list(problems if problems is not None else load_suite("scaling"))
    chosen = [get_solver(s) if isinstance(s, str) else s for s in (solvers or (*reference_backends(), *NETWORKS))]
    by_name = {solver.name: solver for solver in chosen}
    names = list(by_name)
    profile = PROFILES["mid"].with_time_limit(time_limit)
    rows = []
    too_slow: dict[str, list[tuple[int, int]]] = {name: [] for name in names}
    for qp in progress_bar(sorted(problems, key=kkt_size), desc="qpbench bench scaling", unit="problem"):
        reference, diagnostics = compute_reference(qp), compute_diagnostics(qp)
        size = {"problem": qp.problem_id, "n": qp.n, "rows": qp.n_ineq, "kkt_flops": 2 / 3 * kkt_size(qp) ** 3}
        lu = kkt_factorisation_time(qp, repeats)
        rows.append({**size, "solver": "kkt-lu", "time_s": lu, "certified": True, "status": "factorised"})
        for name in names:
            if any(n <= qp.n and m <= qp.n_ineq for n, m in too_slow[name]):
                rows.append({**size, "solver": name, "time_s": np.nan, "certified": False, "status": "skipped"})
                continue  # past the time limit on a problem no larger in n and rows: not run again
            result, times = time_solve(by_name[name], qp, profile, repeats)
            row = result_row(result, times, profile, reference, diagnostics, name=name, repeats=repeats)
            elapsed = statistics.median(times)
            if not elapsed <= profile.time_limit:
                too_slow[name].append((qp.n, qp.n_ineq))
            status = row["status"] if elapsed <= profile.time_limit else "over the time limit"
            rows.append({**size, "solver": name, "time_s": elapsed, "certified": row["certified"], "status": status})
    times = pd.DataFrame(rows)
    return times, fit_exponents(times, profile.time_limit)


def kkt_size(qp: QP) -> int:
    """Order of the problem's dense KKT matrix: variables plus every constraint row."""
    return qp.n + qp.n_eq + qp.n_ineq


def kkt_factorisation_time(qp: QP, repeats: int) -> float:
    """Median time (s) of one dense LU factorisation of ``qp``'s KKT matrix (SciPy, LAPACK)."""
    blocks = [M for M in (qp.A, qp.G) if M is not None]
    C = np.vstack(blocks) if blocks else np.zeros((0, qp.n))
    K = np.block([[qp.P + 1e-9 * np.eye(qp.n), C.T], [C, -1e-9 * np.eye(len(C))]])
    spent = []
    for _ in range(max(repeats, 1) + 1):
        start = time.perf_counter()
        scipy.linalg.lu_factor(K, check_finite=False)
        spent.append(time.perf_counter() - start)
    return statistics.median(spent[1:])


def fit_exponents(times: pd.DataFrame, time_limit: float) -> pd.DataFrame:
    """Per solver: the exponents of ``t ~ n^a rows^b`` (certified answers, ``rows > 0``), the
    answers certified, and the largest problem answered within ``time_limit`` (s)."""
    fits = []
    for solver, group in times.groupby("solver", sort=False):
        good = group[group["certified"] & (group["time_s"] <= time_limit)]
        fitted = good[good["rows"] > 0]
        a = b = np.nan
        if len(fitted) >= 3 and fitted["n"].nunique() > 1 and fitted["rows"].nunique() > 1:
            X = np.column_stack([np.ones(len(fitted)), np.log(fitted["n"]), np.log(fitted["rows"])])
            _, a, b = np.linalg.lstsq(X, np.log(fitted["time_s"]), rcond=None)[0]
        largest = good.loc[(good["n"] + good["rows"]).idxmax()] if len(good) else None
        fits.append(
            {
                "solver": solver,
                "exponent_n": a,
                "exponent_rows": b,
                "certified": f"{int(group['certified'].sum())}/{len(group)}",
                "largest_solved": f"n={largest['n']}, rows={largest['rows']}" if largest is not None else "none",
                "median_time_us": 1e6 * float(group["time_s"].median()),
            }
        )
    return pd.DataFrame(fits)
