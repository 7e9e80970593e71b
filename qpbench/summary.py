"""Summary of a run: success rate, shifted geometric means (qpbenchmark's, shift 10), worst residuals."""

from __future__ import annotations

import textwrap

import numpy as np
import pandas as pd
from qpbenchmark.shgeom import shgeom

from .tolerances import get_profile

SHIFT = 10.0
RESIDUALS = ("primal_residual", "dual_residual", "duality_gap")


#: What each answer counts as in the summary, by :func:`classify_answers`.
OUTCOMES = ("correct", "wrong", "unresolved", "no_answer", "unsupported")


def classify_answers(frame: pd.DataFrame) -> pd.Series:
    """``correct``, ``wrong``, ``unresolved``, ``no_answer`` or ``unsupported`` for each row of a run.

    - correct: a certified answer, or ``primal_infeasible`` on a problem that qpbench's LP check
      finds infeasible (the right answer there);
    - wrong: ``solved`` with a certificate that fails, ``primal_infeasible`` on a problem the LP
      check finds feasible, ``dual_infeasible`` where the reference certifies an optimum;
    - unresolved: ``solved``, no field fails, but rounding leaves one undecided at the profile's
      tolerance (:meth:`~qpbench.certificate.Certificate.unresolved`; ``qpbench show --exact``);
    - unsupported: outside the solver's class (its ``unsupported`` status) or outside convex QP
      (an indefinite ``P``: no answer can be certified);
    - no_answer: the rest (iteration or time limit, errors, inaccurate answers, ...).
    """
    status = frame["status"]
    certified = frame["certified"].astype(bool)
    feasible = frame["primal_feasible"] if "primal_feasible" in frame else pd.Series(None, index=frame.index)
    convex = frame["convex"].astype(bool) if "convex" in frame else pd.Series(True, index=frame.index)
    reference = frame["reference_certified"].astype(bool)
    outcome = pd.Series("no_answer", index=frame.index)
    claims_infeasible = status == "primal_infeasible"
    outcome[certified | (claims_infeasible & feasible.eq(False))] = "correct"  # None: the LP check did not conclude
    wrong = (
        ((status == "solved") & ~certified)
        | (claims_infeasible & feasible.eq(True))
        | ((status == "dual_infeasible") & reference)
    )
    outcome[wrong] = "wrong"
    if "unresolved_fields" in frame:  # results written before rounding bounds have none
        failed = frame["failed_fields"].fillna("").astype(str) != ""
        undecided = frame["unresolved_fields"].fillna("").astype(str) != ""
        outcome[(status == "solved") & ~certified & ~failed & undecided] = "unresolved"
    outcome[(status == "unsupported") | ~convex] = "unsupported"
    return outcome


def summarize(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per (solver, profile).

    Columns: ``problems``; ``correct``, ``wrong``, ``unresolved``, ``no_answer``, ``unsupported``
    (:func:`classify_answers`); ``success_%`` (correct among the problems the solver applies
    to, that is all but the unsupported ones); ``sgm_time`` (shifted geometric mean of wall time
    over the same problems, shift 10 s, the time limit for an answer that is not correct,
    relative to the best solver of the profile, as qpbenchmark); ``median_time_us`` (median wall
    time of correct answers, microseconds); ``worst_*`` (largest residual among the answers the
    solver called solved).
    """
    rows = []
    frame = frame.assign(outcome=classify_answers(frame))
    for (solver, profile_name), group in frame.groupby(["solver", "profile"], sort=True):
        profile = get_profile(profile_name)
        counts = group["outcome"].value_counts()
        applicable = group[group["outcome"] != "unsupported"]
        correct = applicable["outcome"] == "correct"
        times = np.where(correct, applicable["wall_time"], profile.time_limit)
        solved = group["status"] == "solved"
        row = {
            "solver": solver,
            "profile": profile_name,
            "problems": len(group),
            **{outcome: int(counts.get(outcome, 0)) for outcome in OUTCOMES},
            "success_%": 100.0 * correct.mean() if len(applicable) else np.nan,
            "sgm_time": shgeom(np.asarray(times, dtype=float), SHIFT) if len(applicable) else np.nan,
            "median_time_us": 1e6 * applicable.loc[correct, "wall_time"].median() if correct.any() else np.nan,
        }
        for name in RESIDUALS:
            values = group.loc[solved, name] if name in group else pd.Series(dtype=float)
            row[f"worst_{name}"] = values.max() if len(values) else np.nan
        rows.append(row)
    summary = pd.DataFrame(rows)
    if not summary.empty:
        best = summary.groupby("profile")["sgm_time"].transform("min")
        summary["sgm_time"] = summary["sgm_time"] / best
    return summary


#: How to read the summary table (the run summary and the report print it).
SUMMARY_EXPLAINED = (
    "correct: the answer passes qpbench's certificate at the profile (each residual at most eps_abs + "
    "eps_rel * scale, its largest term; eps_rel = 0 for a profile named *-absolute), or the solver "
    "reports primal infeasibility where qpbench's LP check finds the constraints infeasible. wrong: "
    "solved but not certified, or infeasibility claimed on a feasible problem. unresolved: no field "
    "fails, but one is within its rounding-error bound of its limit (`qpbench show --exact` decides "
    "it). unsupported: outside "
    "the solver's class (quadprog on a PSD P, a chapter's network on another chapter) or a non-convex "
    "QP; no_answer: the rest (limits, errors, inaccurate). success_% = correct over the problems the "
    "solver applies to (all but unsupported). Times: one untimed warm-up solve, then the median of "
    "--repeats timed solves (a failed solve is timed once); qpbenchmark instead times one cold call. "
    "sgm_time is qpbenchmark's shifted geometric mean of wall time over the same problems (shift 10 s), "
    "an answer that is not correct charged the time limit (10 s), relative to the best solver of the "
    "profile: with sub-millisecond solves one failure outweighs any speed, so it ranks failures, not "
    "speed (the report's Timing section has the mean over the problems every solver answered "
    "correctly, and performance profiles); median_time_us gives the absolute scale."
)


def flagged(frame: pd.DataFrame) -> pd.DataFrame:
    """Answers a solver called solved whose certificate fails, with the failing fields."""
    mask = (frame["status"] == "solved") & ~frame["certified"].astype(bool)
    columns = ["problem", "solver", "profile", "failed_fields", *[c for c in RESIDUALS if c in frame]]
    return frame.loc[mask, columns].reset_index(drop=True)


def failures(frame: pd.DataFrame) -> pd.DataFrame:
    """Solves that returned no solution, with their status and reason."""
    mask = frame["status"] != "solved"
    return frame.loc[mask, ["problem", "solver", "profile", "status", "reason"]].reset_index(drop=True)


def format_table(table: pd.DataFrame) -> str:
    """Markdown table with compact floats (the full table, for files)."""
    if table.empty:
        return "(none)"
    return table.to_markdown(index=False, floatfmt=".3g")


#: Columns a table printed on the terminal fits in.
TERMINAL_WIDTH = 100
#: Characters a text cell keeps at least when a terminal table is cut to fit.
MIN_CELL = 16


def terminal_table(table: pd.DataFrame, full: str = "", width: int = TERMINAL_WIDTH) -> str:
    """:func:`format_table` cut to ``width`` columns: long text cells first (never the first
    column's), then the last columns.

    A line under a cut table says what was cut and where the full table is (``full``).
    """
    text = format_table(table)
    table = table.copy()
    cut = False
    while _width(text) > width:  # cut the longest text cells to one common length, just enough
        excess = _width(text) - width
        cuttable = table.columns[1:]  # the first column names the row: never cut
        lengths = [max((len(v) for v in table[c] if isinstance(v, str)), default=0) for c in cuttable] or [0]
        limit = max(lengths)
        while limit > MIN_CELL and sum(max(0, n - limit) for n in lengths) < excess:
            limit -= 1
        if limit == max(lengths):
            break
        for column in cuttable:
            table[column] = [
                v[: limit - 1] + "~" if isinstance(v, str) and len(v) > limit else v for v in table[column]
            ]
        text, cut = format_table(table), True
    dropped: list[str] = []
    while _width(text) > width and table.shape[1] > 2:
        dropped.insert(0, str(table.columns[-1]))
        table = table.iloc[:, :-1]
        text = format_table(table)
    if cut or dropped:
        what = ["cells cut (~)"] * cut + ([f"columns {', '.join(dropped)} left out"] if dropped else [])
        note = f"({'; '.join(what)} to fit {width} columns; full table: {full or 'write it with --out'})"
        text += "\n" + textwrap.fill(note, width=width, break_on_hyphens=False)
    return text


def _width(text: str) -> int:
    return max(len(line) for line in text.splitlines())


def render_markdown(
    frame: pd.DataFrame, environment: dict, wall_time: float | None = None, invalid: list | None = None
) -> str:
    """Markdown report of a run: environment, per-solver summary, flagged and failed answers,
    and the files of the suite that were skipped as invalid (``(file, reason)`` pairs)."""
    packages = ", ".join(f"{k} {v}" for k, v in environment.get("packages", {}).items() if v)
    lines = [
        "# qpbench run summary",
        "",
        f"- Machine: {environment.get('cpu')} ({environment.get('cores')} cores), {environment.get('platform')}",
        f"- Python {environment.get('python')}, commit {environment.get('commit')}, {environment.get('date')}",
        f"- Packages: {packages}",
        f"- Problems: {frame['problem'].nunique()}, solvers: {frame['solver'].nunique()}, "
        f"profiles: {', '.join(sorted(frame['profile'].unique()))}"
        + (f", run wall time {wall_time:.1f} s" if wall_time is not None else ""),
        "",
        "## Per solver and profile",
        "",
        SUMMARY_EXPLAINED,
        "",
        format_table(summarize(frame)),
        "",
        "## Solved but not certified (flagged)",
        "",
        format_table(flagged(frame)),
        "",
        "## No solution returned",
        "",
        format_table(failures(frame)),
        "",
    ]
    if invalid:
        lines += [
            "## Invalid problem files (skipped)",
            "",
            format_table(pd.DataFrame(invalid, columns=["file", "reason"])),
            "",
        ]
    return "\n".join(lines)
