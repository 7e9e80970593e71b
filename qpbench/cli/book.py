"""``qpbench simulate | claims | errata | verify-rnn | bench``: the book's closed loops, claims, errata and networks."""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from ..problems.metrics import compute_metrics
from ..problems.scenarios import SCENARIOS, get_scenario
from ..problems.simulation import loop_solver, simulate

from ..exceptions import QPBenchError
from ..runner import unique
from ..solvers import get_solver
from ..summary import format_table
from ..tolerances import PROFILES
from .common import load_problems, positive_float, positive_int, writable_dir


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run a scenario closed loop; write the time series; print the book's metrics."""
    overrides = {"duration": args.duration} if args.duration is not None else {}
    scenario = get_scenario(args.scenario, **overrides)
    solver = loop_solver(args.solver, scenario)
    reference = get_solver(args.reference) if args.reference else None
    start = time.perf_counter()
    trajectory = simulate(scenario, solver, PROFILES[args.profile], reference=reference)
    elapsed = time.perf_counter() - start
    metrics = compute_metrics(trajectory, scenario)
    metrics["wall_time_s"] = elapsed
    metrics["real_time_factor"] = scenario.duration / elapsed
    out = Path(args.out)
    stem = f"{scenario.name}-{re.sub(r'[^A-Za-z0-9._-]', '_', args.solver)}"  # one file per scenario and solver
    trajectory.to_frame().to_parquet(out / f"{stem}.parquet", index=False)
    (out / f"{stem}-metrics.json").write_text(json.dumps({"solver": solver.name, **metrics}, indent=2))
    print(f"{scenario.name} (book Sect. {scenario.section}) with {solver.name}, {scenario.duration} s simulated:")
    for key, value in metrics.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"wrote {out / (stem + '.parquet')}")
    return 0


def cmd_verify_rnn(args: argparse.Namespace) -> int:
    """Verdict of each network per chapter suite, and the ch. 4 closed loop with the RNN tracking."""
    from ..rnn import VARIANTS
    from ..rnn.verification import verify

    variants = unique(args.variant) if args.variant else tuple(VARIANTS)
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise QPBenchError(f"unknown network(s) {unknown}, expected some of {sorted(VARIANTS)}")
    detail, summary = verify(load_problems(args.suite)[0], list(variants), method=args.method)
    print(format_table(summary))
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        detail.to_parquet(Path(args.out) / "rnn-verdicts.parquet", index=False)
    if not args.no_closed_loop:
        scenario = get_scenario("ch4-single-obstacle")
        trajectory = simulate(scenario, loop_solver("rnn-ch4-printed", scenario), PROFILES["mid"])
        metrics = compute_metrics(trajectory, scenario)
        print(f"\nclosed loop {scenario.name} with rnn-ch4-printed tracking (eps = {scenario.eps} s): "
              f"steady tracking error {metrics['steady_tracking_error_max']:.3g} m (book: < 1e-4), "
              f"min distance {metrics['min_obstacle_distance']:.4f} m (book: held at 0.1)")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Benchmarks with ratios measured in this run (never timed assertions)."""
    from ..problems.benchmark import bench_batch, bench_closed_loop, bench_cold

    problems = load_problems(args.suite)[0]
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
    from ..problems.claims import evaluate_claims

    get_solver(args.solver)  # an unknown name fails here
    rows = evaluate_claims(lambda scenario: loop_solver(args.solver, scenario))
    table = pd.DataFrame(rows)[["claim", "section", "quantity", "book", "measured", "verdict", "reason"]]
    print(f"The book's claims with {args.solver} in the loop:\n")
    print(format_table(table))
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        pd.DataFrame(rows).to_csv(Path(args.out) / "claims.csv", index=False)
    return 0


def cmd_errata(args: argparse.Namespace) -> int:
    """Print the errata ledger; with ``--demo``, run the printed and the used form side by side."""
    from ..problems.errata import ERRATA, get_erratum

    keys = [e.key for e in ERRATA] if args.demo and "all" in args.demo else unique(args.demo or [])
    chosen = [get_erratum(key) for key in keys]  # an unknown key fails here, before any work
    if not chosen:
        table = pd.DataFrame([{"equations": e.equations, "section": e.section, "as printed": e.printed,
                               "as used": e.used, "why": e.why, "printed form": e.outcome, "command": e.command}
                              for e in ERRATA])
        print(f"Errata ledger: {len(ERRATA)} equations whose used form differs from the print\n")
        print(format_table(table))
        return 0
    rows = []
    for erratum in tqdm(chosen, desc="qpbench errata", unit="demo", disable=args.no_progress, file=sys.stderr):
        demo = erratum.demonstrate(fast=args.fast)
        rows.append({"key": erratum.key, "equations": erratum.equations, "as printed": demo.printed,
                     "as used": demo.used, "printed form": demo.outcome,
                     "as in the ledger": "yes" if demo.outcome == erratum.outcome else f"no ({erratum.outcome})"})
    print(format_table(pd.DataFrame(rows)))
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``simulate``, ``claims``, ``errata``, ``verify-rnn`` and ``bench``."""
    p = sub.add_parser("simulate", help="run a book scenario closed loop with a solver in the loop")
    p.add_argument("scenario", choices=sorted(SCENARIOS))
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--reference", help="solver run alongside for the per-tick gap to the optimum")
    p.add_argument("--profile", choices=sorted(PROFILES), default="high")
    p.add_argument("--duration", type=positive_float, help="simulated time (s), default the scenario's")
    p.add_argument("--out", type=writable_dir, default="results/simulate", help="output directory")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("claims", help="the book's numeric claims: book value, measured value, verdict")
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--out", type=writable_dir, help="directory for claims.csv")
    p.set_defaults(func=cmd_claims)

    p = sub.add_parser("errata", help="the equations qpbench uses in another form than printed, and why")
    p.add_argument("--demo", action="append", metavar="KEY",
                   help="run row KEY's printed and used forms side by side (repeat; 'all' for every row)")
    p.add_argument("--fast", action="store_true", help="shorter closed loops in the demonstrations")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_errata)

    p = sub.add_parser("verify-rnn", help="does each RNN reach the reference optimum? verdicts per chapter")
    p.add_argument("--variant", action="append", help="network (repeat; default: all)")
    p.add_argument("--suite", default="default")
    p.add_argument("--method", choices=("euler", "rk4", "lsoda"), default="euler", help="integrator (default euler)")
    p.add_argument("--out", type=writable_dir, help="directory for the per-problem verdicts (parquet)")
    p.add_argument("--no-closed-loop", action="store_true", help="skip the ch. 4 closed-loop check")
    p.set_defaults(func=cmd_verify_rnn)

    p = sub.add_parser("bench", help="benchmarks: `qpbench bench rnn`")
    p.add_argument("what", choices=("rnn",))
    p.add_argument("--suite", default="default")
    p.add_argument("--repeats", type=positive_int, default=5)
    p.add_argument("--duration", type=positive_float, help="simulated time of each closed loop (s; default: each scenario's full duration)")
    p.set_defaults(func=cmd_bench)
