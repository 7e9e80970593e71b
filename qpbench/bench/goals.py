"""The speed goals of the neural solvers and the closed loop, judged on one run of ``qpbench bench rnn``.

The goals are the ones issues 12, 13 and 26 set. Each is read off the tables that the same run
measured (cold solves, network steps, closed loops), never timed in a test. A goal whose table
lacks the row (a smaller ``--suite``) is ``not measured``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

#: The closed loop the per-tick goals are judged on.
LOOP_SCENARIO = "ch4-single-obstacle"


@dataclass(frozen=True)
class Goal:
    """A speed goal: what is measured, from which table, and the bound it must meet."""

    name: str
    table: str
    measure: Callable[[pd.DataFrame], tuple[float, str]]
    bound: float
    at_most: bool = True

    def judge(self, tables: dict[str, pd.DataFrame]) -> dict[str, object]:
        """One row of the goals table: the measured value, where it comes from, the goal, and the verdict."""
        value, source = self.measure(tables[self.table]) if self.table in tables else (np.nan, "")
        if not np.isfinite(value):
            verdict = "not measured"
        else:
            verdict = "met" if (value <= self.bound if self.at_most else value >= self.bound) else "not met"
        goal = f"{'<=' if self.at_most else '>='} {self.bound:g}"
        # The verdict before the source: a narrow terminal drops the rightmost columns.
        return {"goal": self.name, "measured": value, "target": goal, "verdict": verdict, "of": source}


def _best_network(chapter: int, complete: bool = False) -> Callable[[pd.DataFrame], tuple[float, str]]:
    """The least ratio to DAQP of the networks that certify some of ``chapter``'s feasible problems
    or, with ``complete``, every one (none: not met, where the chapter was measured)."""

    def measure(cold: pd.DataFrame) -> tuple[float, str]:
        rows = cold[(cold["chapter"] == chapter) & cold["solver"].str.startswith("rnn-")]
        rows = rows[rows["certified"] == rows["problems"]] if complete else rows[rows["certified"] > 0]
        if rows.empty:
            measured = complete and bool((cold["chapter"] == chapter).any())
            return (np.inf, "no network certifies all") if measured else (np.nan, "")
        best = rows.loc[rows["ratio_to_daqp"].idxmin()]
        return float(best["ratio_to_daqp"]), str(best["solver"])

    return measure


def _certified_share(chapter: int) -> Callable[[pd.DataFrame], tuple[float, str]]:
    """The largest share of ``chapter``'s feasible problems one network certifies."""

    def measure(cold: pd.DataFrame) -> tuple[float, str]:
        rows = cold[(cold["chapter"] == chapter) & cold["solver"].str.startswith("rnn-")]
        if rows.empty:
            return np.nan, ""
        share = rows["certified"] / rows["problems"]
        best = rows.loc[share.idxmax()]
        return float(share.max()), f"{best['solver']} ({best['certified']} of {best['problems']})"

    return measure


def _to_pink(column: str) -> Callable[[pd.DataFrame], tuple[float, str]]:
    """The largest ratio of qpbench's arm tick to Pink's over the arm scenarios."""

    def measure(arms: pd.DataFrame) -> tuple[float, str]:
        ratios = arms.set_index("scenario")[column].dropna()
        return (float(ratios.max()), str(ratios.idxmax())) if len(ratios) else (np.nan, "")

    return measure


def _printed_network(chapter: int) -> Callable[[pd.DataFrame], tuple[float, str]]:
    def measure(cold: pd.DataFrame) -> tuple[float, str]:
        name = f"rnn-ch{chapter}-printed"
        rows = cold[(cold["chapter"] == chapter) & (cold["solver"] == name) & (cold["certified"] > 0)]
        return (float(rows["ratio_to_daqp"].iloc[0]), name) if len(rows) else (np.nan, "")

    return measure


def _step_exponent(steps: pd.DataFrame) -> tuple[float, str]:
    exponents = steps.groupby("network")["exponent_in_nnz"].first().dropna()
    if exponents.empty:
        return np.nan, ""
    return float(exponents.max()), str(exponents.idxmax())


def _batch(table: pd.DataFrame) -> tuple[float, str]:
    """The best batch's ratio to its single solves, and, where measured, what the cores alone would give it."""
    if table.empty:
        return np.nan, ""
    best = table.loc[table["ratio"].idxmin()]
    source = str(best["network"])
    if "cores_bound" in best:
        source += f" (the {best['cores']:d} cores alone: {best['cores_bound']:.2f})"
    return float(best["ratio"]), source


def _loop(column: str) -> Callable[[pd.DataFrame], tuple[float, str]]:
    """``column`` of :data:`LOOP_SCENARIO`'s row; for a real-time factor (``rtf_<solver>``) the
    source also names that solver's calls alone (``solver_rtf_<solver>``), the most the loop can
    reach on the machine that ran it."""

    def measure(loops: pd.DataFrame) -> tuple[float, str]:
        rows = loops[loops["scenario"] == LOOP_SCENARIO]
        if not len(rows):
            return np.nan, ""
        source, ceiling = LOOP_SCENARIO, f"solver_{column}"
        if column.startswith("rtf_") and ceiling in rows and np.isfinite(rows[ceiling].iloc[0]):
            source += f" (the solver's calls alone: {rows[ceiling].iloc[0]:.1f})"
        return float(rows[column].iloc[0]), source

    return measure


GOALS = (
    Goal("best network / DAQP, ch. 2 cold solve (x)", "cold", _best_network(2), 1.5),
    Goal("best network / DAQP, ch. 4 cold solve (x)", "cold", _best_network(4), 1.5),
    *(
        Goal(f"fastest network certifying all of ch. {c} / DAQP (x)", "cold", _best_network(c, complete=True), 1.0)
        for c in range(1, 7)
    ),
    Goal("feasible ch. 6 problems one network certifies (share)", "cold", _certified_share(6), 1.0, at_most=False),
    Goal("ch. 6 network certifying all / DAQP (x)", "cold", _best_network(6, complete=True), 2.0),
    Goal("book network as printed / DAQP, ch. 2 (x)", "cold", _printed_network(2), 5.0),
    Goal("book network as printed / DAQP, ch. 4 (x)", "cold", _printed_network(4), 5.0),
    Goal("exponent of step time in nonzeros", "steps", _step_exponent, 1.1),
    Goal("batch / the same solves one by one, ch. 4 (x)", "batch", _batch, 0.5),
    Goal("real-time factor with DAQP in the loop (x)", "loops", _loop("rtf_daqp"), 20.0, at_most=False),
    Goal("real-time factor with the network in the loop (x)", "loops", _loop("rtf_net"), 10.0, at_most=False),
    Goal("tick outside the solver with DAQP (us)", "loops", _loop("outside_us_daqp"), 30.0),
    Goal("arm tick with DAQP / Pink's on the same arm (x)", "arms", _to_pink("daqp_to_pink"), 0.5),
    Goal("arm tick with the network / Pink's on the same arm (x)", "arms", _to_pink("net_to_pink"), 0.5),
)


def judge_goals(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Every goal of :data:`GOALS` whose table the run measured (``bench loop`` measures one), judged on them."""
    return pd.DataFrame([goal.judge(tables) for goal in GOALS if goal.table in tables])
