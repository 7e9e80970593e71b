"""Summary of a run: success rate, shifted geometric means (qpbenchmark's, shift 10), worst residuals."""

from __future__ import annotations

import numpy as np
import pandas as pd
from qpbenchmark.shgeom import shgeom

from .tolerances import get_profile

SHIFT = 10.0
RESIDUALS = ("primal_residual", "dual_residual", "duality_gap")


def summarize(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per (solver, profile).

    Columns: ``problems``; ``success_%`` (certified at the profile); ``unsupported`` (problems
    outside the solver's class: quadprog on a PSD ``P``, a chapter's network on another chapter)
    and ``applicable_success_%`` (certified among the others); ``solved_uncertified``
    (the solver said solved but the certificate fails: flagged); ``failed`` (no solution);
    ``sgm_time`` (shifted geometric mean of wall time, shift 10 s, time limit for uncertified
    answers, relative to the best solver of the profile, as qpbenchmark); ``median_time_us``
    (median wall time of certified answers, microseconds); ``worst_*`` (largest residual
    among the answers the solver called solved).
    """
    rows = []
    for (solver, profile_name), group in frame.groupby(["solver", "profile"], sort=True):
        profile = get_profile(profile_name)
        certified = group["certified"].astype(bool)
        solved = group["status"] == "solved"
        times = np.where(certified, group["wall_time"], profile.time_limit)
        row = {
            "solver": solver,
            "profile": profile_name,
            "problems": len(group),
            "success_%": 100.0 * certified.mean(),
            "unsupported": int((group["status"] == "unsupported").sum()),
            "applicable_success_%": (100.0 * certified[group["status"] != "unsupported"].mean()
                                     if (group["status"] != "unsupported").any() else np.nan),
            "solved_uncertified": int((solved & ~certified).sum()),
            "failed": int((~solved).sum()),
            "sgm_time": shgeom(np.asarray(times, dtype=float), SHIFT),
            "median_time_us": 1e6 * group.loc[certified, "wall_time"].median() if certified.any() else np.nan,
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
    """Markdown table with compact floats."""
    if table.empty:
        return "(none)"
    return table.to_markdown(index=False, floatfmt=".3g")


def render_markdown(frame: pd.DataFrame, environment: dict, wall_time: float | None = None) -> str:
    """Markdown report of a run: environment, per-solver summary, flagged and failed answers."""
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
        "success_% counts answers that pass the certificate at the profile's tolerances. "
        "sgm_time is the shifted geometric mean of wall time (shift 10 s, time limit for answers "
        "that are not certified), relative to the best solver: with millisecond solves it stays "
        "near 1 unless a solver fails; median_time_us gives the absolute scale.",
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
    return "\n".join(lines)
