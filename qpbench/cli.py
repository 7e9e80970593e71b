"""Command line: ``qpbench list | show | run | simulate | claims | verify-rnn | bench``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Sequence

import pandas as pd

from problems.metrics import compute_metrics
from problems.scenarios import SCENARIOS, get_scenario
from problems.simulation import simulate
from problems.suite import find_problem, load_suite

from .diagnostics import compute_diagnostics
from .exceptions import QPBenchError
from .io import save_qp
from .results import write_results
from .runner import RunConfig, run, unique
from .solvers import default_solvers, get_solver, list_solvers
from .summary import format_table, render_markdown, summarize
from .tolerances import PROFILES


def _problems_table(suite: str) -> pd.DataFrame:
    rows = []
    for qp in load_suite(suite):
        rows.append({
            "problem": qp.problem_id, "chapter": qp.metadata.chapter, "scenario": qp.metadata.scenario,
            "n": qp.n, "n_eq": qp.n_eq, "n_ineq": qp.n_ineq,
            "diagnostics": "; ".join(compute_diagnostics(qp).warnings),
        })
    return pd.DataFrame(rows)


def cmd_list(args: argparse.Namespace) -> int:
    """Print the suite's problems and the available solvers."""
    if args.what in ("problems", "all"):
        table = _problems_table(args.suite)
        print(f"Problems of suite '{args.suite}' ({len(table)}):\n")
        print(format_table(table))
    if args.what in ("solvers", "all"):
        solvers = [get_solver(name) for name in list_solvers()]
        print(f"\nSolvers ({len(solvers)}):\n")
        print(format_table(pd.DataFrame({"solver": [s.name for s in solvers], "version": [s.version for s in solvers]})))
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Print one problem: metadata, blocks, sizes, equations, diagnostics."""
    qp = find_problem(args.problem, args.suite)
    meta = qp.metadata
    print(f"{qp.problem_id}: {meta.description}")
    print(f"chapter {meta.chapter}, scenario '{meta.scenario}', t = {meta.t}, theta = {meta.theta}")
    print(f"book equations: {' '.join(meta.equations)}")
    print(f"n = {qp.n} variables, {qp.n_eq} equality rows, {qp.n_ineq} inequality rows\n")
    blocks = [{"block": b.name, "kind": b.kind, "rows": f"{b.start}:{b.stop}", "size": b.size, "equation": b.equation}
              for b in qp.blocks]
    if qp.lb is not None:
        blocks.append({"block": qp.box_name, "kind": "box", "rows": "-", "size": qp.n, "equation": qp.box_equation})
    print(format_table(pd.DataFrame(blocks)))
    diagnostics = compute_diagnostics(qp).as_dict()
    print("\ndiagnostics:")
    for key, value in diagnostics.items():
        print(f"  {key}: {value}")
    if args.save:
        print(f"\nsaved to {save_qp(qp, args.save)}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """Run the suite with the solvers and profiles asked for; write results and a summary."""
    solvers = unique(args.solver) if args.solver else tuple(default_solvers())
    for name in solvers:
        get_solver(name)  # unknown names fail here, before any work
    config = RunConfig(solvers, unique(args.profile or sorted(PROFILES)), args.repeats)
    start = time.perf_counter()
    problems = load_suite(args.suite)
    try:
        journal = run(problems, config, args.out, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\ninterrupted: finished results are in {args.out}; run the same command to resume", file=sys.stderr)
        return 130
    names = {qp.problem_id for qp in problems}
    frame = journal.frame()
    frame = frame[frame["problem"].isin(names) & frame["solver"].isin(solvers) & frame["profile"].isin(config.profiles)]
    path = write_results(frame.reset_index(drop=True), args.out)
    elapsed = time.perf_counter() - start
    environment = json.loads((path.parent / "environment.json").read_text())
    markdown = render_markdown(frame, environment, elapsed)
    (path.parent / "summary.md").write_text(markdown)
    print(format_table(summarize(frame)))
    print(f"\n{len(frame)} results for {len(names)} problems in {elapsed:.1f} s; "
          f"wrote {path}, {path.parent / 'summary.md'}")
    return 0


def _loop_solver(name: str, scenario):
    """The solver for a closed loop: an RNN variant runs in tracking mode with the scenario's eps.

    A baseline scenario (``ch3-comparison-jmpi``) runs its own controller whatever is asked.
    """
    from problems.scenarios import fixed_controller
    from rnn_solvers import VARIANTS, TrackingRNN

    if (fixed := fixed_controller(scenario)) is not None:
        return fixed
    if name in VARIANTS:
        return TrackingRNN(name, eps=scenario.eps)
    return get_solver(name)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run a scenario closed loop; write the time series; print the book's metrics."""
    overrides = {"duration": args.duration} if args.duration is not None else {}
    scenario = get_scenario(args.scenario, **overrides)
    solver = _loop_solver(args.solver, scenario)
    reference = get_solver(args.reference) if args.reference else None
    start = time.perf_counter()
    trajectory = simulate(scenario, solver, PROFILES[args.profile], reference=reference)
    elapsed = time.perf_counter() - start
    metrics = compute_metrics(trajectory, scenario)
    metrics["wall_time_s"] = elapsed
    metrics["real_time_factor"] = scenario.duration / elapsed
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    trajectory.to_frame().to_parquet(out / f"{scenario.name}.parquet", index=False)
    (out / f"{scenario.name}-metrics.json").write_text(json.dumps({"solver": solver.name, **metrics}, indent=2))
    print(f"{scenario.name} (book Sect. {scenario.section}) with {solver.name}, {scenario.duration} s simulated:")
    for key, value in metrics.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"wrote {out / (scenario.name + '.parquet')}")
    return 0


def cmd_verify_rnn(args: argparse.Namespace) -> int:
    """Verdict of each network per chapter suite, and the ch. 4 closed loop with the RNN tracking."""
    from rnn_solvers import VARIANTS
    from rnn_solvers.verification import verify

    variants = unique(args.variant) if args.variant else tuple(VARIANTS)
    detail, summary = verify(load_suite(args.suite), list(variants), method=args.method)
    print(format_table(summary))
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        detail.to_parquet(Path(args.out) / "rnn-verdicts.parquet", index=False)
    if not args.no_closed_loop:
        scenario = get_scenario("ch4-single-obstacle")
        trajectory = simulate(scenario, _loop_solver("rnn-ch4-printed", scenario), PROFILES["mid"])
        metrics = compute_metrics(trajectory, scenario)
        print(f"\nclosed loop {scenario.name} with rnn-ch4-printed tracking (eps = {scenario.eps} s): "
              f"steady tracking error {metrics['steady_tracking_error_max']:.3g} m (book: < 1e-4), "
              f"min distance {metrics['min_obstacle_distance']:.4f} m (book: held at 0.1)")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Benchmarks with ratios measured in this run (never timed assertions)."""
    from rnn_solvers.benchmark import bench_batch, bench_closed_loop, bench_cold

    problems = load_suite(args.suite)
    print("Cold solve to the mid profile (median over certified problems; ratio to DAQP in this run):\n")
    print(format_table(bench_cold(problems, args.repeats)))
    ch4 = [qp for qp in problems if qp.metadata.chapter == 4]
    print("\nBatch mode on chapter 4 (one compiled call for the largest same-shape group):\n")
    print(format_table(pd.DataFrame([bench_batch(ch4)])))
    print("\nClosed loop with the chapter's RNN tracking (simulated seconds per wall second):\n")
    print(format_table(bench_closed_loop(args.duration)))
    return 0


def cmd_claims(args: argparse.Namespace) -> int:
    """Run the scenarios behind the book's claims and print claim, book value, measurement, verdict."""
    from problems.claims import evaluate_claims

    get_solver(args.solver)  # an unknown name fails here
    rows = evaluate_claims(lambda scenario: _loop_solver(args.solver, scenario))
    table = pd.DataFrame(rows)[["claim", "section", "quantity", "book", "measured", "verdict", "reason"]]
    print(f"The book's claims with {args.solver} in the loop:\n")
    print(format_table(table))
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        pd.DataFrame(rows).to_csv(Path(args.out) / "claims.csv", index=False)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of the ``qpbench`` command."""
    parser = argparse.ArgumentParser(prog="qpbench", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the suite's problems and the available solvers")
    p.add_argument("what", nargs="?", choices=("all", "problems", "solvers"), default="all")
    p.add_argument("--suite", default="default", help="suite name or directory of .npz files")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("show", help="show one problem: blocks, sizes, equations, diagnostics")
    p.add_argument("problem", help="problem id of the suite, or path to an .npz file")
    p.add_argument("--suite", default="default")
    p.add_argument("--save", metavar="FILE", help="also save the problem as .npz (qpsolvers layout)")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("run", help="solve the suite with every solver and profile, certify, time")
    p.add_argument("--suite", default="default", help="suite name or directory of .npz files")
    p.add_argument("--solver", action="append", help="solver name (repeat; default: all installed)")
    p.add_argument("--profile", action="append", choices=sorted(PROFILES), help="profile (repeat; default: all)")
    p.add_argument("--out", default="results/default", help="output directory (resumed if it has results)")
    p.add_argument("--repeats", type=_positive_int, default=5, help="timed solves per result (default 5)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("simulate", help="run a book scenario closed loop with a solver in the loop")
    p.add_argument("scenario", choices=sorted(SCENARIOS))
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--reference", help="solver run alongside for the per-tick gap to the optimum")
    p.add_argument("--profile", choices=sorted(PROFILES), default="high")
    p.add_argument("--duration", type=_positive_float, help="simulated time (s), default the scenario's")
    p.add_argument("--out", default="results/simulate", help="output directory")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("claims", help="the book's numeric claims: book value, measured value, verdict")
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--out", help="directory for claims.csv")
    p.set_defaults(func=cmd_claims)

    p = sub.add_parser("verify-rnn", help="does each RNN reach the reference optimum? verdicts per chapter")
    p.add_argument("--variant", action="append", help="network (repeat; default: all)")
    p.add_argument("--suite", default="default")
    p.add_argument("--method", choices=("euler", "rk4", "lsoda"), default="euler", help="integrator (default euler)")
    p.add_argument("--out", help="directory for the per-problem verdicts (parquet)")
    p.add_argument("--no-closed-loop", action="store_true", help="skip the ch. 4 closed-loop check")
    p.set_defaults(func=cmd_verify_rnn)

    p = sub.add_parser("bench", help="benchmarks: `qpbench bench rnn`")
    p.add_argument("what", choices=("rnn",))
    p.add_argument("--suite", default="default")
    p.add_argument("--repeats", type=_positive_int, default=5)
    p.add_argument("--duration", type=_positive_float, help="simulated time of each closed loop (s)")
    p.set_defaults(func=cmd_bench)
    return parser


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qpbench`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except QPBenchError as error:
        print(f"qpbench: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
