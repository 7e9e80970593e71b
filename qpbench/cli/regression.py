"""``qpbench check | baseline save``: regression checks for CI, with optional timing baselines."""

from __future__ import annotations

import argparse
import sys

from ..defaults import ANCHOR, MAX_SLOWDOWN
from .common import (
    ABSOLUTE_HELP,
    add_command,
    add_execution_options,
    add_profile_option,
    add_repeats_option,
    add_selection_options,
    positive_float,
    profile_from_args,
    selected_problems,
)


def _setup(args: argparse.Namespace) -> tuple[list, dict]:
    """The problems selected and the solvers by the names asked for."""
    from ..runner import unique
    from ..solvers import default_solvers, get_solver

    names = unique(args.solver) if args.solver else tuple(default_solvers())
    solvers = {name: get_solver(name) for name in names}  # unknown names fail here, before any work
    return selected_problems(args)[0], solvers


def cmd_check(args: argparse.Namespace) -> int:
    """Exit 1 if an answer fails its certificate, an RNN misses the optimum, or a time ratio worsens."""
    from ..check import check_baseline_matches, load_baseline, run_checks

    profile = profile_from_args(args, args.profile)
    baseline = load_baseline(args.baseline) if args.baseline else None
    if baseline is not None:
        check_baseline_matches(baseline, args.baseline, args.suite, profile, args.chapter, args.problem)
    problems, solvers = _setup(args)
    rows, findings = run_checks(
        problems,
        solvers,
        profile,
        args.repeats,
        baseline=baseline,
        max_slowdown=args.max_slowdown,
        progress=not args.no_progress,
        in_process=args.in_process,
    )
    for finding in findings:
        print(finding)
    verdict = f"{len(findings)} failure(s)" if findings else "all passed"
    answers = rows[rows["solver"].isin(solvers)]
    skipped = int(((answers["status"] == "unsupported") | ~answers["convex"].astype(bool)).sum())
    if skipped:
        verdict += f" ({skipped} of {len(answers)} answers not checked: unsupported or non-convex)"
    print(
        f"qpbench check: {len(solvers)} solver(s) x {len(problems)} problems at profile {profile.name}: {verdict}",
        file=sys.stderr if findings else sys.stdout,
    )
    return 1 if findings else 0


def cmd_baseline_save(args: argparse.Namespace) -> int:
    """Write the time ratios (to DAQP) and certified counts of this run as a baseline file."""
    from ..check import collect_rows, make_baseline, save_baseline
    from ..solvers import get_solver

    problems, solvers = _setup(args)
    if ANCHOR not in solvers:
        solvers[ANCHOR] = get_solver(ANCHOR)
    profile = profile_from_args(args, args.profile)
    rows = collect_rows(
        problems, solvers, profile, args.repeats, progress=not args.no_progress, in_process=args.in_process
    )
    baseline = make_baseline(rows, profile, args.suite, chapters=args.chapter, problem_ids=args.problem)
    save_baseline(args.file, baseline)
    print(f"wrote {args.file}: {len(baseline['solvers'])} solvers, profile {profile.name}, anchor {ANCHOR}")
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    add_selection_options(p)
    p.add_argument(
        "--solver", action="append", help="solver name or module:callable (repeat; default: every default solver)"
    )
    add_profile_option(p)
    add_repeats_option(p)
    p.add_argument("--absolute", action="store_true", help=ABSOLUTE_HELP)
    add_execution_options(p)


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``check`` and ``baseline``."""
    p = add_command(
        sub,
        "check",
        "fail (exit 1) when an answer is not certified or a time ratio worsens",
        "qpbench check --solver daqp --chapter 4 --baseline baseline.json",
        cmd_check,
    )
    _common(p)
    p.add_argument("--baseline", metavar="FILE", help="baseline from `qpbench baseline save` to compare times to")
    p.add_argument(
        "--max-slowdown",
        type=positive_float,
        default=MAX_SLOWDOWN,
        help=f"largest accepted growth of a time ratio to {ANCHOR}",
    )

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
