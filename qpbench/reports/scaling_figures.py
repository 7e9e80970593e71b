"""The cost-growth figure of ``qpbench bench scaling``: solve time against rows and against n.

Log-log, one line per solver (certified answers as filled markers, the others open), and the
physical reference on the same axes: one dense LU factorisation of the problem's KKT matrix on
the machine of the run (``kkt-lu``, dashed black).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .figures import new_figure, to_png, with_fonts

#: Markers that tell the solvers apart (lines are solid; the KKT reference is dashed black).
MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "<", ">", "h")


@with_fonts
def plot_scaling(times: pd.DataFrame) -> bytes:
    """Time against rows at the middle ``n``, and against ``n`` at the middle row count (PNG)."""
    sizes, row_counts = sorted(times["n"].unique()), sorted(r for r in times["rows"].unique() if r > 0)
    n_mid, rows_mid = sizes[len(sizes) // 2], row_counts[len(row_counts) // 2] if row_counts else 0
    figure = new_figure(9.0, 3.6)
    left, right = figure.subplots(1, 2)
    panels = (
        (left, times["n"] == n_mid, "rows", f"n = {n_mid}"),
        (right, times["rows"] == rows_mid, "n", f"rows = {rows_mid}"),
    )
    for ax, chosen, axis, title in panels:
        part = times[chosen & (times[axis] > 0)]
        for i, (solver, group) in enumerate(part.groupby("solver", sort=False)):
            group = group.sort_values(axis)
            reference = solver == "kkt-lu"
            style, marker = ("--", "") if reference else ("-", MARKERS[i % len(MARKERS)])
            color = "black" if reference else None
            line = ax.plot(group[axis], group["time_s"], style, color=color, marker=marker, ms=4, label=solver)[0]
            bad = ~group["certified"].astype(bool)
            ax.plot(group[axis][bad], group["time_s"][bad], "o", ms=5, mfc="white", color=line.get_color())
        ax.set_xscale("log")
        ax.set_yscale("log")
        values = sorted(part[axis].unique())
        ax.set_xticks(values, [f"{v:g}" for v in values])
        ax.set_xticks([], minor=True)
        ax.set_xlabel(axis)
        ax.set_ylabel("median solve time (s)")
        ax.set_title(f"{title} (open: not certified; dashed: one KKT LU)")
    left.legend(loc="upper left", fontsize=7, ncol=2)
    for ax in (left, right):
        ax.grid(True, which="major", alpha=0.3)
    return to_png(figure)


def kkt_rate(times: pd.DataFrame) -> float:
    """The dense factorisation's speed on the run's machine (GFLOP/s) at the largest KKT size."""
    lu = times[times["solver"] == "kkt-lu"]
    if lu.empty:
        return np.nan
    largest = lu.loc[lu["kkt_flops"].idxmax()]
    return float(largest["kkt_flops"] / largest["time_s"] / 1e9)
