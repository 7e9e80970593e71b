"""``qpbench check | baseline save``: regression checks for CI, with optional timing baselines."""

from __future__ import annotations

import argparse
import sys

from ..check import (ANCHOR, MAX_SLOWDOWN, check_baseline_matches, collect_rows, load_baseline, make_baseline,
                     run_checks, save_baseline)
from ..exceptions import QPBenchError
from ..runner import unique
from ..solvers import default_solvers, get_solver
from ..tolerances import PROFILES
from .common import (ABSOLUTE_HELP, add_execution_options, load_problems, positive_float, positive_int,
                     profile_from_args)


def _setup(args: argparse.Namespace) -> tuple[list, dict]:
    """The suite's problems (chapters asked for) and the solvers by the names asked for."""
    names = unique(args.solver) if args.solver else tuple(default_solvers())
    solvers = {name: get_solver(name) for name in names}  # unknown names fail here, before any work
    problems = [qp for qp in load_problems(args.suite)[0] if not args.chapter or qp.metadata.chapter in args.chapter]
    if not problems:
        raise QPBenchError(f"no problem of suite '{args.suite}' in chapter(s) {args.chapter}")
    return problems, solvers


def cmd_check(args: argparse.Namespace) -> int:
    """Exit 1 if an answer fails its certificate, an RNN misses the optimum, or a time ratio worsens."""
    profile = profile_from_args(args, args.profile)
    baseline = load_baseline(args.baseline) if args.baseline else None
    if baseline is not None:
        check_baseline_matches(baseline, args.baseline, args.suite, profile, args.chapter)
    problems, solvers = _setup(args)
    rows, findings = run_checks(problems, solvers, profile, args.repeats, baseline=baseline,
                                max_slowdown=args.max_slowdown, progress=not args.no_progress,
                                in_process=args.in_process)
    for finding in findings:
        print(finding)
    verdict = f"{len(findings)} failure(s)" if findings else "all passed"
    answers = rows[rows["solver"].isin(solvers)]
    skipped = int(((answers["status"] == "unsupported") | ~answers["convex"].astype(bool)).sum())
    if skipped:
        verdict += f" ({skipped} of {len(answers)} answers not checked: unsupported or non-convex)"
    print(f"qpbench check: {len(solvers)} solver(s) x {len(problems)} problems at profile {profile.name}: {verdict}",
          file=sys.stderr if findings else sys.stdout)
    return 1 if findings else 0


def cmd_baseline_save(args: argparse.Namespace) -> int:
    """Write the time ratios (to DAQP) and certified counts of this run as a baseline file."""
    problems, solvers = _setup(args)
    if ANCHOR not in solvers:
        solvers[ANCHOR] = get_solver(ANCHOR)
    profile = profile_from_args(args, args.profile)
    rows = collect_rows(problems, solvers, profile, args.repeats, progress=not args.no_progress,
                        in_process=args.in_process)
    baseline = make_baseline(rows, profile, args.suite, chapters=args.chapter)
    save_baseline(args.file, baseline)
    print(f"wrote {args.file}: {len(baseline['solvers'])} solvers, profile {profile.name}, anchor {ANCHOR}")
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--suite", default="default", help="suite name or directory of .npz files")
    p.add_argument("--solver", action="append",
                   help="solver name or module:callable (repeat; default: every default solver)")
    p.add_argument("--chapter", type=int, action="append", help="only this chapter's problems (repeat)")
    p.add_argument("--profile", choices=sorted(PROFILES), default="mid", help="accuracy profile (default mid)")
    p.add_argument("--repeats", type=positive_int, default=3, help="timed solves per problem (default 3)")
    p.add_argument("--absolute", action="store_true", help=ABSOLUTE_HELP)
    add_execution_options(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``check`` and ``baseline``."""
    p = sub.add_parser("check", help="fail (exit 1) when an answer is not certified or a time ratio worsens")
    _common(p)
    p.add_argument("--baseline", metavar="FILE", help="baseline from `qpbench baseline save` to compare times to")
    p.add_argument("--max-slowdown", type=positive_float, default=MAX_SLOWDOWN,
                   help=f"largest accepted growth of a time ratio to {ANCHOR} (default {MAX_SLOWDOWN})")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("baseline", help="`qpbench baseline save FILE`: record time ratios for `check`")
    p.add_argument("action", choices=("save",))
    p.add_argument("file", help="baseline file to write (JSON)")
    _common(p)
    p.set_defaults(func=cmd_baseline_save)
