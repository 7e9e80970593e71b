"""``qpbench simulate | claims | errata | verify-rnn | bench``: the book's closed loops, claims, errata and networks."""

from __future__ import annotations

import argparse

from .common import (
    SUITE_HELP,
    add_command,
    add_profile_option,
    add_repeats_option,
    bounded_int,
    load_problems,
    positive_float,
    positive_int,
    say,
    writable_dir,
)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run a scenario closed loop; write the time series; print the book's metrics."""
    from pathlib import Path
    from typing import cast

    from ..execution import IsolatedExecutor
    from ..problems.book import get_scenario
    from ..problems.experiments.loops import run_scenario, write_loop
    from ..problems.loop.metrics import compute_metrics
    from ..problems.loop.simulation import loop_limit, loop_solver, tick_count
    from ..problems.loop.trajectory import Trajectory
    from ..progress import progress_enabled
    from ..solvers import get_solver

    overrides = {"duration": args.duration} if args.duration is not None else {}
    scenario = get_scenario(args.scenario, **overrides)  # bad names and values end here, before any work
    tick_count(scenario)
    solver = loop_solver(args.solver, scenario)
    if args.reference:
        get_solver(args.reference)
    loop = (args.scenario, overrides, args.solver, args.reference, args.profile, progress_enabled())
    if args.in_process:
        trajectory, elapsed = run_scenario(*loop)
    else:  # a solver that ends its process or hangs costs the loop, not the command
        executor = IsolatedExecutor()
        try:
            ((_, value, status, reason),) = executor.map(run_scenario, [("loop", loop, loop_limit(scenario.duration))])
            outcome = cast(tuple[Trajectory, float] | None, value)
        finally:
            executor.close()
        if outcome is None:
            print(f"{scenario.name} with {solver.name}: {status.value}: {reason} (nothing written)")
            return 1
        trajectory, elapsed = outcome
    metrics = compute_metrics(trajectory, scenario)
    metrics["wall_time_s"] = elapsed
    metrics["real_time_factor"] = len(trajectory.t) * scenario.dt / elapsed
    path = write_loop(Path(args.out), trajectory, scenario, args.solver, metrics)  # one file per scenario and solver
    print(f"{scenario.name} (book Sect. {scenario.section}) with {solver.name}, {scenario.duration} s simulated:")
    for key, value in metrics.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"wrote {path}")
    if trajectory.divergence is not None:
        print(f"{scenario.name} with {solver.name}: {trajectory.divergence} (the ticks before are written)")
        return 1
    return 0


def cmd_verify_rnn(args: argparse.Namespace) -> int:
    """Verdict of each network per chapter suite, and the ch. 4 closed loop with the RNN tracking."""
    from pathlib import Path

    from ..exceptions import QPBenchError
    from ..problems.book import get_scenario
    from ..problems.experiments.convergence import compute_curves
    from ..problems.experiments.loops import write_loop
    from ..problems.loop.metrics import compute_metrics
    from ..problems.loop.simulation import loop_solver, simulate
    from ..results import write_frame
    from ..rnn import VARIANTS
    from ..rnn.verification import verify
    from ..runner import unique
    from ..summary import terminal_table
    from ..tolerances import PROFILES

    variants = unique(args.variant) if args.variant else tuple(VARIANTS)
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise QPBenchError(f"unknown network(s) {unknown}, expected some of {sorted(VARIANTS)}")
    problems = load_problems(args.suite)[0]
    detail, summary = verify(problems, list(variants), method=args.method)
    if args.out:
        write_frame(detail, Path(args.out) / "rnn-verdicts.parquet")
        write_frame(compute_curves(problems), Path(args.out) / "rnn-curves.parquet")  # for the report's figures
    print(terminal_table(summary, full=f"{Path(args.out) / 'rnn-verdicts.parquet'} (per problem)" if args.out else ""))
    if not args.no_closed_loop:
        scenario = get_scenario("ch4-single-obstacle")
        trajectory = simulate(scenario, loop_solver("rnn-ch4-printed", scenario), PROFILES["mid"])
        metrics = compute_metrics(trajectory, scenario)
        if args.out:
            write_loop(Path(args.out) / "loops", trajectory, scenario, "rnn-ch4-printed", metrics)
        print()
        say(
            f"closed loop {scenario.name} with rnn-ch4-printed tracking (eps = {scenario.eps} s): "
            f"steady tracking error {metrics['steady_tracking_error_max']:.3g} m (book: < 1e-4), "
            f"min distance {metrics['min_obstacle_distance']:.4f} m (book: held at 0.1)"
        )
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Benchmarks with ratios measured in one run (never timed assertions)."""
    from collections.abc import Callable
    from pathlib import Path

    import pandas as pd

    from ..bench.goals import judge_goals
    from ..bench.networks import BENCH_FILES, bench_batch, bench_closed_loop, bench_cold, bench_steps
    from ..bench.pink import bench_pink
    from ..results import write_frame
    from ..summary import terminal_table

    if args.what == "sweep":
        return _bench_sweep(args)
    if args.what == "scaling":
        return _bench_scaling(args)
    if args.what == "gate":
        return _bench_gate(args)
    tables: dict[str, Callable[[], pd.DataFrame]] = {"arms": lambda: bench_pink(args.duration)}
    if args.what == "rnn":
        problems = load_problems(args.suite or "default")[0]
        ch4 = [qp for qp in problems if qp.metadata.chapter == 4]
        tables = {
            "cold": lambda: bench_cold(problems, args.repeats),
            "batch": lambda: bench_batch(ch4),
            "steps": lambda: bench_steps(load_problems("scaling")[0]),
            "loops": lambda: bench_closed_loop(args.duration),
            **tables,
        }
    measured: dict[str, pd.DataFrame] = {}
    for key, measure in {**tables, "goals": lambda: judge_goals(measured)}.items():
        title, name = BENCH_FILES[key]
        table = measured[key] = measure()
        full = ""
        if args.out:
            full = str(write_frame(table, Path(args.out) / name))
        print(f"{title}:\n")
        print(terminal_table(table, full=full) + "\n")
    return 0


def _bench_scaling(args: argparse.Namespace) -> int:
    """``qpbench bench scaling``: exponents of time against n and rows, per solver; the KKT reference."""
    from pathlib import Path

    from ..bench.networks import BENCH_FILES
    from ..bench.scaling import bench_scaling
    from ..results import write_frame
    from ..summary import terminal_table

    problems = load_problems(args.suite or "scaling")[0]
    times, fits = bench_scaling(problems, args.solver, args.repeats)
    title, name = BENCH_FILES["scaling"]
    full = ""
    if args.out:
        full = str(write_frame(fits, Path(args.out) / name))
        write_frame(times, Path(args.out) / BENCH_FILES["scaling-times"][1])
    print(f"{title}:\n")
    print(terminal_table(fits, full=full))
    return 0


def _bench_gate(args: argparse.Namespace) -> int:
    """``qpbench bench gate``: unchanged and slowed solvers through ``check --baseline``, ``--runs`` times each."""
    from pathlib import Path

    from ..bench.gate import bench_gate, summarise_gate
    from ..bench.networks import BENCH_FILES
    from ..defaults import ANCHOR
    from ..exceptions import ProblemNotFound, QPBenchError
    from ..results import write_frame
    from ..summary import terminal_table
    from ..tolerances import get_profile

    chapter, suite = 4, args.suite or "default"
    problems = [qp for qp in load_problems(suite)[0] if qp.metadata.chapter == chapter]
    if not problems:
        raise ProblemNotFound(f"bench gate: suite '{suite}' has no chapter-{chapter} problem")
    solver = (args.solver or ["rnn-generic-anderson"])[0]
    if solver == ANCHOR:
        raise QPBenchError(f"bench gate: the solver gated is timed against {ANCHOR}; name another solver")
    runs = bench_gate(
        problems, solver, get_profile("mid"), suite, [chapter], runs=args.runs,
        load=not args.no_load, progress=not args.no_progress,
    )  # fmt: skip
    title, name = BENCH_FILES["gate"]
    full = str(write_frame(runs, Path(args.out) / name)) if args.out else ""
    load = "another process keeping one core busy" if not args.no_load else "no other load"
    print(f"{title} ({solver}, chapter {chapter}, {len(problems)} problems, {load}):\n")
    print(terminal_table(summarise_gate(runs), full=full))
    return 0


def _bench_sweep(args: argparse.Namespace) -> int:
    """``qpbench bench sweep``: episodes per second on 1 and 2 workers, serial fraction, per-task overhead."""
    from pathlib import Path

    import pandas as pd

    from ..bench.networks import BENCH_FILES
    from ..bench.sweep import bench_sweep
    from ..results import write_frame
    from ..summary import terminal_table

    table, figures = bench_sweep(args.episodes, args.duration or 0.5)
    title, name = BENCH_FILES["sweep"]
    full = (
        str(write_frame(pd.concat([table, pd.DataFrame([figures])], axis=1), Path(args.out) / name)) if args.out else ""
    )
    print(f"{title}:\n")
    print(terminal_table(table, full=full) + "\n")
    say(
        f"2 workers / 1 worker: {figures['speedup_2_over_1']:.2f}x (serial fraction, Amdahl: "
        f"{figures['serial_fraction']:.3f}); 2 workers / twice this process: {figures['efficiency_2_workers']:.2f}; "
        f"one episode {figures['episode_s']:.3f} s here."
    )
    say(
        f"Dask per task: {figures['task_round_trip_ms']:.2f} ms round trip on one worker, "
        f"{figures['scheduler_cpu_per_task_ms']:.2f} ms of scheduler and client CPU."
    )
    say(
        f"At 100 workers: Amdahl's speed-up {figures['speedup_at_100_workers']:.0f}x; the scheduler would be busy "
        f"{figures['scheduler_load_at_100_workers']:.2f} cores with episodes of this length (longer episodes: "
        "proportionally less)."
    )
    say(
        f"{int(table['episodes'].iloc[4])} episodes in one batch / one by one: the book's network "
        f"{figures['batched_over_alone']:.2f}x the episodes per second, DAQP {figures['daqp_batched_over_alone']:.2f}x."
    )
    return 0


def cmd_claims(args: argparse.Namespace) -> int:
    """Run the scenarios behind the book's claims and print claim, book value, measurement, verdict."""
    from pathlib import Path

    import pandas as pd

    from ..exceptions import QPBenchError
    from ..problems.experiments.claims import CLAIMS, evaluate_claims
    from ..problems.experiments.loops import write_loop
    from ..problems.loop.simulation import loop_solver
    from ..results import write_frame
    from ..runner import unique
    from ..solvers import get_solver
    from ..summary import terminal_table

    get_solver(args.solver)  # an unknown name fails here
    chosen = CLAIMS
    if args.claim:
        known = {claim.key: claim for claim in CLAIMS}
        unknown = [key for key in args.claim if key not in known]
        if unknown:
            raise QPBenchError(f"unknown claim(s) {unknown}, expected some of {sorted(known)}")
        chosen = tuple(known[key] for key in unique(args.claim))
    runs: dict = {}
    rows = evaluate_claims(lambda scenario: loop_solver(args.solver, scenario), chosen, runs=runs)
    table = pd.DataFrame(rows)[["claim", "verdict", "book", "measured", "quantity", "section", "reason"]]
    full = ""
    if args.out:
        full = str(Path(args.out) / "claims.csv")
        write_frame(pd.DataFrame(rows).assign(solver=args.solver), Path(full))
        for trajectory, scenario in runs.values():  # the closed loops behind the claims, for the report
            write_loop(Path(args.out) / "loops", trajectory, scenario, scenario.controller or args.solver)
    print(f"The book's claims with {args.solver} in the loop:\n")
    print(terminal_table(table, full=full))
    return 0


def cmd_errata(args: argparse.Namespace) -> int:
    """Print the errata ledger; with ``--demo``, run the printed and the used form side by side."""
    import textwrap
    from pathlib import Path

    import pandas as pd

    from ..problems.experiments.errata import ERRATA, get_erratum
    from ..progress import progress_bar
    from ..results import write_frame
    from ..runner import unique
    from ..summary import TERMINAL_WIDTH, terminal_table

    keys = [e.key for e in ERRATA] if args.demo and "all" in args.demo else unique(args.demo or [])
    chosen = [get_erratum(key) for key in keys]  # an unknown key fails here, before any work
    if not chosen:
        print(f"Errata ledger: {len(ERRATA)} equations whose used form differs from the print\n")
        for e in ERRATA:
            print(f"{e.key}  {e.equations}, Sect. {e.section}: printed form {e.outcome}")
            for label, text in (("as printed", e.printed), ("as used", e.used), ("why", e.why), ("demo", e.command)):
                print(
                    textwrap.fill(
                        text, width=TERMINAL_WIDTH, initial_indent=f"    {label + ':':12}", subsequent_indent=" " * 16
                    )
                )
            print()
        if args.out:
            table = pd.DataFrame(
                [
                    {
                        "key": e.key,
                        "equations": e.equations,
                        "section": e.section,
                        "as printed": e.printed,
                        "as used": e.used,
                        "why": e.why,
                        "printed form": e.outcome,
                        "command": e.command,
                    }
                    for e in ERRATA
                ]
            )
            write_frame(table, Path(args.out) / "errata.csv")
            print(f"wrote {Path(args.out) / 'errata.csv'}")
        return 0
    rows = []
    for erratum in progress_bar(chosen, desc="qpbench errata", unit="demo"):
        demo = erratum.demonstrate(fast=args.fast)
        rows.append(
            {
                "key": erratum.key,
                "equations": erratum.equations,
                "as printed": demo.printed,
                "as used": demo.used,
                "printed form": demo.outcome,
                "as in the ledger": "yes" if demo.outcome == erratum.outcome else f"no ({erratum.outcome})",
            }
        )
    full = ""
    if args.out:
        full = str(Path(args.out) / "errata-demos.csv")  # the report's measured columns
        write_frame(pd.DataFrame(rows), Path(full))
    print(terminal_table(pd.DataFrame(rows), full=full))
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``simulate``, ``claims``, ``errata``, ``verify-rnn`` and ``bench``."""
    p = add_command(
        sub,
        "simulate",
        "run a book scenario's closed loop with a solver in the loop (exit 1: it diverged)",
        "qpbench simulate ch4-single-obstacle --solver rnn-ch4-printed",
        cmd_simulate,
    )
    p.add_argument("scenario", help="scenario name (an unknown name lists them)")
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--reference", help="solver run alongside for the per-tick gap to the optimum")
    add_profile_option(p, help="accuracy profile of the solver in the loop")
    p.add_argument("--duration", type=positive_float, help="simulated time (s), default the scenario's")
    p.add_argument("--out", type=writable_dir, default="results/simulate", help="output directory")
    p.add_argument(
        "--in-process",
        action="store_true",
        help="run the loop in this process (no protection against a solver that hangs or ends its process)",
    )

    p = add_command(
        sub,
        "claims",
        "the book's numeric claims: book value, measured value, verdict",
        "qpbench claims --solver daqp --out results/claims",
        cmd_claims,
    )
    p.add_argument("--solver", default="daqp", help="solver in the loop (RNN variants run in tracking mode)")
    p.add_argument("--claim", action="append", metavar="KEY", help="only the claim KEY (repeat; default: all)")
    p.add_argument("--out", type=writable_dir, help="directory for claims.csv and the closed loops behind it (loops/)")

    p = add_command(
        sub,
        "errata",
        "the equations qpbench uses in another form than printed, and why",
        "qpbench errata --demo 1.26d --fast",
        cmd_errata,
    )
    p.add_argument(
        "--demo",
        action="append",
        metavar="KEY",
        help="run row KEY's printed and used forms side by side (repeat; 'all' for every row)",
    )
    p.add_argument("--fast", action="store_true", help="shorter closed loops in the demonstrations")
    p.add_argument(
        "--out",
        type=writable_dir,
        help="directory for errata.csv (the ledger); with --demo, errata-demos.csv (what the demonstrations measured)",
    )

    p = add_command(
        sub,
        "verify-rnn",
        "does each RNN reach the reference optimum? verdicts per chapter",
        "qpbench verify-rnn --variant rnn-generic --variant rnn-ch4-printed",
        cmd_verify_rnn,
    )
    p.add_argument("--variant", action="append", help="network (repeat; default: all)")
    p.add_argument(
        "--suite",
        default="default",
        help=SUITE_HELP,
    )
    p.add_argument(
        "--method",
        choices=("euler", "rk4", "lsoda", "anderson"),
        default="euler",
        help="integrator (anderson: the accelerated iteration of the Euler map, same equilibria)",
    )
    p.add_argument("--out", type=writable_dir, help="directory for the per-problem verdicts (parquet)")
    p.add_argument("--no-closed-loop", action="store_true", help="skip the ch. 4 closed-loop check")

    p = add_command(
        sub,
        "bench",
        "benchmarks measured in one run: `qpbench bench rnn | loop | sweep | scaling | gate`",
        "qpbench bench rnn --repeats 5 --duration 2",
        cmd_bench,
    )
    p.add_argument(
        "what",
        choices=("rnn", "loop", "sweep", "scaling", "gate"),
        help="rnn: neural solvers against DAQP (and the loop's tables); loop: chapter 4's loop on URDF arms against "
        "Pink's on the same arm; sweep: a sweep on 1 and 2 Dask workers; scaling: cost growth in n "
        "and rows (suite scaling); gate: `check --baseline` unchanged and with the solver 3x slower, --runs times",
    )
    p.add_argument(
        "--solver",
        action="append",
        help="`bench scaling`: solver (repeat; default: every reference solver, rnn-generic and rnn-lvi); "
        "`bench gate`: the solver gated (default rnn-generic-anderson)",
    )
    p.add_argument(
        "--suite",
        help=f"{SUITE_HELP} (default: default; scaling for `bench scaling`)",
    )
    add_repeats_option(p)
    p.add_argument(
        "--duration",
        type=positive_float,
        help="simulated time of each closed loop (s; default: each scenario's full duration, 0.5 s for sweep)",
    )
    p.add_argument("--episodes", type=positive_int, default=16, help="episodes of `bench sweep` per engine")
    p.add_argument(
        "--runs", type=bounded_int(1, 1000, "an integer from 1 to 1000"), default=20,
        help="`bench gate`: check runs per change",
    )  # fmt: skip
    p.add_argument("--no-load", action="store_true", help="`bench gate`: no busy process beside the checks")
    p.add_argument("--out", type=writable_dir, help="directory for the tables (bench-*.csv), which the report shows")
