"""``qpbench report``: the sections of the report, from run results plus what the report runs itself.

From the results of ``qpbench run`` (one or more directories): environment, success rates,
shifted geometric means of time and residuals, time distributions. Run by the report: RNN
convergence curves on one feasible problem per chapter, the RNN verdict table, the book's
closed loops (figures) and the claims table. ``quick`` shortens the closed loops to one second,
judges the networks on a few problems per chapter and leaves the claims out (said in the report).
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from qpbenchmark.shgeom import shgeom

from qpbench.problems.chapters import CHAPTERS, get_scenario
from qpbench.problems.claims import evaluate_claims
from qpbench.problems.errata import ERRATA
from qpbench.problems.simulation import loop_solver, simulate
from qpbench.reference import compute_reference
from qpbench.results import load_results
from qpbench.rnn import RNNSolver
from qpbench.rnn.verification import verify
from qpbench.suites import load_suite
from qpbench.summary import OUTCOMES, RESIDUALS, SHIFT, SUMMARY_EXPLAINED, flagged, summarize
from qpbench.tolerances import PROFILES

from .document import Code, Figure, Section, Table, Text, write_report
from .figures import plot_closed_loop, plot_convergence, plot_time_distributions


#: The closed loops drawn, one per chapter (each also behind a claim).
@dataclass(frozen=True)
class ReportOptions:
    """What the report runs: ``quick`` (short loops, few verdicts, no claims), the loop solver, the suite."""

    quick: bool = False
    loop_solver: str = "daqp"
    suite: str = "default"


def load_frames(results: Sequence[str | Path]) -> tuple[pd.DataFrame, dict]:
    """The concatenated results of run directories (or parquet files) and the first one's environment."""
    frames = [load_results(path) for path in results]
    frame = pd.concat(frames, ignore_index=True).drop_duplicates(["problem", "solver", "profile"], keep="last")
    return frame, frames[0].attrs.get("environment", {})


def build_report(results: Sequence[str | Path], out_dir: str | Path, options: ReportOptions = ReportOptions()):
    """Write ``index.html`` and ``report.md`` to ``out_dir``; return their paths."""
    frame, environment = load_frames(results)
    problems = load_suite(options.suite)
    sections = [
        environment_section(environment, frame),
        suite_section(problems),
        success_section(frame),
        sgm_section(frame),
        Section(
            "Time distributions per chapter",
            [Figure("times.png", plot_time_distributions(frame), "wall time of certified answers, mid profile")],
        ),
        *rnn_sections(problems, options),
        *closed_loop_sections(options),
        errata_section(options),
    ]
    return write_report("qpbench report", sections, out_dir)


def errata_section(options: ReportOptions) -> Section:
    """The errata ledger; a full report also runs each row's demonstration (short closed loops)."""
    rows = []
    for erratum in ERRATA:
        row = {
            "equations": erratum.equations,
            "as printed": erratum.printed,
            "as used": erratum.used,
            "why": erratum.why,
            "printed form": erratum.outcome,
        }
        if not options.quick:
            demo = erratum.demonstrate(fast=True)
            row.update({"printed, measured": demo.printed, "used, measured": demo.used, "printed form": demo.outcome})
        rows.append(row)
    note = (
        "Each row's demonstration runs the printed form beside the used one (`qpbench errata --demo KEY`; "
        "here with the short closed loops of `--fast`)."
        if not options.quick
        else "Demonstrations not run in a quick report: `qpbench errata --demo all`."
    )
    return Section(
        "Errata",
        [
            Text("The equations qpbench uses in another form than the book prints, and why. " + note),
            Table(pd.DataFrame(rows)),
        ],
    )


def environment_section(environment: dict, frame: pd.DataFrame) -> Section:
    """Machine, packages, commit, and what the results hold."""
    packages = pd.DataFrame([{"package": k, "version": v} for k, v in environment.get("packages", {}).items() if v])
    return Section(
        "Environment",
        [
            Text(
                f"Machine: {environment.get('cpu', '?')} ({environment.get('cores', '?')} cores), "
                f"{environment.get('platform', '?')}; Python {environment.get('python', '?')}; qpbench commit "
                f"{environment.get('commit', '?')}; run on {environment.get('date', '?')}."
            ),
            Text(
                f"Results: {frame['problem'].nunique()} problems x {frame['solver'].nunique()} solvers x "
                f"{frame['profile'].nunique()} profiles = {len(frame)} answers."
            ),
            Table(packages, "package versions"),
        ],
    )


def suite_section(problems: list) -> Section:
    """Each chapter's formulation (its builder's docstring, with the book's equations) and its problems."""
    blocks = [
        Text(
            "Every problem is one control tick's QP `min 1/2 x'Px + q'x s.t. Gx <= h, Ax = b, "
            "lb <= x <= ub` built from Pinocchio kinematics; `qpbench show PROBLEM` prints one."
        )
    ]
    rows = []
    for record in CHAPTERS:
        chapter, module = record.number, sys.modules[record.builder.__module__]
        in_chapter = [qp for qp in problems if qp.metadata.chapter == chapter]
        blocks += [
            Text(f"Chapter {chapter}, book equations {' '.join(module.EQUATIONS)}:"),
            Code(_formulation(module.__doc__)),
        ]
        rows.append(
            {
                "chapter": chapter,
                "problems": len(in_chapter),
                "harvested": sum(1 for qp in in_chapter if "random" not in qp.problem_id),
                "seeded random": sum(1 for qp in in_chapter if "random" in qp.problem_id),
                "n": ", ".join(sorted({str(qp.n) for qp in in_chapter})),
                "eq rows": ", ".join(sorted({str(qp.n_eq) for qp in in_chapter})),
                "ineq rows": ", ".join(sorted({str(qp.n_ineq) for qp in in_chapter})),
            }
        )
    blocks.insert(1, Table(pd.DataFrame(rows), "problems per chapter"))
    return Section("Suite", blocks)


def _formulation(docstring: str) -> str:
    """A builder's docstring as plain text: no reST directives, single backticks."""
    lines = [line for line in inspect.cleandoc(docstring).splitlines() if not line.strip().startswith(".. ")]
    return "\n".join(lines).replace("``", "`").replace("\\\\", "\\")


def success_section(frame: pd.DataFrame) -> Section:
    """Success per solver (rows) and profile (columns), what each answer counted as, and the answers flagged."""
    summary = summarize(frame)
    success = (
        summary.pivot(index="solver", columns="profile", values="success_%").rename_axis(columns=None).reset_index()
    )
    outcomes = summary[["solver", "profile", "problems", *OUTCOMES]].sort_values(["profile", "solver"])
    return Section(
        "Success rate per solver and profile",
        [
            Text(SUMMARY_EXPLAINED),
            Table(success, "success_%: correct answers over the problems each solver applies to"),
            Table(outcomes, "correct / wrong / no answer / unsupported, per profile"),
            Table(flagged(frame).head(40), "solved but not certified (first 40)"),
        ],
    )


def sgm_section(frame: pd.DataFrame) -> Section:
    """qpbenchmark's shifted geometric means (shift 10) of wall time and of the residuals."""
    summary = summarize(frame)[["solver", "profile", "sgm_time", "median_time_us"]]
    rows = []
    for (solver, profile), group in frame[frame["status"] == "solved"].groupby(["solver", "profile"]):
        rows.append(
            {
                "solver": solver,
                "profile": profile,
                **{
                    f"sgm_{name}": shgeom(group[name].dropna().to_numpy(dtype=float), SHIFT)
                    for name in RESIDUALS
                    if name in group and group[name].notna().any()
                },
            }
        )
    residuals = pd.DataFrame(rows)
    merged = summary.merge(residuals, on=["solver", "profile"], how="left")
    return Section(
        "Shifted geometric means",
        [
            Text(
                f"Time: shifted geometric mean (shift {SHIFT:g} s, the time limit for answers not certified), "
                "relative to the best solver of the profile, as qpbenchmark; median_time_us gives the absolute "
                "scale. Residuals: shifted geometric mean (shift 10) over the answers each solver called solved."
            ),
            Table(merged.sort_values(["profile", "sgm_time"])),
        ],
    )


def rnn_sections(problems: list, options: ReportOptions) -> list[Section]:
    """Convergence curves on one feasible problem per chapter, and the verdict table."""
    blocks = [
        Text(
            "Each network integrated cold (explicit Euler, stable step) at the high profile; curves "
            "show the natural residual and the distance to the reference optimum against RNN time in "
            "units of eps."
        )
    ]
    subset = []
    for record in CHAPTERS:
        chapter, variants = record.number, record.curves
        feasible = [qp for qp in problems if qp.metadata.chapter == chapter and compute_reference(qp).certified]
        if not feasible:
            continue
        qp = feasible[len(feasible) // 2]
        subset += feasible[:3] if options.quick else feasible
        x_ref = compute_reference(qp).x
        histories = {}
        for variant in variants:
            result = RNNSolver(variant, history_every=25).solve(qp, PROFILES["high"])
            history = result.extras.get("history")
            if history is not None and len(history):
                distance = np.max(np.abs(result.extras["history_x"] - x_ref), axis=1)
                histories[variant] = np.column_stack([history[:, 0], history[:, 1], distance])
        blocks.append(
            Figure(
                f"rnn-ch{chapter}.png",
                plot_convergence(histories, qp.problem_id),
                f"chapter {chapter}: {qp.problem_id}",
            )
        )
    _, summary = verify(subset, sorted({v for record in CHAPTERS for v in record.curves}))
    verdicts = Section(
        "RNN verdicts",
        [
            Text(
                "Verdict of each network per chapter suite (Euler, high profile; `qpbench verify-rnn` for every "
                "network)" + (" - quick report: on three problems per chapter." if options.quick else ".")
            ),
            Table(summary),
        ],
    )
    return [Section("RNN convergence", blocks), verdicts]


def closed_loop_sections(options: ReportOptions) -> list[Section]:
    """The book's closed loops as figures, and the claims table (not in a quick report)."""
    runs: dict = {}
    claims = None
    if not options.quick:
        claims = pd.DataFrame(evaluate_claims(lambda scenario: loop_solver(options.loop_solver, scenario), runs=runs))
    blocks = []
    for name in (record.report_loop for record in CHAPTERS):
        if name not in runs:
            scenario = get_scenario(name, duration=1.0) if options.quick else get_scenario(name)
            runs[name] = (simulate(scenario, loop_solver(options.loop_solver, scenario), PROFILES["mid"]), scenario)
        trajectory, scenario = runs[name]
        blocks.append(
            Figure(
                f"{name}.png",
                plot_closed_loop(trajectory, scenario, options.loop_solver),
                f"{name}: book Sect. {scenario.section}, {scenario.duration:g} s with "
                f"{options.loop_solver} in the loop ({trajectory.failures} failed ticks)",
            )
        )
    claim_blocks = [Text("Not run in a quick report (`qpbench report` without `--quick`, or `qpbench claims`).")]
    if claims is not None:
        claim_blocks = [
            Text(
                f"Every numeric claim of the book's numerical sections, with {options.loop_solver} "
                "in the loop; a claim not reproduced is reported with the measurement and the reason."
            ),
            Table(claims[["claim", "section", "quantity", "book", "measured", "verdict", "reason"]]),
        ]
    return [Section("Closed loops", blocks), Section("Claims", claim_blocks)]
