"""``qpbench list | show | run | export``: the suite's problems, one problem, the certified run, export."""

from __future__ import annotations

import argparse
import sys

from ..defaults import EXPORT_FORMATS
from ..tolerances import PROFILES
from .common import (
    ABSOLUTE_HELP,
    SUITE_HELP,
    add_cluster_options,
    add_command,
    add_execution_options,
    add_repeats_option,
    add_selection_options,
    check_engine,
    load_problems,
    selected_problems,
    writable_dir,
)


def _problems_table(args: argparse.Namespace):
    """One row per problem ``--suite``, ``--chapter`` and ``--problem`` select: id, chapter, variables,
    equality and inequality rows, diagnostics."""
    import pandas as pd

    from ..diagnostics import compute_diagnostics

    rows = []
    for qp in selected_problems(args)[0]:
        rows.append(
            {
                "problem": qp.problem_id,
                "ch": qp.metadata.chapter,
                "n": qp.n,
                "eq": qp.n_eq,
                "ineq": qp.n_ineq,
                "diagnostics": "; ".join(compute_diagnostics(qp).warnings),
            }
        )
    return pd.DataFrame(rows)


def _scenarios_table():
    """One row per closed-loop scenario: chapter, arm and its joints, duration (s) and period (ms)."""
    import pandas as pd

    from ..problems.book import SCENARIOS

    rows = []
    for name, make in SCENARIOS.items():
        scenario = make()
        rows.append(
            {
                "scenario": name,
                "ch": scenario.chapter,
                "robot": scenario.robot.name,
                "joints": scenario.robot.n,
                "duration_s": scenario.duration,
                "dt_ms": 1e3 * scenario.dt,
            }
        )
    return pd.DataFrame(rows)


def cmd_list(args: argparse.Namespace) -> int:
    """Print the suite's problems, the closed-loop scenarios, the available solvers and suites."""
    import pandas as pd

    from ..plugins import plugin_errors
    from ..solvers import get_solver, list_solvers
    from ..suites import list_suites
    from ..summary import terminal_table

    if args.what in ("problems", "all"):
        table = _problems_table(args)
        print(f"Problems of suite '{args.suite}' ({len(table)}):\n")
        print(terminal_table(table, full="`qpbench show PROBLEM`"))
    if args.what in ("solvers", "all"):
        solvers = [get_solver(name) for name in list_solvers()]
        print(f"\nSolvers ({len(solvers)}):\n")
        print(
            terminal_table(pd.DataFrame({"solver": [s.name for s in solvers], "version": [s.version for s in solvers]}))
        )
    if args.what in ("scenarios", "all"):
        table = _scenarios_table()
        print(f"\nClosed-loop scenarios ({len(table)}; `qpbench simulate SCENARIO`):\n")
        print(terminal_table(table))
    if args.what in ("suites", "all"):
        print(f"\nSuites: {', '.join(list_suites())}")
        print("(or a directory of .npz and .mat files, or a qpbenchmark test set FILE.py)")
    for plugin, reason in plugin_errors().items():
        print(f"\nplug-in {plugin} failed to load: {reason}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Print one problem: metadata, blocks, sizes, equations, diagnostics, reference optimum."""
    import numpy as np
    import pandas as pd

    from ..diagnostics import compute_diagnostics
    from ..exceptions import ResultsError
    from ..io import save_qp
    from ..reference import compute_reference
    from ..suites import find_problem
    from ..summary import terminal_table
    from .common import say

    qp = find_problem(args.problem, args.suite)
    exact = _exact_table(qp, args.exact) if args.exact else None  # bad input: one line, before the rest
    meta = qp.metadata
    theta = "-" if meta.theta is None else np.array2string(np.array(meta.theta), precision=4)
    say(f"{qp.problem_id}: {meta.description}")
    say(
        f"chapter {meta.chapter}, scenario '{meta.scenario}', t = {'-' if meta.t is None else f'{meta.t} s'}, "
        f"theta = {theta} rad"
    )
    say(f"book equations: {' '.join(meta.equations)}")
    print(f"n = {qp.n} variables, {qp.n_eq} equality rows, {qp.n_ineq} inequality rows\n")
    blocks = [
        {"block": b.name, "kind": b.kind, "rows": f"{b.start}:{b.stop}", "size": b.size, "equation": b.equation}
        for b in qp.blocks
    ]
    if qp.lb is not None:
        blocks.append({"block": qp.box_name, "kind": "box", "rows": "-", "size": qp.n, "equation": qp.box_equation})
    print(terminal_table(pd.DataFrame(blocks)))
    diagnostics = compute_diagnostics(qp).as_dict()
    print("\ndiagnostics:")
    for key, value in diagnostics.items():
        say(f"  {key}: {value}", indent=4)
    reference = compute_reference(qp)
    print()
    say(f"reference optimum: {reference.provenance}")
    if reference.x is not None:
        print(f"  x* = {np.array2string(reference.x, precision=6, max_line_width=100)} (rad/s)")
        say(
            f"  objective = {qp.objective(reference.x):.9g}, certified at high: {reference.certified}, "
            f"unique: {reference.unique}",
            indent=4,
        )
    if exact is not None:
        _print_exact(exact, args.exact)
    if args.save:
        try:
            saved = save_qp(qp, args.save)
        except OSError as error:  # read-only, /proc, a directory: one line (nothing else was asked)
            raise ResultsError(f"--save {args.save}: cannot write there ({error.strerror or error})") from None
        print(f"\nsaved to {saved}")
    return 0


def _exact_table(qp, run_dir: str):
    """The binary64 and exact fields of every answer to ``qp`` stored in ``run_dir``'s journal.

    Raises
    ------
    ResultsError
        If ``run_dir`` holds no journal, no answer to ``qp``, or answers to another problem of that id.
    """
    from pathlib import Path

    from ..exact import exact_verdicts
    from ..exceptions import ResultsError
    from ..results import JOURNAL, Journal

    if not (Path(run_dir) / JOURNAL).is_file():
        raise ResultsError(f"--exact {run_dir}: no {JOURNAL} there (the directory of a `qpbench run --out`)")
    records = Journal(run_dir, read_only=True).answers(qp.problem_id)
    if not records:
        raise ResultsError(
            f"--exact {run_dir}: no stored answer to {qp.problem_id} "
            "(a run stores the answers it certifies; older runs did not)"
        )
    other = sorted({r["solver"] for r in records if r.get("problem_hash") != qp.content_hash})
    if other:
        raise ResultsError(
            f"--exact {run_dir}: the run solved another {qp.problem_id} (content hash differs, "
            f"answers of {', '.join(other)}); show it from the suite the run used (--suite)"
        )
    return exact_verdicts(qp, records)


def _print_exact(table, run_dir: str) -> None:
    """Print :func:`_exact_table` answer by answer, and what exact arithmetic decided."""
    from ..summary import terminal_table

    print(f"\nCertificate of each answer stored in {run_dir}: binary64 value +- rounding bound, and exact")
    for (solver, profile), fields in table.groupby(["solver", "profile"], sort=False):
        print(f"\n{solver} at {profile}:\n")
        print(terminal_table(fields.drop(columns=["solver", "profile"])))
    undecided = table[table["binary64"] == "unresolved"]
    if len(undecided):
        passed = int((undecided["verdict"] == "pass").sum())
        print(
            f"\n{len(undecided)} fields left unresolved by rounding, decided exactly: "
            f"{passed} pass, {len(undecided) - passed} fail"
        )


def cmd_run(args: argparse.Namespace) -> int:
    """Run the suite with the solvers and profiles asked for; write results and a summary."""
    import json
    import time
    from pathlib import Path

    import pandas as pd

    from ..cache import write_atomically
    from ..export import RESULTS_CSV, qpbenchmark_results
    from ..results import write_results
    from ..runner import RunConfig, run, unique
    from ..solvers import default_solvers, get_solver
    from ..summary import render_markdown, summarize, terminal_table
    from ..test_sets import KnownIssues, is_test_set, known_issues
    from ..tolerances import get_profile

    solvers = unique(args.solver) if args.solver else tuple(default_solvers())
    for name in solvers:
        get_solver(name)  # unknown names fail here, before any work
    profiles = [get_profile(name, absolute=args.absolute).name for name in unique(args.profile or list(PROFILES))]
    check_engine(args)
    config = RunConfig(
        solvers,
        tuple(profiles),
        args.repeats,
        in_process=args.in_process,
        time_limit=args.time_limit,
        workers=args.workers,
        scheduler=args.scheduler,
        known=known_issues(args.suite) if is_test_set(args.suite) else KnownIssues(),
    )
    start = time.perf_counter()
    problems, invalid = selected_problems(args)
    try:
        journal = run(problems, config, args.out, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\ninterrupted: finished results are in {args.out}; run the same command to resume", file=sys.stderr)
        return 130
    names = {qp.problem_id for qp in problems}
    frame = journal.frame()
    frame = frame[frame["problem"].isin(names) & frame["solver"].isin(solvers) & frame["profile"].isin(config.profiles)]
    path = write_results(frame.reset_index(drop=True), args.out)
    csv = path.parent / RESULTS_CSV  # the same rows in qpbenchmark's layout
    write_atomically(csv, lambda temporary: qpbenchmark_results(frame).to_csv(temporary, index=False))
    elapsed = time.perf_counter() - start
    environment = json.loads((path.parent / "environment.json").read_text())
    markdown = render_markdown(frame, environment, elapsed, invalid)
    write_atomically(path.parent / "summary.md", lambda temporary: Path(temporary).write_text(markdown))
    summary = summarize(frame)
    shown = {
        "solver": "solver",
        "profile": "profile",
        "success_%": "success %",
        "correct": "correct",
        "wrong": "wrong",
        "unresolved": "unresolved",
        "no_answer": "no answer",
        "unsupported": "unsupp.",
        "median_time_us": "median us",
    }
    if not summary.get("unresolved", pd.Series(dtype=int)).any():
        del shown["unresolved"]  # a column of zeros: rounding decided every verdict
    table = summary[[c for c in shown if c in summary]].rename(columns=shown)
    print(terminal_table(table, full=str(path.parent / "summary.md")))
    print(
        f"\n{len(frame)} results for {len(names)} problems in {elapsed:.1f} s; "
        f"wrote {path}, {path.parent / 'summary.md'}, {csv} (qpbenchmark's layout)"
    )
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Write the suite as .npz / .mat files or one qpbenchmark Parquet test set."""
    from ..export import export_suite

    problems, _ = load_problems(args.suite)
    files = export_suite(problems, args.format, args.out, args.suite)
    print(
        f"exported {len(problems)} problems of suite '{args.suite}' as {args.format}: "
        f"{len(files)} file(s) in {args.out}"
    )
    if args.format == "parquet":
        print(f"run them with qpbenchmark: qpbenchmark {files[1]} --results-path {args.out}/results.csv run")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``list``, ``show``, ``run`` and ``export``."""
    p = add_command(
        sub,
        "list",
        "list the suite's problems, the closed-loop scenarios, the available solvers and suites",
        "qpbench list scenarios",
        cmd_list,
    )
    p.add_argument(
        "what",
        nargs="?",
        choices=("all", "problems", "scenarios", "solvers", "suites"),
        default="all",
        help="what to list (default: all)",
    )
    add_selection_options(p)

    p = add_command(
        sub,
        "show",
        "show one problem: blocks, sizes, equations, diagnostics, reference optimum",
        "qpbench show ch4-single-obstacle-t00.600",
        cmd_show,
    )
    p.add_argument("problem", help="problem id of the suite, or path to an .npz file")
    p.add_argument(
        "--suite",
        default="default",
        help=SUITE_HELP,
    )
    p.add_argument("--save", metavar="FILE", help="also save the problem as .npz (qpsolvers layout)")
    p.add_argument(
        "--exact",
        metavar="RUN",
        help="recompute the certificate of each answer stored in RUN (a `qpbench run --out` directory) for "
        "this problem in exact rational arithmetic, beside the binary64 values and their rounding bounds",
    )

    p = add_command(
        sub,
        "run",
        "solve the suite with every solver and profile: certify, time, write results",
        "qpbench run --solver daqp --solver rnn-generic --profile mid --chapter 4",
        cmd_run,
    )
    add_selection_options(p)
    p.add_argument(
        "--solver",
        action="append",
        help="solver name or module:callable (repeat; default: every default solver, see `qpbench list solvers`)",
    )
    p.add_argument("--profile", action="append", choices=list(PROFILES), help="profile (repeat; default: all)")
    p.add_argument(
        "--out", type=writable_dir, default="results/default", help="output directory (resumed if it has results)"
    )
    add_repeats_option(p)
    p.add_argument("--absolute", action="store_true", help=ABSOLUTE_HELP)
    add_execution_options(p)
    add_cluster_options(p)

    p = add_command(
        sub,
        "export",
        "write the suite as npz / mat files or a qpbenchmark Parquet test set",
        "qpbench export default --format parquet --out results/export",
        cmd_export,
    )
    p.add_argument(
        "suite",
        nargs="?",
        default="default",
        help=f"{SUITE_HELP} (default: default)",
    )
    p.add_argument(
        "--format",
        choices=EXPORT_FORMATS,
        default="npz",
        help="npz (qpsolvers layout), mat (MATLAB), parquet (qpbenchmark test set)",
    )
    p.add_argument("--out", type=writable_dir, default="results/export", help="output directory")
