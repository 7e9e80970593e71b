"""``qpbench check | baseline save``: regression checks for CI, with optional timing baselines."""

from __future__ import annotations

import argparse
import logging

from ..defaults import ANCHOR, MAX_SLOWDOWN, SPEED_ROUNDS
from ..tolerances import Profile
from .common import (
    ABSOLUTE_HELP,
    add_command,
    add_execution_options,
    add_profile_option,
    add_repeats_option,
    add_selection_options,
    bounded_int,
    positive_float,
    profile_from_args,
    selected_problems,
)

log = logging.getLogger("qpbench")

EXIT_STATUS = """exit status:
  0  every check passed
  1  a regression: an answer not certified (or not the optimum), or slower than the baseline
  2  bad input (unknown solver, malformed or mismatched baseline, unwritable file): nothing checked"""


def _setup(args: argparse.Namespace) -> tuple[list, dict, Profile, dict]:
    """The problems selected, the solvers by the names asked for, the profile, and what a baseline
    of them measures (:func:`~qpbench.baseline.describe_measurement`)."""
    from ..baseline import describe_measurement
    from ..runner import unique
    from ..solvers import default_solvers, get_solver

    names = unique(args.solver) if args.solver else tuple(default_solvers())
    solvers = {name: get_solver(name) for name in names}  # unknown names fail here, before any work
    problems = selected_problems(args)[0]
    profile = profile_from_args(args, args.profile)
    measurement = describe_measurement(
        args.suite, problems, profile, list(solvers), args.chapter, args.problem, args.rounds
    )
    return problems, solvers, profile, measurement


def cmd_check(args: argparse.Namespace) -> int:
    """Exit 1 if an answer fails its certificate, an RNN misses the optimum, or a time ratio worsens."""
    from ..baseline import check_baseline_matches, load_baseline
    from ..cache import check_writable
    from ..check import run_checks
    from ..verdicts import describe_outcome, write_json, write_junit

    junit = check_writable(args.junit, "--junit") if args.junit else None  # before any solve
    json_file = check_writable(args.json, "--json") if args.json else None
    baseline = load_baseline(args.baseline) if args.baseline else None
    problems, solvers, profile, measurement = _setup(args)
    if baseline is not None:
        check_baseline_matches(baseline, args.baseline, measurement)
    outcome = run_checks(
        problems,
        solvers,
        profile,
        args.repeats,
        baseline=baseline,
        max_slowdown=args.max_slowdown,
        progress=not args.no_progress,
        in_process=args.in_process,
        rounds=args.rounds,
    )
    for finding in outcome.findings:
        print(finding)
    for solver, estimate in outcome.ratios.items():
        slowdown = outcome.slowdowns.get(solver)
        against = f"; against the baseline {slowdown} (fails above {args.max_slowdown:g})" if slowdown else ""
        print(f"speed {solver}: time ratio to {ANCHOR} {estimate}{against}")
    document = describe_outcome(outcome, list(solvers), profile.name, args.suite)
    if json_file:
        write_json(document, json_file)
    if junit:
        write_junit(document, junit)
    verdict = f"{len(outcome.findings)} failure(s)" if outcome.findings else "all passed"
    skipped = sum(case["verdict"] == "skipped" for case in document["cases"])
    if skipped:
        verdict += f" ({skipped} of {len(document['cases'])} answers not checked: unsupported or non-convex)"
    print(f"qpbench check: {len(solvers)} solver(s) x {len(problems)} problems at profile {profile.name}: {verdict}")
    return document["exit_code"]


def cmd_baseline_save(args: argparse.Namespace) -> int:
    """Write the paired time ratios (to DAQP) and certified counts of this run as a baseline file."""
    from ..baseline import make_baseline, measure_ratios, save_baseline
    from ..cache import check_writable
    from ..check import run_checks
    from ..solvers import get_solver

    path = check_writable(args.file, "baseline")  # before any solve: nothing is lost to a bad destination
    problems, solvers, profile, measurement = _setup(args)
    baselined = [name for name in solvers if name != ANCHOR]
    solvers.setdefault(ANCHOR, get_solver(ANCHOR))
    outcome = run_checks(
        problems,
        solvers,
        profile,
        args.repeats,
        checked=baselined,
        progress=not args.no_progress,
        in_process=args.in_process,
    )
    if outcome.findings:
        for finding in outcome.findings:
            print(finding)
        failing = sorted({f.solver for f in outcome.findings})
        if not args.allow_failing:
            print(
                f"qpbench baseline save: not written: {len(outcome.findings)} answer(s) of {', '.join(failing)} "
                "are not correct; a baseline of a failing solver gates nothing (--allow-failing saves it anyway)"
            )
            return 1
        log.warning("baseline of %s with %d answer(s) not correct (--allow-failing)", failing, len(outcome.findings))
    estimates = measure_ratios(outcome.rows, problems, solvers, solvers[ANCHOR], profile, args.rounds)
    save_baseline(path, make_baseline(outcome.rows, estimates, measurement))
    for solver, estimate in estimates.items():
        print(f"speed {solver}: time ratio to {ANCHOR} {estimate}")
    print(
        f"wrote {path}: {len(solvers)} solvers x {len(problems)} problems of suite {args.suite}, "
        f"profile {profile.name}, anchor {ANCHOR}"
    )
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    add_selection_options(p)
    p.add_argument(
        "--solver", action="append", help="solver name or module:callable (repeat; default: every default solver)"
    )
    add_profile_option(p)
    add_repeats_option(p)
    p.add_argument(
        "--rounds",
        type=bounded_int(1, 1000, "an integer from 1 to 1000"),
        default=SPEED_ROUNDS,
        help=f"paired rounds per problem of the speed check (solver and {ANCHOR} in turn)",
    )
    p.add_argument("--absolute", action="store_true", help=ABSOLUTE_HELP)
    add_execution_options(p)


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``check`` and ``baseline``."""
    p = add_command(
        sub,
        "check",
        "fail (exit 1) when an answer is not certified or a time ratio worsens",
        "qpbench check --solver daqp --chapter 4 --baseline baseline.json --junit check.xml",
        cmd_check,
    )
    p.epilog = f"{p.epilog}\n\n{EXIT_STATUS}"
    _common(p)
    p.add_argument("--baseline", metavar="FILE", help="baseline from `qpbench baseline save` to compare times to")
    p.add_argument(
        "--max-slowdown",
        type=positive_float,
        default=MAX_SLOWDOWN,
        help=f"largest accepted growth of a time ratio to {ANCHOR} (failed when the whole interval is above it)",
    )
    p.add_argument("--junit", metavar="FILE", help="also write the verdicts as JUnit XML (one test case per answer)")
    p.add_argument("--json", metavar="FILE", help="also write the verdicts, rows and speed as JSON")

    p = add_command(
        sub,
        "baseline",
        "`qpbench baseline save FILE`: record time ratios for `check`",
        "qpbench baseline save baseline.json --solver daqp --solver osqp",
        cmd_baseline_save,
    )
    p.add_argument("action", choices=("save",))
    p.add_argument("file", help="baseline file to write (JSON)")
    _common(p)
    p.add_argument(
        "--allow-failing",
        action="store_true",
        help="save even when a solver has answers that are not correct (they are listed)",
    )
