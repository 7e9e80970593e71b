"""Timing figures a solver paper prints: performance profiles, means over shared problems, failures.

The shifted geometric mean of :func:`~qpbench.summary.summarize` is qpbenchmark's: every answer
that is not correct is charged the time limit (10 s), so with sub-millisecond solves it measures
failures, not speed. This module gives the measures that separate the two:

- :func:`performance_profiles` (Dolan and Moré, 2002): for each solver, the fraction of the
  problems it applies to that it answered correctly within a factor ``tau`` of the fastest correct
  answer; a problem it did not answer correctly is never reached.
- :func:`shared_means`: the geometric mean of wall time over the problems that every compared
  solver (one that applies to every problem of the run) answered correctly, relative to the fastest.
- :func:`incorrect_answers`: every answer that is not correct, with its outcome and reason.
- :func:`network_standing`: the book's networks on the problems of a test set (no chapter).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import gmean

from .summary import classify_answers

#: The outcomes :func:`incorrect_answers` lists.
INCORRECT = ("wrong", "unresolved", "no_answer")


def _ratios(frame: pd.DataFrame, metric: str = "wall_time") -> pd.DataFrame:
    """Per (problem, solver) of one profile: the ``metric`` over the least of any correct answer to
    the problem (inf where not correct), for the solvers that apply (not ``unsupported``)."""
    rows = frame.assign(outcome=classify_answers(frame))
    rows = rows[rows["outcome"] != "unsupported"]
    correct = rows["outcome"] == "correct"
    times = rows[metric].astype(float).where(correct)
    if metric == "iterations":  # an answer found in no iteration counts one: ratios stay finite
        times = times.clip(lower=1.0)
    best = times.groupby(rows["problem"]).transform("min")
    return pd.DataFrame(
        {"problem": rows["problem"], "solver": rows["solver"], "ratio": (times / best).fillna(np.inf)}
    ).reset_index(drop=True)


def performance_profiles(
    frame: pd.DataFrame, profile: str, metric: str = "wall_time"
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each solver's performance profile at ``profile`` in ``metric`` (``wall_time``, or
    ``iterations`` for the solvers that report them on every correct answer): the ratios ``tau``
    (>= 1) at which its fraction of problems answered correctly steps up, and those fractions (of
    the problems it applies to)."""
    rows = frame[frame["profile"] == profile]
    if metric != "wall_time":
        correct = rows[classify_answers(rows) == "correct"]
        counted = correct.groupby("solver")[metric].apply(lambda v: v.notna().all()).astype(bool)  # none: empty
        rows = rows[rows["solver"].isin(counted.index[counted])]
    ratios = _ratios(rows, metric)
    profiles = {}
    for solver, group in ratios.groupby("solver", sort=True):
        reached = np.sort(group["ratio"].to_numpy(dtype=float))
        reached = reached[np.isfinite(reached)]
        fractions = np.arange(1, len(reached) + 1) / len(group)
        profiles[str(solver)] = (reached, fractions)
    return profiles


def shared_means(frame: pd.DataFrame) -> pd.DataFrame:
    """Per (solver, profile): ``shared_problems``, the problems every compared solver of the profile
    answered correctly, and ``gm_time_shared``, the geometric mean of wall time over them relative
    to the fastest solver's (NaN for a solver not compared: one that does not apply to every problem
    of the run, such as a chapter's own network, or where no problem is shared)."""
    rows = []
    for profile, group in frame.assign(outcome=classify_answers(frame)).groupby("profile", sort=False):
        problems = group["problem"].nunique()
        applies = group[group["outcome"] != "unsupported"].groupby("solver")["problem"].nunique()
        compared = sorted(applies.index[applies == problems])
        inside = group[group["solver"].isin(compared)]
        correct = inside[inside["outcome"] == "correct"].groupby("problem")["solver"].nunique()
        shared = set(correct.index[correct == len(compared)]) if compared else set()
        means = {
            solver: float(gmean(times.to_numpy(dtype=float)))
            for solver, times in inside[inside["problem"].isin(shared)].groupby("solver")["wall_time"]
        }
        fastest = min(means.values()) if means else np.nan
        for solver in sorted(group["solver"].unique()):
            rows.append(
                {
                    "solver": solver,
                    "profile": profile,
                    "compared": solver in compared,
                    "shared_problems": len(shared) if solver in compared else 0,
                    "gm_time_shared": means[solver] / fastest if solver in means else np.nan,
                }
            )
    return pd.DataFrame(rows, columns=["solver", "profile", "compared", "shared_problems", "gm_time_shared"])


def incorrect_answers(frame: pd.DataFrame) -> pd.DataFrame:
    """Every answer that is neither correct nor outside the solver's class: problem, chapter, solver,
    profile, outcome (:data:`INCORRECT`), the solver's status, and why (the failed certificate
    fields, the fields rounding leaves undecided with their values and bounds, or the solver's
    reason)."""
    rows = frame.assign(outcome=classify_answers(frame))
    rows = rows[rows["outcome"].isin(INCORRECT)]
    fields = rows["failed_fields"].fillna("").astype(str) if "failed_fields" in rows else ""
    reasons = rows["reason"].fillna("").astype(str)
    why = np.where(rows["outcome"] == "unresolved", [_undecided(row) for row in rows.to_dict("records")], reasons)
    why = np.where(fields != "", "certificate fails: " + fields, why)
    why = np.where(
        (rows["status"] == "primal_infeasible") & rows["primal_feasible"].eq(True),
        "claims infeasible; qpbench's LP check finds it feasible",
        why,
    )
    table = rows.assign(why=why)[["problem", "chapter", "solver", "profile", "outcome", "status", "why"]]
    return table.sort_values(["problem", "solver", "profile"]).reset_index(drop=True)


def _undecided(row: dict) -> str:
    """Why a row is ``unresolved``: each undecided field's value and rounding bound."""
    names = [name for name in str(row.get("unresolved_fields") or "").split(",") if name]
    parts = [f"{name} = {row.get(name, np.nan):.3g} +- {row.get(f'bound.{name}', np.nan):.2g}" for name in names]
    return "unresolved at this tolerance: " + ", ".join(parts) + " (qpbench show --exact)"


def compare_runs(before: pd.DataFrame, after: pd.DataFrame) -> pd.DataFrame:
    """Per (solver, profile) of two runs: the problems both answered correctly (``shared``), and the
    geometric mean and the median of the time ratio after / before over them (below 1: faster)."""
    keys = ["problem", "solver", "profile"]
    answered = [frame.assign(outcome=classify_answers(frame)) for frame in (before, after)]
    correct = [frame.loc[frame["outcome"] == "correct", [*keys, "wall_time"]] for frame in answered]
    pairs = correct[0].merge(correct[1], on=keys, suffixes=("_before", "_after"))
    pairs["ratio"] = pairs["wall_time_after"] / pairs["wall_time_before"]
    rows = [
        {
            "solver": solver,
            "profile": profile,
            "shared": len(group),
            "gm_ratio": float(gmean(group["ratio"].to_numpy(dtype=float))),
            "median_ratio": float(group["ratio"].median()),
        }
        for (solver, profile), group in pairs.groupby(["solver", "profile"], sort=True)
    ]
    return pd.DataFrame(rows, columns=["solver", "profile", "shared", "gm_ratio", "median_ratio"])


def environment_differences(before: dict, after: dict) -> list[str]:
    """What differs between two runs' environments (``environment.json``): the CPU, core count,
    Python, commit and package versions, one line each."""
    lines = [
        f"{key}: {before.get(key)} -> {after.get(key)}"
        for key in ("cpu", "cores", "python", "commit")
        if before.get(key) != after.get(key)
    ]
    packages = [before.get("packages", {}), after.get("packages", {})]
    lines += [
        f"{name}: {packages[0].get(name)} -> {packages[1].get(name)}"
        for name in sorted(set(packages[0]) | set(packages[1]))
        if packages[0].get(name) != packages[1].get(name)
    ]
    return lines


def size_exponents(frame: pd.DataFrame, profile: str) -> pd.DataFrame:
    """Per solver at ``profile``: how its wall time grows with problem size, ``n`` + rows (variables
    plus equality and inequality rows), over its correct answers: the exponent of the least-squares
    fit ``log t = a + exponent log size`` (NaN with fewer than two sizes), and the sizes covered."""
    rows = frame[(frame["profile"] == profile)]
    rows = rows[classify_answers(rows) == "correct"]
    size = (rows["n"] + rows["n_eq"] + rows["n_ineq"]).astype(float)
    table = []
    for solver, group in rows.assign(size=size).groupby("solver", sort=True):
        sizes = group["size"].to_numpy(dtype=float)
        distinct = np.unique(sizes)
        times = group["wall_time"].to_numpy(dtype=float)
        slope = np.polyfit(np.log(sizes), np.log(times), 1)[0] if len(distinct) > 1 else np.nan
        table.append(
            {
                "solver": solver,
                "exponent": float(slope),
                "smallest": int(distinct[0]),
                "largest": int(distinct[-1]),
                "answers": len(group),
            }
        )
    return pd.DataFrame(table, columns=["solver", "exponent", "smallest", "largest", "answers"])


#: Solvers whose names begin so are the book's networks (:mod:`qpbench.rnn`).
NETWORK_PREFIX = "rnn-"


def outside_the_book(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows of problems that belong to no chapter of the book (a test set's: Maros-Meszaros, ...)."""
    chapter = frame["chapter"] if "chapter" in frame else pd.Series(None, index=frame.index)
    return frame[chapter.isna()]


def network_standing(frame: pd.DataFrame) -> pd.DataFrame:
    """Per network (solver named ``rnn-*``) and profile, on the problems outside the book
    (:func:`outside_the_book`): the problems it applies to, how many it answered correctly, wrong,
    unresolved or not at all, the largest size (variables + rows) it answered correctly, the
    exponent of its time against size (:func:`size_exponents`), and the problems it answered
    correctly, by size."""
    rows = outside_the_book(frame)
    rows = rows[rows["solver"].astype(str).str.startswith(NETWORK_PREFIX)].assign(outcome=classify_answers(rows))
    rows = rows.assign(size=rows["n"] + rows["n_eq"] + rows["n_ineq"])
    table = []
    for (solver, profile), group in rows.groupby(["solver", "profile"], sort=True):
        applies = group[group["outcome"] != "unsupported"]
        correct = applies[applies["outcome"] == "correct"].sort_values(["size", "problem"])
        exponent = size_exponents(group, str(profile))["exponent"]
        table.append(
            {
                "solver": solver,
                "profile": profile,
                "problems": len(applies),
                **{outcome: int((applies["outcome"] == outcome).sum()) for outcome in ("correct", *INCORRECT)},
                "largest_correct": int(correct["size"].max()) if len(correct) else np.nan,
                "exponent": float(exponent.iloc[0]) if len(exponent) else np.nan,
                "correct_problems": ", ".join(correct["problem"]),
            }
        )
    columns = ["solver", "profile", "problems", "correct", *INCORRECT, "largest_correct", "exponent"]
    return pd.DataFrame(table, columns=[*columns, "correct_problems"])
