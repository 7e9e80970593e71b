"""Figures of a study (``qpbench sweep``): a metric against a grid parameter, heatmaps, success rates.

- one grid parameter: the study's measure against it per scenario, one line per solver, the
  criterion's threshold (or the book's value) as a dashed line, episodes that fail any of the
  study's claims and criteria as red crosses;
- two grid parameters: a heatmap of the measure per scenario and solver, failed cells marked;
- random draws only, or a grid of names or arrays: the success fraction per solver with its 95 %
  Wilson interval, and the episodes over the first two random parameters, coloured by success.
"""

from __future__ import annotations

import re
import textwrap

import numpy as np
import pandas as pd

from qpbench.problems.experiments.claims import CLAIMS
from qpbench.problems.experiments.study import Study

from .figures import STYLES, new_figure, to_png, with_fonts

#: Measure drawn when a scenario has neither a criterion nor a claim in the study.
DEFAULT_MEASURE = "steady_tracking_error_max"


def measures_of(study: Study, scenario: str, columns) -> list[tuple[str, str, float | None, str]]:
    """What is drawn for ``scenario``: ``(column, axis label, threshold or None, threshold legend)``
    for each of its criteria, then each of its claims' measured values (threshold: the book's
    number); :data:`DEFAULT_MEASURE` when it has neither."""
    measures: list[tuple[str, str, float | None, str]] = [
        (c.metric, c.metric, c.value, c.text.split(": ")[-1])
        for c in study.criteria
        if c.scenario in ("", scenario) and c.metric in columns
    ]
    for claim in CLAIMS:
        if claim.key in study.claims and claim.scenarios == (scenario,) and f"value:{claim.key}" in columns:
            number = re.search(r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?", claim.book_value)
            threshold = float(number[0]) if number else None
            measures.append(
                (f"value:{claim.key}", textwrap.fill(claim.quantity, 32), threshold, f"book: {claim.book_value}")
            )
    return measures or [(DEFAULT_MEASURE, DEFAULT_MEASURE, None, "")]


def _grid_ticks(ax, values, axis: str = "x") -> None:
    """Ticks at the grid's values, written plainly."""
    values = sorted(set(float(v) for v in values))
    setter = ax.set_xticks if axis == "x" else ax.set_yticks
    setter(values, [f"{v:g}" for v in values], minor=False, rotation=45 if axis == "x" and len(values) > 4 else 0)
    setter([], minor=True)


@with_fonts
def plot_sweep(study: Study, frame: pd.DataFrame) -> bytes:
    """The study's figure (module docstring) as PNG."""
    done = frame[frame["status"] == "done"]
    grid = [f"param:{path}" for path in study.grid]
    if not all(study.is_numeric(path) for path in study.grid):  # names or arrays: no axis to draw them on
        return _success_rates(study, frame)
    if len(grid) == 1:
        return _against_parameter(study, done, grid[0])
    if len(grid) == 2:
        return _heatmaps(study, done, grid)
    return _success_rates(study, frame)


def _against_parameter(study: Study, done: pd.DataFrame, column: str) -> bytes:
    scenarios = list(study.scenarios)
    columns = min(3, len(scenarios))
    rows = -(-len(scenarios) // columns)
    figure = new_figure(3.3 * columns, 2.7 * rows)
    axes = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    for ax, scenario in zip(axes, scenarios):
        measure, label, threshold, legend = measures_of(study, scenario, done.columns)[0]
        group = done[done["scenario"] == scenario]
        never = []
        for style, (solver, runs) in zip(STYLES * 4, group.groupby("solver", sort=False)):
            runs = runs.sort_values(column)
            x, y = runs[column].astype(float), runs[measure].astype(float)
            ax.plot(
                x, y.where(np.isfinite(y)), style, marker="o", ms=3, label=f"{solver} ({runs['solver_run'].iloc[0]})"
            )
            failed = ~runs["success"].astype(bool)
            ax.plot(x[failed], y[failed].where(np.isfinite(y[failed])), "x", color="tab:red", ms=7)
            never += list(x[np.isinf(y)])
        if threshold is not None:
            ax.axhline(threshold, color="grey", ls="--", lw=1, label=legend)
        if never:  # an infinite measure (never settles): a red triangle at the top of the axis
            ax.plot(never, [ax.get_ylim()[1]] * len(never), "^", color="tab:red", ms=6, clip_on=False, label="inf")
        values = group[column].astype(float)
        if (values > 0).all() and values.max() / values.min() > 20:
            ax.set_xscale("log")
        _grid_ticks(ax, values)
        ax.set_title(scenario)
        ax.set_xlabel(column.removeprefix("param:"))
        ax.set_ylabel(label, fontsize=8)
        ax.legend(loc="best")
    for ax in axes[len(scenarios) :]:
        ax.set_visible(False)
    return to_png(figure)


def _heatmaps(study: Study, done: pd.DataFrame, grid: list[str]) -> bytes:
    panels = [
        (scenario, solver, group, measure)
        for (scenario, solver), group in done.groupby(["scenario", "solver"], sort=False)
        for measure in measures_of(study, scenario, done.columns)
    ]
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    figure = new_figure(3.8 * columns, 3.1 * rows)
    axes = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    for ax, (scenario, solver, group, (measure, label, _, _)) in zip(axes, panels):
        table = group.pivot_table(index=grid[1], columns=grid[0], values=measure, aggfunc="median")
        ok = group.pivot_table(index=grid[1], columns=grid[0], values="success", aggfunc="all")
        values = table.to_numpy(dtype=float)
        image = ax.imshow(np.where(np.isfinite(values), values, np.nan), origin="lower", aspect="auto", cmap="viridis")
        for (i, j), value in np.ndenumerate(values):
            mark = "" if bool(ok.to_numpy()[i, j]) else " x"
            light = np.isfinite(value) and image.norm(value) > 0.6  # dark text on the light end of viridis
            ax.text(j, i, f"{value:.3g}{mark}", ha="center", va="center", fontsize=7, color="k" if light else "w")
        ax.set_xticks(range(len(table.columns)), [f"{v:g}" for v in table.columns], rotation=45)
        ax.set_yticks(range(len(table.index)), [f"{v:g}" for v in table.index])
        ax.set_xlabel(grid[0].removeprefix("param:"))
        ax.set_ylabel(grid[1].removeprefix("param:"))
        ax.set_title(f"{scenario}, {solver}\n{measure.removeprefix('value:')} (x: episode fails)")
        figure.colorbar(image, ax=ax, shrink=0.8).set_label(label, fontsize=8)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    return to_png(figure)


def _success_rates(study: Study, frame: pd.DataFrame) -> bytes:
    from qpbench.problems.experiments.sweep import summarize_sweep

    summary = summarize_sweep(study, frame)
    random = [f"param:{path}" for path in study.random][:2]
    solvers = list(summary["solver"])
    figure = new_figure(3.3 * (1 + len(solvers) * (len(random) == 2)), 2.8)
    axes = np.atleast_1d(figure.subplots(1, 1 + len(solvers) * (len(random) == 2), squeeze=False)).ravel()
    label = summary["scenario"] + "\n" + summary["solver"] if summary["scenario"].nunique() > 1 else summary["solver"]
    error = np.vstack(
        [summary["success_fraction"] - summary["ci_low"], summary["ci_high"] - summary["success_fraction"]]
    )
    axes[0].bar(range(len(summary)), summary["success_fraction"], yerr=error, capsize=4, color="tab:blue")
    axes[0].set_xticks(range(len(summary)), label, rotation=20)
    axes[0].set_ylim(0, 1.05)
    axes[0].set_ylabel("success fraction (95 % Wilson)")
    axes[0].set_title(f"{len(frame) // max(len(summary), 1)} draws each")
    if len(random) == 2:
        for ax, solver in zip(axes[1:], solvers):
            runs = frame[frame["solver"] == solver]
            success = runs["success"].fillna(False).astype(bool) if "success" in runs else np.zeros(len(runs), bool)
            ax.scatter(runs[random[0]], runs[random[1]], c=np.where(success, "tab:green", "tab:red"), s=4)
            ax.set_title(f"{solver}: green holds, red fails")
            ax.set_xlabel(random[0].removeprefix("param:"))
            ax.set_ylabel(random[1].removeprefix("param:"))
    return to_png(figure)
